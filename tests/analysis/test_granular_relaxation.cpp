// The relaxation fit against the simulated granular specimen (sim/specimen), driven directly (no frame):
// confine to 4 MPa, rest, apply the paper's fast step strain (1.76e-3 at 9.8e-3 1/s, 0.18 s) and hold.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "analysis/relaxation_fit.hpp"
#include "sim/specimen/specimen_factory.hpp"

namespace pressrig::analysis {
namespace {

constexpr double fill_height = 0.0762;
constexpr double area = 20.27e-4;
constexpr double confinement = 4e6;  // Pa
constexpr double step_strain = 1.76e-3;
constexpr double step_rate = 9.8e-3;                       // 1/s
constexpr double step_duration = step_strain / step_rate;  // 0.18 s

struct Hold {
  std::vector<double> t, stress;  // t from the end of the step
  double baseline = 0.0;
  double step_stress = 0.0;  // Ds(0)
};

// Advances the specimen at fixed compression (or along a ramp) for `duration` with step `dt`, calling
// `record(t, stress)` after each tick.
template <typename Record>
double drive(sim::SpecimenModel& specimen, double& compression, double rate, double duration, double dt,
             Record record) {
  double stress = 0.0;
  const long ticks = std::lround(duration / dt);
  for (long i = 1; i <= ticks; ++i) {
    compression += rate * dt;
    stress = specimen.step(compression, dt) / area;
    record(i * dt, stress);
  }
  return stress;
}

Hold fast_step_relaxation(sim::SpecimenModel& specimen) {
  Hold hold;
  double compression = 0.0;
  auto ignore = [](double, double) {};
  // Confine at 1e-3 1/s to 4 MPa and rest 1e5 s, twice (the first rest relaxes the stress well below 4 MPa).
  // After the second rest the confinement's own slow relaxation drifts by only about
  // C ln(1 + 1000/1e5) sigma ~ 1e-4 of Ds(0) over the later 1000 s hold.
  for (int pass = 0; pass < 2; ++pass) {
    double stress = 0.0;
    while (stress < confinement) {
      stress = drive(specimen, compression, 1e-3 * fill_height, 0.01, 0.01, ignore);
    }
    hold.baseline = drive(specimen, compression, 0.0, 1e5, 10.0, ignore);
  }
  const double step_stress =
      drive(specimen, compression, step_rate * fill_height, step_duration, 1e-4, ignore);
  hold.step_stress = step_stress - hold.baseline;
  double t0 = 0.0;
  auto keep = [&](double t, double s) {
    hold.t.push_back(t0 + t);
    hold.stress.push_back(s);
  };
  // Fine ticks early, coarser later: the fit thins to 20 points per decade anyway.
  drive(specimen, compression, 0.0, 1.0, 1e-3, keep);
  t0 = 1.0;
  drive(specimen, compression, 0.0, 99.0, 1e-2, keep);
  t0 = 100.0;
  drive(specimen, compression, 0.0, 900.0, 0.1, keep);
  return hold;
}

TEST(GranularRelaxation, FitRecoversTheModelsGeneratingLaw) {
  const auto specimen = sim::make_specimen("granular", {fill_height, area, 355e-6}, {});
  const Hold hold = fast_step_relaxation(*specimen);
  EXPECT_GT(hold.baseline, 0.8 * confinement);
  ASSERT_GT(hold.step_stress, 0.0);
  std::vector<double> ratio;
  for (double s : hold.stress) ratio.push_back((s - hold.baseline) / hold.step_stress);

  RelaxationFitOptions options;
  options.min_time = step_duration;  // as analyze_run does
  const RelaxationFit fit = fit_relaxation(hold.t, ratio, options);
  ASSERT_EQ(fit.status, RelaxationFitStatus::ok) << fit.message;
  // Generating law (granular defaults): A = 0.9, B = 0.09, C = 2e-3, tau1 = 1.4 s. The 0.18 s step is not
  // instantaneous: its stress increments spread over the ramp, and Ds(0) has already relaxed during it. For
  // a uniform ramp of length T the exponential left after the step is B (tau1/T)(1 - exp(-T/tau1)) ~ 0.94 B,
  // and normalising by the partly relaxed Ds(0) (the mean of R over the ramp, ~0.99 of the unrelaxed step)
  // raises every coefficient by ~1%: apparent A ~ 0.91, B ~ 0.085, C ~ 2.0e-3, tau1 unchanged. Tolerances:
  // that bias plus the Hertz skeleton's non-uniform stress rate over the ramp, and no more.
  EXPECT_NEAR(fit.A.value, 0.9, 0.015);
  EXPECT_GT(fit.B.value, 0.075);
  EXPECT_LT(fit.B.value, 0.09);
  EXPECT_NEAR(fit.C.value, 2e-3, 0.2e-3);
  EXPECT_NEAR(fit.tau1.value, 1.4, 0.07);
  EXPECT_LT(fit.residual_rms, 3e-4);
}

}  // namespace
}  // namespace pressrig::analysis
