// Stress relaxation of the granular model, driven directly (no frame) at the servo rate.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "sim/specimen/granular_specimen.hpp"
#include "sim/specimen/relaxation_spectrum.hpp"
#include "sim/specimen/specimen_factory.hpp"

namespace pressrig::sim {
namespace {

const frame::SpecimenGeometry cup{0.0762, 2.027e-3, 355e-6};
constexpr double dt = 1e-3;
// Compaction off: these tests isolate the relaxation spectrum.
const std::map<std::string, double> no_compaction = {{"compaction_rate", 0.0}, {"reversible_rate", 0.0}};

TEST(RelaxationSpectrum, MatchesThePaperFormBetweenItsEdges) {
  const RelaxationLaw law;  // A = 0.9, B = 0.09, C = 2e-3, tau1 = 1.4 s
  const RelaxationSpectrum spectrum(law, "test");
  EXPECT_NEAR(law.tau_min(), std::exp(-5.0), 1e-12);
  for (double t = 0.05; t < 1e4; t *= 1.3) EXPECT_NEAR(spectrum.relaxation(t), law.paper_form(t), 2e-5) << t;
  EXPECT_NEAR(spectrum.relaxation(0.0), 1.0, 1e-12);
}

TEST(RelaxationSpectrum, ParametersAreSettable) {
  const RelaxationLaw law{0.8, 0.15, 5e-3, 0.5, 1e6, 4};
  const RelaxationSpectrum spectrum(law, "test");
  for (double t : {0.5, 2.0, 30.0, 600.0}) EXPECT_NEAR(spectrum.relaxation(t), law.paper_form(t), 5e-5) << t;
}

// Applies strain(t) for `ramp_time` (linear from 0 to `step`), then holds; returns the stress after the ramp
// end at the requested times (s after the end) divided by the stress at the end.
std::vector<double> normalised_relaxation(double step, double ramp_time, const std::vector<double>& times) {
  auto specimen = make_specimen("granular", cup, no_compaction);
  const auto ramp_ticks = static_cast<long>(std::lround(ramp_time / dt));
  double force_at_end = 0.0;
  for (long k = 1; k <= ramp_ticks; ++k)
    force_at_end = specimen->step(step * cup.height * static_cast<double>(k) / ramp_ticks, dt);
  std::vector<double> ratios;
  long tick = 0;
  for (double t : times) {
    double force = force_at_end;
    for (; tick < std::lround(t / dt); ++tick) force = specimen->step(step * cup.height, dt);
    ratios.push_back(force / force_at_end);
  }
  return ratios;
}

TEST(GranularSpecimen, InstantaneousStepRelaxesAsAPlusBExpMinusCLnT) {
  const std::vector<double> times = {0.1, 0.3, 1.0, 1.4, 3.0, 10.0, 30.0, 100.0, 300.0};
  const auto ratios = normalised_relaxation(1.76e-3, dt, times);  // one tick: instantaneous
  for (std::size_t i = 0; i < times.size(); ++i) {
    const double t = times[i];
    EXPECT_NEAR(ratios[i], 0.9 + 0.09 * std::exp(-t / 1.4) - 2e-3 * std::log(t), 1e-3) << "t = " << t << " s";
  }
}

TEST(GranularSpecimen, FastStepShowsTwoStepsSlowStepOnlyTheLogarithm) {
  const std::vector<double> times = {0.2, 10.0, 100.0};
  const auto fast = normalised_relaxation(1.76e-3, 0.18, times);
  const auto slow = normalised_relaxation(1.43e-3, 21.6, times);
  // Fast: the exponential mode is still loaded at the end of the step (about B exp(-0.2/1.4) of it is left).
  EXPECT_GT(fast[0] - fast[1], 0.06);
  // Slow: the exponential mode relaxed while straining; what is left is of order B tau1 / T.
  EXPECT_LT(slow[0] - slow[1], 0.015);
  // Both continue with the logarithmic part, about C ln 10 per decade once the exponential has gone
  // (exp(-10/1.4) < 1e-3).
  EXPECT_NEAR(fast[1] - fast[2], 2e-3 * std::log(10.0), 1.5e-3);
  EXPECT_GT(slow[1] - slow[2], 0.3 * 2e-3 * std::log(10.0));
  EXPECT_LT(slow[1] - slow[2], 2e-3 * std::log(10.0) * 1.2);
  // And to the figure: Boltzmann superposition of the paper's law over the ramp's skeleton-stress increments,
  // summed directly (the specimen updates its modes recursively), normalised by the stress at the ramp's end.
  const RelaxationLaw law;
  const RelaxationSpectrum spectrum(law, "test");
  const auto expected_drop = [&](double step, double ramp_time) {
    const long ticks = std::lround(ramp_time / dt);
    double at_end = 0.0, drop = 0.0;
    for (long k = 1; k <= ticks; ++k) {
      const double increment = std::pow(step * static_cast<double>(k) / static_cast<double>(ticks), 1.5) -
                               std::pow(step * static_cast<double>(k - 1) / static_cast<double>(ticks), 1.5);
      const double age = static_cast<double>(ticks - k) * dt;  // at the ramp's last tick
      at_end += increment * spectrum.relaxation(age);
      drop += increment * (law.paper_form(age + 10.0) - law.paper_form(age + 100.0));
    }
    return drop / at_end;
  };
  EXPECT_NEAR(fast[1] - fast[2], expected_drop(1.76e-3, 0.18), 0.02 * expected_drop(1.76e-3, 0.18));
  EXPECT_NEAR(slow[1] - slow[2], expected_drop(1.43e-3, 21.6), 0.02 * expected_drop(1.43e-3, 21.6));
}

TEST(GranularSpecimen, ElasticSkeletonAndNoTension) {
  auto specimen = make_specimen("granular", cup, no_compaction);
  const double modulus = effective_medium_modulus(29e9, 0.2, 0.6, 6.0);
  const double force = specimen->step(1e-3 * cup.height, dt);
  EXPECT_NEAR(force, modulus * std::pow(1e-3, 1.5) * cup.area, 1e-9 * force);
  EXPECT_NEAR(specimen->tangent_stiffness(), 1.5 * modulus * std::sqrt(1e-3) * cup.area / cup.height, 1.0);
  EXPECT_EQ(specimen->step(-1e-5, dt), 0.0);
}

// After a long hold the loading has relaxed (to about 0.89 of it), while an unloading acts at once: Boltzmann
// superposition alone would then pull (0.2e-3 below: s2 - 0.11 s1 < 0 for s2 / s1 = 0.2^1.5). A packing
// cannot; the force is clamped at zero and comes back as the unloading relaxes too.
TEST(GranularSpecimen, UnloadingAfterALongHoldNeverPulls) {
  auto specimen = make_specimen("granular", cup, no_compaction);
  for (int k = 0; k < 100'000; ++k) specimen->step(1e-3 * cup.height, dt);  // 100 s at 1e-3
  std::vector<double> after_unloading;
  for (int k = 0; k < 100'000; ++k) after_unloading.push_back(specimen->step(0.2e-3 * cup.height, dt));
  EXPECT_EQ(after_unloading.front(), 0.0);
  for (const double force : after_unloading) ASSERT_GE(force, 0.0);
  EXPECT_GT(after_unloading.back(), 0.0);
}

}  // namespace
}  // namespace pressrig::sim
