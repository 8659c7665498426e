// The sliding correlation C(t, t_w) on synthetic contact tables whose correlation is known: contacts that
// switch between sliding and sticking as a symmetric telegraph process, whose normalised correlation is
// (1 - 2p)^n after n snapshots, an exponential (beta = 1); contacts matched by their grain pair whatever its
// order and whatever contacts come and go; and the cases where the correlation is undefined.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "analysis/sliding_correlation.hpp"

namespace pressrig::analysis {
namespace {

struct Table {
  std::vector<std::uint64_t> step;
  std::vector<double> time;
  std::vector<std::int64_t> i, j;
  std::vector<std::uint8_t> sliding;

  void add(std::uint64_t at_step, double at_time, std::int64_t a, std::int64_t b, bool slides) {
    step.push_back(at_step);
    time.push_back(at_time);
    i.push_back(a);
    j.push_back(b);
    sliding.push_back(slides);
  }
  ContactColumns columns() const { return {step, time, i, j, sliding}; }
};

// `contacts` contacts, half of them sliding at first, each flipping with probability `p` between snapshots
// `interval` seconds apart.
Table telegraph(std::size_t contacts, std::size_t snapshots, double p, double interval, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::bernoulli_distribution flip(p), half(0.5);
  std::vector<bool> state(contacts);
  for (std::size_t c = 0; c < contacts; ++c) state[c] = half(rng);
  Table table;
  for (std::size_t s = 0; s < snapshots; ++s) {
    for (std::size_t c = 0; c < contacts; ++c) {
      // ids as a sorted run of grains records them: the pair's order alternates between snapshots
      const auto a = static_cast<std::int64_t>(c + 1), b = static_cast<std::int64_t>(c + 1 + contacts);
      table.add(100 * s, interval * static_cast<double>(s), s % 2 ? b : a, s % 2 ? a : b, state[c]);
    }
    for (std::size_t c = 0; c < contacts; ++c)
      if (flip(rng)) state[c] = !state[c];
  }
  return table;
}

TEST(SlidingCorrelation, ATelegraphProcessDecaysAsItsExponential) {
  const double p = 0.05, interval = 1e-4;
  const Table table = telegraph(40000, 25, p, interval, 3);
  const auto correlations = sliding_correlations(table.columns(), 0.0);
  ASSERT_EQ(correlations.size(), 24u);
  const SlidingCorrelation& first = correlations.front();
  EXPECT_EQ(first.waiting_time, 0.0);
  EXPECT_EQ(first.contacts, 40000u);
  EXPECT_NEAR(first.sliding_fraction, 0.5, 0.01);
  ASSERT_EQ(first.points.size(), 25u);
  EXPECT_EQ(first.points[0].lag, 0.0);
  EXPECT_EQ(first.points[0].plain, 1.0);
  EXPECT_EQ(first.points[0].normalized, 1.0);
  for (std::size_t n = 1; n < first.points.size(); ++n) {
    EXPECT_EQ(first.points[n].contacts, 40000u) << "every pair matched, whatever its order";
    EXPECT_NEAR(first.points[n].normalized, std::pow(1.0 - 2.0 * p, static_cast<double>(n)), 0.015) << n;
  }
  ASSERT_TRUE(first.fit.fitted) << first.fit.message;
  const double tau = -interval / std::log(1.0 - 2.0 * p);
  EXPECT_NEAR(first.fit.tau / tau, 1.0, 0.03);
  EXPECT_NEAR(first.fit.beta, 1.0, 0.03);
  EXPECT_GT(first.fit.tau_error, 0.0);
  EXPECT_LT(first.fit.tau_error, 0.05 * tau);
  EXPECT_EQ(first.fit.points, 24u);
  // a stationary process does not age: every t_w gives the same tau
  EXPECT_NEAR(correlations[10].fit.tau / first.fit.tau, 1.0, 0.08);
  EXPECT_NEAR(correlations[10].waiting_time, 10 * interval, 1e-15);
}

TEST(SlidingCorrelation, AStretchedExponentialIsFittedWithItsExponent) {
  std::vector<double> lag, c;
  for (int k = 1; k <= 40; ++k) {
    lag.push_back(2e-5 * k);
    c.push_back(std::exp(-std::pow(lag.back() / 3e-4, 0.8)));
  }
  const StretchedExponentialFit fit = fit_stretched_exponential(lag, c);
  ASSERT_TRUE(fit.fitted) << fit.message;
  EXPECT_NEAR(fit.tau, 3e-4, 3e-10);
  EXPECT_NEAR(fit.beta, 0.8, 1e-6);
  EXPECT_LT(fit.rms_residual, 1e-9);
}

TEST(SlidingCorrelation, OnlyContactsPresentAtBothTimesCount) {
  Table table;
  table.add(0, 0.0, 1, 2, true);
  table.add(0, 0.0, 1, 3, false);
  table.add(0, 0.0, 4, -1, true);  // a wall contact
  table.add(10, 1.0, 2, 1, true);  // the same pair, the other way round
  table.add(10, 1.0, 4, -1, false);
  table.add(10, 1.0, 5, 6, true);  // new: not at t_w
  const auto correlations = sliding_correlations(table.columns(), 0.0);
  ASSERT_EQ(correlations.size(), 1u);
  const CorrelationPoint& later = correlations[0].points[1];
  EXPECT_EQ(later.contacts, 2u);
  EXPECT_EQ(later.plain, 0.0);  // (+1)(+1) + (+1)(-1), over 2
  EXPECT_EQ(correlations[0].contacts, 3u);
  EXPECT_NEAR(correlations[0].sliding_fraction, 2.0 / 3.0, 1e-15);
}

TEST(SlidingCorrelation, WithoutSlidingContactsTheNormalisedFormIsUndefinedAndNotFitted) {
  Table table;
  for (std::uint64_t s = 0; s < 6; ++s)
    for (std::int64_t c = 1; c <= 50; ++c) table.add(s, 0.1 * static_cast<double>(s), c, c + 100, false);
  const auto correlations = sliding_correlations(table.columns(), 0.0);
  ASSERT_EQ(correlations.size(), 5u);
  EXPECT_EQ(correlations[0].points[3].plain, 1.0);  // every contact sticks at both times
  EXPECT_TRUE(std::isnan(correlations[0].points[3].normalized));
  EXPECT_FALSE(correlations[0].fit.fitted);
  EXPECT_NE(correlations[0].fit.message.find("only 0 contacts slide at t_w"), std::string::npos)
      << correlations[0].fit.message;
  const double undefined = std::nan("");
  const std::vector<double> lags{0.1, 0.2, 0.3}, values{undefined, undefined, undefined};
  const StretchedExponentialFit fit = fit_stretched_exponential(lags, values);
  EXPECT_FALSE(fit.fitted);
  EXPECT_NE(fit.message.find("fewer than 3 later snapshots where the correlation is defined"), std::string::npos)
      << fit.message;
}

TEST(SlidingCorrelation, TooFewSlidingContactsAreNotFitted) {
  Table table;
  for (std::uint64_t s = 0; s < 6; ++s)
    for (std::int64_t c = 1; c <= 2000; ++c)
      table.add(s, 0.1 * static_cast<double>(s), c, c + 5000, c <= 99 && (s == 0 || c % (s + 1) != 0));
  const auto correlations = sliding_correlations(table.columns(), 0.0);
  ASSERT_EQ(correlations.size(), 5u);
  EXPECT_TRUE(std::isfinite(correlations[0].points[2].normalized));  // defined, but from 99 contacts
  EXPECT_FALSE(correlations[0].fit.fitted);
  EXPECT_NE(correlations[0].fit.message.find("only 99 contacts slide at t_w, too few to fit (at least 100)"),
            std::string::npos)
      << correlations[0].fit.message;
}

TEST(SlidingCorrelation, RowsOutOfStepOrderGiveNothing) {
  Table table;
  table.add(10, 1.0, 1, 2, true);
  table.add(0, 0.0, 1, 2, true);
  EXPECT_TRUE(sliding_correlations(table.columns(), 0.0).empty());
}

}  // namespace
}  // namespace pressrig::analysis
