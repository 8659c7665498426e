#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "analysis/relaxation_fit.hpp"

namespace pressrig::analysis {
namespace {

// The paper's 4 MPa fast-step values (Brujic et al. 2005, eq. 2).
constexpr double true_A = 0.9, true_B = 0.09, true_C = 2e-3, true_tau1 = 1.4;

struct Data {
  std::vector<double> t, ratio;
};

// A hold as the recorder keeps it: log-spaced from 10 ms to 1000 s, 20 per decade.
Data synthetic(unsigned seed, double noise, double B = true_B, double t_first = 1e-2) {
  std::mt19937 random(seed);
  std::normal_distribution<double> gauss(0.0, noise);
  Data d;
  for (double t = t_first; t <= 1000.0 * (1 + 1e-9); t *= std::pow(10.0, 1.0 / 20.0)) {
    d.t.push_back(t);
    d.ratio.push_back(relaxation_model(t, true_A, B, true_C, true_tau1) + gauss(random));
  }
  return d;
}

// Noise 1e-3 of Ds(0) is about what a 4 MPa relaxation on a load cell of 0.1% accuracy shows.
TEST(RelaxationFit, RecoversGeneratingParameters) {
  const Data d = synthetic(1, 1e-3);
  const RelaxationFit fit = fit_relaxation(d.t, d.ratio);
  ASSERT_EQ(fit.status, RelaxationFitStatus::ok) << fit.message;
  EXPECT_TRUE(fit.exponential_resolved);
  EXPECT_EQ(fit.points, d.t.size());
  // Tolerances: about 5 standard errors at this noise (se(A) ~ 4e-4, se(B) ~ 7e-4, se(C) ~ 8e-5,
  // se(tau1) ~ 0.015 s), so a biased fit fails while noise alone does not.
  EXPECT_NEAR(fit.A.value, true_A, 2e-3);
  EXPECT_NEAR(fit.B.value, true_B, 4e-3);
  EXPECT_NEAR(fit.C.value, true_C, 4e-4);
  EXPECT_NEAR(fit.tau1.value, true_tau1, 0.08);
  EXPECT_NEAR(fit.residual_rms, 1e-3, 3e-4);
  EXPECT_GT(fit.A.standard_error, 0.0);
  EXPECT_GT(fit.tau1.standard_error, 0.0);
}

// The errors should cover the truth at about the normal rate: |estimate - truth| <= 2 se in ~95% of
// seeds; require 80% over 40 seeds so a correct implementation fails with negligible probability while
// errors off by a factor of two (coverage ~68%) fail.
TEST(RelaxationFit, StandardErrorsCoverTheTruth) {
  const int seeds = 40;
  int covered_A = 0, covered_B = 0, covered_C = 0, covered_tau = 0;
  for (int seed = 0; seed < seeds; ++seed) {
    const Data d = synthetic(100 + seed, 2e-3);
    const RelaxationFit fit = fit_relaxation(d.t, d.ratio);
    ASSERT_EQ(fit.status, RelaxationFitStatus::ok) << "seed " << seed << ": " << fit.message;
    covered_A += std::abs(fit.A.value - true_A) <= 2 * fit.A.standard_error;
    covered_B += std::abs(fit.B.value - true_B) <= 2 * fit.B.standard_error;
    covered_C += std::abs(fit.C.value - true_C) <= 2 * fit.C.standard_error;
    covered_tau += std::abs(fit.tau1.value - true_tau1) <= 2 * fit.tau1.standard_error;
  }
  EXPECT_GE(covered_A, 32);
  EXPECT_GE(covered_B, 32);
  EXPECT_GE(covered_C, 32);
  EXPECT_GE(covered_tau, 32);
}

TEST(RelaxationFit, UniformlySampledHoldIsThinnedToLogSpacing) {
  std::mt19937 random(3);
  std::normal_distribution<double> gauss(0.0, 1e-3);
  std::vector<double> t, ratio;
  for (int i = 1; i <= 30000; ++i) {  // 100 Hz for 300 s
    t.push_back(0.01 * i);
    ratio.push_back(relaxation_model(t.back(), true_A, true_B, true_C, true_tau1) + gauss(random));
  }
  const RelaxationFit fit = fit_relaxation(t, ratio);
  ASSERT_EQ(fit.status, RelaxationFitStatus::ok) << fit.message;
  EXPECT_EQ(fit.usable_samples, t.size());
  EXPECT_LT(fit.points, 100u);  // 4.5 decades at 20 per decade
  EXPECT_NEAR(fit.tau1.value, true_tau1, 0.1);
  EXPECT_NEAR(fit.B.value, true_B, 4e-3);
  EXPECT_NEAR(fit.C.value, true_C, 2e-4);
}

// A slow step: the exponential is over before the hold starts, only A - C ln t is left.
TEST(RelaxationFit, SlowStepFallsBackToLogarithmicFit) {
  const Data d = synthetic(5, 1e-3, /*B=*/0.0);
  const RelaxationFit fit = fit_relaxation(d.t, d.ratio);
  ASSERT_EQ(fit.status, RelaxationFitStatus::log_only);
  EXPECT_FALSE(fit.exponential_resolved);
  EXPECT_NE(fit.message.find("not resolved"), std::string::npos) << fit.message;
  EXPECT_NEAR(fit.A.value, true_A, 1e-3);
  EXPECT_NEAR(fit.C.value, true_C, 2e-4);
  EXPECT_TRUE(std::isnan(fit.B.value));
  EXPECT_TRUE(std::isnan(fit.tau1.value));
}

// A significantly negative B is a rise where the law decays: rejected as such, not called "within its
// errors of 0" (as it was until 2026-12-24).
TEST(RelaxationFit, ASignificantlyNegativeExponentialIsRejectedAsOne) {
  const Data d = synthetic(5, 1e-3, /*B=*/-0.02);
  const RelaxationFit fit = fit_relaxation(d.t, d.ratio);
  ASSERT_EQ(fit.status, RelaxationFitStatus::log_only);
  EXPECT_FALSE(fit.exponential_resolved);
  EXPECT_NE(fit.message.find("exponential term rejected: B = -0.0"), std::string::npos) << fit.message;
  EXPECT_NE(fit.message.find("is negative, beyond 3 standard errors"), std::string::npos) << fit.message;
  EXPECT_EQ(fit.message.find("within"), std::string::npos) << fit.message;
}

// A step at the noise floor: the ratio scatters by about its own size (a step strain of 1e-7 at a load cell
// of 0.5 N): nothing is fitted, as it was until 2026-12-24 ("ok", rms 1.3).
TEST(RelaxationFit, AStepAtTheNoiseFloorResolvesNothing) {
  const Data d = synthetic(5, 1.0);
  const RelaxationFit fit = fit_relaxation(d.t, d.ratio);
  EXPECT_EQ(fit.status, RelaxationFitStatus::degenerate) << fit.message;
  EXPECT_NE(fit.message.find("no relaxation resolved: the ratio scatters about the law by rms "),
            std::string::npos)
      << fit.message;
  EXPECT_TRUE(std::isnan(fit.A.value));
  EXPECT_GT(fit.residual_rms, 0.5);
  // the paper's own noise, and ten times it, are far from that
  EXPECT_EQ(fit_relaxation(synthetic(5, 1e-2).t, synthetic(5, 1e-2).ratio).status, RelaxationFitStatus::ok);
}

// The exponential is there but decays before the first point (data start at 30 s = 21 tau1).
TEST(RelaxationFit, ExponentialBeforeTheFirstPointIsNotResolved) {
  const Data d = synthetic(6, 1e-3, true_B, /*t_first=*/30.0);
  const RelaxationFit fit = fit_relaxation(d.t, d.ratio);
  EXPECT_EQ(fit.status, RelaxationFitStatus::log_only) << fit.message;
  EXPECT_NEAR(fit.C.value, true_C, 5e-4);
}

// During a finite step the response does not follow the step law; min_time leaves those points out.
TEST(RelaxationFit, MinTimeLeavesOutTheStepsOwnDuration) {
  Data d = synthetic(12, 1e-3);
  std::size_t early = 0;
  for (std::size_t i = 0; i < d.t.size(); ++i) {
    if (d.t[i] < 0.18) {
      d.ratio[i] = d.t[i] / 0.18;  // still rising, as during a step: nothing like the model
      ++early;
    }
  }
  RelaxationFitOptions options;
  options.min_time = 0.18;
  const RelaxationFit fit = fit_relaxation(d.t, d.ratio, options);
  ASSERT_EQ(fit.status, RelaxationFitStatus::ok) << fit.message;
  EXPECT_EQ(fit.early_samples, early);
  EXPECT_GE(fit.t_first, 0.18);
  EXPECT_NEAR(fit.tau1.value, true_tau1, 0.1);
  EXPECT_NEAR(fit.C.value, true_C, 4e-4);
  // Without min_time the ramp points leave the law far from the data: refused, not fitted.
  const RelaxationFit biased = fit_relaxation(d.t, d.ratio);
  EXPECT_EQ(biased.status, RelaxationFitStatus::degenerate) << biased.message;
  EXPECT_GT(biased.residual_rms, 0.1);
  options.max_residual_rms = 1.0;  // and fitted anyway, they bias it well beyond its errors
  options.max_log_rms_over_exponential_rms = INFINITY;
  options.min_time = 0.0;
  const RelaxationFit forced = fit_relaxation(d.t, d.ratio, options);
  EXPECT_GT(std::abs(forced.A.value - true_A), 5 * fit.A.standard_error);
}

// After a slow (21.6 s) step the hold may still show a slow drift (e.g. the confinement's own relaxation);
// an "exponential" that has not died out by the end of the hold is not the fast mode.
TEST(RelaxationFit, SlowDriftIsNotTakenForTheFastMode) {
  std::mt19937 random(13);
  std::normal_distribution<double> gauss(0.0, 1e-4);
  std::vector<double> t, ratio;
  for (double x = 22.0; x <= 1000.0; x *= std::pow(10.0, 1.0 / 20.0)) {
    t.push_back(x);
    ratio.push_back(relaxation_model(x, 0.99, 0.007, true_C, 580.0) + gauss(random));
  }
  const RelaxationFit fit = fit_relaxation(t, ratio);
  EXPECT_EQ(fit.status, RelaxationFitStatus::log_only);
  EXPECT_NE(fit.message.find("does not decay"), std::string::npos) << fit.message;
}

TEST(RelaxationFit, TooFewPointsGiveAStatus) {
  const std::vector<double> t{1.0, 2.0}, ratio{0.9, 0.89};
  const RelaxationFit fit = fit_relaxation(t, ratio);
  EXPECT_EQ(fit.status, RelaxationFitStatus::too_few_points);
  EXPECT_FALSE(fit.message.empty());
  EXPECT_TRUE(std::isnan(fit.A.value));
}

TEST(RelaxationFit, EmptyInputGivesAStatus) {
  const RelaxationFit fit = fit_relaxation({}, {});
  EXPECT_EQ(fit.status, RelaxationFitStatus::too_few_points);
  EXPECT_EQ(fit.points, 0u);
}

TEST(RelaxationFit, FewPointsFitOnlyTheLogarithm) {
  const std::vector<double> t{1.0, 10.0, 100.0, 1000.0, 3000.0};
  std::vector<double> ratio;
  for (double x : t) ratio.push_back(0.9 - 2e-3 * std::log(x));
  const RelaxationFit fit = fit_relaxation(t, ratio);
  EXPECT_EQ(fit.status, RelaxationFitStatus::log_only);
  EXPECT_NE(fit.message.find("too few points"), std::string::npos) << fit.message;
  EXPECT_NEAR(fit.C.value, 2e-3, 1e-9);
}

TEST(RelaxationFit, AllNaNIsRejectedNotFitted) {
  std::vector<double> t{0.1, 1.0, 10.0, 100.0}, ratio(4, std::nan(""));
  const RelaxationFit fit = fit_relaxation(t, ratio);
  EXPECT_EQ(fit.status, RelaxationFitStatus::too_few_points);
  EXPECT_EQ(fit.rejected_samples, 4u);
  EXPECT_NE(fit.message.find("rejected"), std::string::npos);
}

TEST(RelaxationFit, SomeNaNAndNonPositiveTimesAreSkipped) {
  Data d = synthetic(8, 1e-3);
  d.ratio[10] = std::nan("");
  d.ratio[50] = std::numeric_limits<double>::infinity();
  d.t.insert(d.t.begin(), {-0.5, 0.0});
  d.ratio.insert(d.ratio.begin(), {1.0, 1.0});
  const RelaxationFit fit = fit_relaxation(d.t, d.ratio);
  EXPECT_EQ(fit.status, RelaxationFitStatus::ok) << fit.message;
  EXPECT_EQ(fit.rejected_samples, 4u);
  EXPECT_NEAR(fit.tau1.value, true_tau1, 0.3);
}

// A flat hold read without noise fits any B exactly, every standard error 0: over the times `analyze` fits
// (from the step's 0.2 s on) it came out "ok" with B = 8e-17 +- 0 until 2026-12-25.
TEST(RelaxationFit, FlatDataHasNoRelaxation) {
  for (const double t_first : {1e-2, 0.2}) {
    const Data shape = synthetic(9, 0.0, true_B, t_first);
    const std::vector<double> flat(shape.t.size(), 1.0);
    const RelaxationFit fit = fit_relaxation(shape.t, flat);
    EXPECT_EQ(fit.status, RelaxationFitStatus::log_only) << t_first << ": " << fit.message;
    EXPECT_FALSE(fit.exponential_resolved) << t_first;
    EXPECT_NEAR(fit.A.value, 1.0, 1e-12) << t_first;
    EXPECT_NEAR(fit.C.value, 0.0, 1e-12) << t_first;
  }
}

// A hold cut before its fast mode died out (3 s at tau1 = 1.4 s) does not resolve the exponential, and the
// log law alone takes the fast mode for C: until 2026-12-25 it was "log_only" with C ten times the truth and
// a standard error that excluded it.
TEST(RelaxationFit, AHoldCutBeforeItsFastModeDiedOutIsNotALogLaw) {
  Data whole = synthetic(4, 1e-4, true_B, 0.2);
  Data cut;
  for (std::size_t i = 0; i < whole.t.size() && whole.t[i] <= 3.0; ++i) {
    cut.t.push_back(whole.t[i]);
    cut.ratio.push_back(whole.ratio[i]);
  }
  const RelaxationFit fit = fit_relaxation(cut.t, cut.ratio);
  EXPECT_EQ(fit.status, RelaxationFitStatus::degenerate) << fit.message;
  EXPECT_NE(fit.message.find("the log law alone scatters"), std::string::npos) << fit.message;
  EXPECT_NE(fit.message.find("a hold of 5 tau1 or more (tau1 about 1.4"), std::string::npos) << fit.message;
  EXPECT_TRUE(std::isnan(fit.C.value));
  // Where a slow step's ramp took the fast mode (B = 0), the same cut hold is a log law.
  Data slow = synthetic(4, 1e-4, 0.0, 0.2);
  slow.t.resize(cut.t.size());
  slow.ratio.resize(cut.t.size());
  const RelaxationFit log_law = fit_relaxation(slow.t, slow.ratio);
  EXPECT_EQ(log_law.status, RelaxationFitStatus::log_only) << log_law.message;
  EXPECT_NEAR(log_law.C.value, true_C, 5 * log_law.C.standard_error + 1e-12);
}

TEST(RelaxationFit, SingleDistinctTimeIsNotAFit) {
  const std::vector<double> t(50, 2.0), ratio(50, 0.95);
  const RelaxationFit fit = fit_relaxation(t, ratio);
  EXPECT_EQ(fit.status, RelaxationFitStatus::too_few_points);
}

// A day-long hold (to 8.64e4 s) whose log slope steepens with ln t, as the simulated specimen's does, the
// stress from before the step still relaxing under the hold: an extra -E ln(1 + t/t0)^2.
Data steepening(double B, double t_first, double E, double t0) {
  std::mt19937 random(1);
  std::normal_distribution<double> gauss(0.0, 1e-4);
  Data d;
  for (double t = t_first; t <= 8.64e4 * (1 + 1e-9); t *= std::pow(10.0, 1.0 / 20.0)) {
    const double curve = std::log1p(t / t0);
    d.t.push_back(t);
    d.ratio.push_back(relaxation_model(t, true_A, B, true_C, true_tau1) - E * curve * curve + gauss(random));
  }
  return d;
}

// Until 2026-12-25 such a hold's fit said "ok" with C 25 % above its first decades' (a day on the simulated
// press: 2.5e-3 against 2.05e-3) and an error bar thirty times smaller, and nothing said the law did not
// hold.
TEST(RelaxationFit, ALogLawWhoseSlopeChangesAcrossTheHoldIsSaidToBeAnAverage) {
  const Data drifting = steepening(true_B, 0.2, 1.2e-4, 30.0);
  const RelaxationFit averaged = fit_relaxation(drifting.t, drifting.ratio);
  ASSERT_EQ(averaged.status, RelaxationFitStatus::ok) << averaged.message;
  EXPECT_NE(averaged.message.find("the log law's slope changes across the hold (C = "), std::string::npos)
      << averaged.message;
  EXPECT_GT(averaged.late_C.value, 1.25 * averaged.early_C.value);
  // The same hold without the drift follows one law: one C on both halves, and no message.
  const Data plain = steepening(true_B, 0.2, 0.0, 30.0);
  const RelaxationFit steady = fit_relaxation(plain.t, plain.ratio);
  ASSERT_EQ(steady.status, RelaxationFitStatus::ok) << steady.message;
  EXPECT_TRUE(steady.message.empty()) << steady.message;
  EXPECT_NEAR(steady.early_C.value, true_C, 5 * steady.early_C.standard_error);
  EXPECT_NEAR(steady.late_C.value, true_C, 5 * steady.late_C.standard_error);
}

// A slow step (B = 0) held for a day: the exponential that fits its steepening slope is as long as the hold
// (on the simulated press tau1 = 2.35e4 s for 24 h, 3.07e4 s for 40 h), and until 2026-12-25 the advice was
// to hold 5 tau1, which a longer hold only moved further out.
TEST(RelaxationFit, AnExponentialAsLongAsTheHoldIsNotAFastModeToWaitFor) {
  const Data held = steepening(0.0, 22.4, 2e-4, 300.0);
  const RelaxationFit fit = fit_relaxation(held.t, held.ratio);
  ASSERT_EQ(fit.status, RelaxationFitStatus::degenerate) << fit.message;
  EXPECT_NE(fit.message.find("tau1 follows the hold's length"), std::string::npos) << fit.message;
  EXPECT_NE(fit.message.find("a longer hold does not resolve it"), std::string::npos) << fit.message;
  EXPECT_EQ(fit.message.find("a hold of 5 tau1 or more"), std::string::npos) << fit.message;
}

// A fast mode cut short is one to wait for, whatever the noise: fitted on a first half shorter than itself,
// the law put its "tau1" at the first point (0.17-0.20 s), and a first version of the check above took that
// for a tau1 that follows the hold, in 41-44 of 50 seeds at 1.5-2.5 s.
TEST(RelaxationFit, AFastModeCutShortIsStillOneToWaitFor) {
  for (const double hold : {1.5, 2.0, 2.5, 3.0, 4.0})
    for (unsigned seed = 1; seed <= 20; ++seed) {
      Data cut;
      const Data whole = synthetic(seed, 1e-4, true_B, 0.2);
      for (std::size_t i = 0; i < whole.t.size() && whole.t[i] <= hold; ++i) {
        cut.t.push_back(whole.t[i]);
        cut.ratio.push_back(whole.ratio[i]);
      }
      const RelaxationFit fit = fit_relaxation(cut.t, cut.ratio);
      EXPECT_EQ(fit.message.find("tau1 follows the hold's length"), std::string::npos)
          << hold << " s, seed " << seed << ": " << fit.message;
      // (a fit that takes the hold for a rise, B < 0, gets no advice, as before)
      if (fit.status == RelaxationFitStatus::degenerate &&
          fit.message.find("rejected") == std::string::npos) {
        EXPECT_NE(fit.message.find("a hold of 5 tau1 or more"), std::string::npos)
            << hold << " s, seed " << seed << ": " << fit.message;
      }
    }
}

// The paper's law has one slope: neither the exponential's tail at 5 tau1 (whose slope in ln t is larger
// than C there), nor the slow step's ramp (a pure log law after a 21.7 s ramp has halves 1.16 apart from
// 22 s on), nor noise is a slope that changes. A first version of the check said so for 15-50 s holds in a
// quarter of the seeds, and on the shipped slow step in two of seven.
TEST(RelaxationFit, TheLawItselfHasOneSlope) {
  for (const double hold : {50.0, 100.0, 1000.0})  // (shorter, a half from 5 tau1 on has too few points)
    for (unsigned seed = 1; seed <= 20; ++seed) {
      Data held;
      const Data whole = steepening(true_B, 0.2, 0.0, 30.0);
      std::mt19937 random(seed);
      std::normal_distribution<double> gauss(0.0, 1e-4);
      for (std::size_t i = 0; i < whole.t.size() && whole.t[i] <= hold; ++i) {
        held.t.push_back(whole.t[i]);
        held.ratio.push_back(relaxation_model(whole.t[i], true_A, true_B, true_C, true_tau1) + gauss(random));
      }
      RelaxationFitOptions options;
      options.min_time = 0.18;  // the paper's fast step
      const RelaxationFit fit = fit_relaxation(held.t, held.ratio, options);
      ASSERT_EQ(fit.status, RelaxationFitStatus::ok) << hold << " s, seed " << seed << ": " << fit.message;
      EXPECT_TRUE(fit.message.empty()) << hold << " s, seed " << seed << ": " << fit.message;
      EXPECT_TRUE(std::isfinite(fit.halves_split)) << hold << " s, seed " << seed;  // the halves were judged
    }
  {  // with the exponential taken out, the first half's C is the law's (2.37e-3 with its tail left in)
    Data held;
    std::mt19937 random(1);
    std::normal_distribution<double> gauss(0.0, 1e-5);
    for (double t = 0.2; t <= 100.0; t *= std::pow(10.0, 1.0 / 20.0)) {
      held.t.push_back(t);
      held.ratio.push_back(relaxation_model(t, true_A, true_B, true_C, true_tau1) + gauss(random));
    }
    const RelaxationFit fit = fit_relaxation(held.t, held.ratio);
    ASSERT_EQ(fit.status, RelaxationFitStatus::ok) << fit.message;
    EXPECT_NEAR(fit.early_C.value, true_C, 1e-4);
  }
  for (unsigned seed = 1; seed <= 20; ++seed) {  // the slow step: the log law after a ramp of 21.7 s
    std::mt19937 random(seed);
    std::normal_distribution<double> gauss(0.0, 1e-4);
    Data slow;
    constexpr double T = 21.7;  // s
    for (double t = 22.4; t <= 1000.0; t *= std::pow(10.0, 1.0 / 20.0)) {
      // Ds after a uniform ramp of duration T of the law 1 - C ln t, normalised at the ramp's end
      const auto x_ln_x = [](double x) { return x > 0.0 ? x * std::log(x) : 0.0; };
      const auto ramped = [&](double s) { return (x_ln_x(s + T) - x_ln_x(s)) / T; };
      slow.t.push_back(t);
      slow.ratio.push_back(1.0 - true_C * (ramped(t) - ramped(0.0)) + gauss(random));
    }
    RelaxationFitOptions options;
    options.min_time = T;
    const RelaxationFit fit = fit_relaxation(slow.t, slow.ratio, options);
    EXPECT_EQ(fit.status, RelaxationFitStatus::log_only) << "seed " << seed << ": " << fit.message;
    EXPECT_EQ(fit.message.find("slope changes"), std::string::npos) << "seed " << seed << ": " << fit.message;
    EXPECT_GT(fit.halves_split, 250.0) << "seed " << seed;  // judged from 5 T = 108 s on, not from 22 s
    EXPECT_NEAR(fit.halves_from, 5 * T, 0.15 * 5 * T) << "seed " << seed;
  }
}

}  // namespace
}  // namespace pressrig::analysis
