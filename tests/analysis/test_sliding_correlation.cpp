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
  EXPECT_FALSE(fit.beyond_lags);  // 40 lags reach 8e-4 s
}

// A slow decay seen only at its start (an overdamped hold, C still 0.9 at the end of the run) fits, but its
// tau_f lies beyond every lag: it is said to be an extrapolation.
TEST(SlidingCorrelation, ATauBeyondTheLastLagIsFlaggedAsExtrapolated) {
  std::vector<double> lag, c;
  for (int k = 1; k <= 20; ++k) {
    lag.push_back(1e-4 * k);
    c.push_back(std::exp(-std::pow(lag.back() / 2e-2, 0.5)));
  }
  ASSERT_GT(c.back(), 0.7);
  const StretchedExponentialFit fit = fit_stretched_exponential(lag, c);
  ASSERT_TRUE(fit.fitted) << fit.message;
  EXPECT_NEAR(fit.tau / 2e-2, 1.0, 1e-5);
  EXPECT_TRUE(fit.beyond_lags);
}

// 1000 contacts, 300 sliding at t_w; later 100 of those still slide and 50 of the 700 others have started:
// counts from which the plain mean, the correlation coefficient and the persistence follow exactly.
TEST(SlidingCorrelation, TheNormalisedFormIsTheCorrelationCoefficientOfTheTwoStates) {
  Table table;
  for (std::int64_t c = 0; c < 1000; ++c) table.add(0, 0.0, c + 1, c + 2000, c < 300);
  for (std::int64_t c = 0; c < 1000; ++c)
    table.add(1, 1.0, c + 1, c + 2000, c < 100 || (c >= 300 && c < 350));
  const auto correlations = sliding_correlations(table.columns(), 0.0);
  ASSERT_EQ(correlations.size(), 1u);
  const CorrelationPoint& later = correlations[0].points[1];
  // products: +1 for 100 (both sliding) and 650 (both sticking), -1 for 200 + 50
  const double plain = (750.0 - 250.0) / 1000.0;
  const double m1 = (300.0 - 700.0) / 1000.0, m2 = (150.0 - 850.0) / 1000.0;
  EXPECT_NEAR(later.plain, plain, 1e-15);
  EXPECT_NEAR(later.normalized, (plain - m1 * m2) / std::sqrt((1 - m1 * m1) * (1 - m2 * m2)), 1e-15);
  EXPECT_NEAR(later.persistence, 100.0 / 300.0, 1e-15);
  EXPECT_NEAR(later.sliding_fraction, 0.15, 1e-15);
  EXPECT_NEAR(correlations[0].points[0].persistence, 1.0, 1e-15);
}

// A pair that touches through two periodic images appears twice in a snapshot, and the table does not say
// which is which: both are left out, and counted.
TEST(SlidingCorrelation, APairNamedTwiceInASnapshotIsLeftOut) {
  Table table;
  for (std::uint64_t s = 0; s < 2; ++s) {
    table.add(s, static_cast<double>(s), 1, 2, s == 0);
    table.add(s, static_cast<double>(s), 2, 1, s != 0);  // the same pair, its other image
    table.add(s, static_cast<double>(s), 3, 4, true);
    table.add(s, static_cast<double>(s), 5, 6, false);
  }
  const auto correlations = sliding_correlations(table.columns(), 0.0, 0);  // 0: every point, few as slide
  ASSERT_EQ(correlations.size(), 1u);
  EXPECT_EQ(correlations[0].ambiguous, 2u);
  EXPECT_EQ(correlations[0].contacts, 2u);
  EXPECT_EQ(correlations[0].points[1].contacts, 2u);
  EXPECT_EQ(correlations[0].points[1].plain, 1.0);  // the two unambiguous contacts kept their states
}

TEST(SlidingCorrelation, OnlyContactsPresentAtBothTimesCount) {
  Table table;
  table.add(0, 0.0, 1, 2, true);
  table.add(0, 0.0, 1, 3, false);
  table.add(0, 0.0, 4, -1, true);  // a wall contact
  table.add(10, 1.0, 2, 1, true);  // the same pair, the other way round
  table.add(10, 1.0, 4, -1, false);
  table.add(10, 1.0, 5, 6, true);  // new: not at t_w
  const auto correlations = sliding_correlations(table.columns(), 0.0, 0);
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
  const auto correlations = sliding_correlations(table.columns(), 0.0, 0);
  ASSERT_EQ(correlations.size(), 5u);
  EXPECT_EQ(correlations[0].points[3].plain, 1.0);  // every contact sticks at both times
  EXPECT_TRUE(std::isnan(correlations[0].points[3].normalized));
  EXPECT_FALSE(correlations[0].fit.fitted);
  EXPECT_NE(correlations[0].fit.message.find("no contact slides at t_w"), std::string::npos)
      << correlations[0].fit.message;
  const double undefined = std::nan("");
  const std::vector<double> lags{0.1, 0.2, 0.3}, values{undefined, undefined, undefined};
  const StretchedExponentialFit fit = fit_stretched_exponential(lags, values);
  EXPECT_FALSE(fit.fitted);
  EXPECT_NE(fit.message.find("fewer than 3 later snapshots where the correlation is defined"), std::string::npos)
      << fit.message;
}

// The first lag already below 1/e (snapshots sparse for the decay, as in the shipped hold): the fit starts
// from the line between c = 1 at t = 0 and that point, and still finds the decay.
TEST(SlidingCorrelation, AFitWhoseFirstPointIsPastTheDecayTimeStillConverges) {
  std::vector<double> lag, c;
  for (int k = 1; k <= 12; ++k) {
    lag.push_back(4.5e-4 * k);
    c.push_back(std::exp(-std::pow(lag.back() / 3e-4, 0.8)));
  }
  ASSERT_LT(c.front(), std::exp(-1.0));
  const StretchedExponentialFit fit = fit_stretched_exponential(lag, c);
  ASSERT_TRUE(fit.fitted) << fit.message;
  EXPECT_NEAR(fit.tau / 3e-4, 1.0, 1e-6);
  EXPECT_NEAR(fit.beta, 0.8, 1e-6);
}

// A plateau is not a decay: the best "fit" to it decays within the first lag, and is refused as unresolved.
TEST(SlidingCorrelation, APlateauIsNotResolvedAsADecay) {
  const std::vector<double> lag{1e-4, 2e-4, 3e-4, 4e-4, 5e-4, 6e-4};
  const std::vector<double> c{0.11, 0.09, 0.10, 0.12, 0.08, 0.10};
  const StretchedExponentialFit fit = fit_stretched_exponential(lag, c);
  EXPECT_FALSE(fit.fitted);
  EXPECT_NE(fit.message.find("not resolved"), std::string::npos) << fit.message;
  EXPECT_NE(fit.message.find("record contacts more often"), std::string::npos) << fit.message;
}

TEST(SlidingCorrelation, TooFewSlidingContactsAreNotFitted) {
  Table table;
  for (std::uint64_t s = 0; s < 6; ++s)
    for (std::int64_t c = 1; c <= 2000; ++c)
      table.add(s, 0.1 * static_cast<double>(s), c, c + 5000, c <= 99 && (s == 0 || c % (s + 1) != 0));
  const auto all_points = sliding_correlations(table.columns(), 0.0, 0);
  ASSERT_EQ(all_points.size(), 5u);
  EXPECT_TRUE(std::isfinite(all_points[0].points[2].normalized));  // defined, but from 99 contacts
  EXPECT_FALSE(all_points[0].fit.fitted);
  EXPECT_NE(all_points[0].fit.message.find("only 99 contacts slide at t_w, too few to fit (at least 100)"),
            std::string::npos)
      << all_points[0].fit.message;
  // by default such a t_w is not correlated at all (every later snapshot for each t_w is quadratic in them):
  // it keeps its counts and the reason, not its points
  const auto correlations = sliding_correlations(table.columns(), 0.0);
  ASSERT_EQ(correlations.size(), 5u);
  EXPECT_TRUE(correlations[0].points.empty());
  EXPECT_EQ(correlations[0].sliding, 99u);
  EXPECT_EQ(correlations[0].contacts, 2000u);
  EXPECT_EQ(correlations[0].fit.message, all_points[0].fit.message);
  EXPECT_EQ(too_few_sliding_message(1), "only 1 contact slides at t_w, too few to fit (at least 100)");
  // one more sliding contact at t_w and at every later time, and the rule no longer holds it back
  for (std::size_t row = 0; row < table.step.size(); ++row)
    if (table.i[row] == 100) table.sliding[row] = 1;
  const auto with_one_more = sliding_correlations(table.columns(), 0.0);
  EXPECT_EQ(with_one_more[0].points.size(), 6u);
  EXPECT_EQ(with_one_more[0].fit.message.find("too few to fit"), std::string::npos)
      << with_one_more[0].fit.message;
}

TEST(SlidingCorrelation, RowsOutOfStepOrderGiveNothing) {
  Table table;
  table.add(10, 1.0, 1, 2, true);
  table.add(0, 0.0, 1, 2, true);
  EXPECT_TRUE(sliding_correlations(table.columns(), 0.0).empty());
}

}  // namespace
}  // namespace pressrig::analysis
