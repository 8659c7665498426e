// Blow-up detection, and a sweep of the time step upward to find where velocity-Verlet fails on a colliding
// gas, relative to the Rayleigh time and to the Hertz contact time. The sweep prints its chart.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>

#include "sim/dem/measurements.hpp"
#include "sim/dem/stability.hpp"
#include "sim/dem/time_scales.hpp"
#include "tests/dem/dem_test_scenes.hpp"

namespace pressrig::dem {
namespace {

using namespace testing;

DemSystem gas(double dt, double speed, unsigned seed = 7) {
  const Material glass;
  RandomPackingSpec spec;
  spec.speed = speed;
  spec.seed = seed;
  spec.volume_fraction = 0.35;  // random sequential addition jams near 0.38
  auto [grains, box] = random_packing(spec, glass);
  ContactParameters p;
  p.friction = 0.3;
  const ContactLaw law = make_contact_law(glass, glass, p, "stability gas");
  DemSettings s;
  s.time_step = dt;
  s.skin = 0.2 * spec.radius;
  return DemSystem(std::move(grains), box, {}, law, law, GlobalDrag{}, s);
}

TEST(Stability, DetectsNonFiniteState) {
  DemSystem system = gas(5e-9, 5.0);
  system.mutable_particles().velocity[3].x() = std::numeric_limits<double>::quiet_NaN();
  StabilityMonitor monitor({}, rayleigh_time(Material{}, 0.95e-4));
  const StabilityReport r = run_checked(system, 10, 5, monitor);
  ASSERT_EQ(r.status, StabilityStatus::non_finite);
  EXPECT_NE(r.message.find("step 0"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("grain 4"), std::string::npos) << r.message;
}

TEST(Stability, AGrainWhoseEnergyOverflowsIsABlowUp) {
  // 1e300 m/s is a finite number, but m v^2 is not: the run "completed" with an infinite pressure
  DemSystem system = gas(5e-9, 5.0);
  system.mutable_particles().velocity[3] = Vec3(1e300, 0.0, 0.0);
  StabilityMonitor monitor({}, rayleigh_time(Material{}, 0.95e-4));
  const StabilityReport r = monitor.check(system);
  ASSERT_EQ(r.status, StabilityStatus::non_finite);
  EXPECT_NE(r.message.find("grain 4 has velocity components up to 1e+300 m/s"), std::string::npos)
      << r.message;
}

TEST(Stability, DetectsExcessiveOverlapAndNamesThePair) {
  const Material glass;
  ParticleSystem g;
  g.add(Vec3(5e-4, 5e-4, 5e-4), 1e-4, glass.density, Vec3(50.0, 0, 0), Vec3::Zero(), 1);
  g.add(Vec3(7.01e-4, 5e-4, 5e-4), 1e-4, glass.density, Vec3(-50.0, 0, 0), Vec3::Zero(), 2);
  Box box;
  box.hi = Vec3::Constant(2e-3);
  const ContactLaw law = make_contact_law(glass, glass, ContactParameters{}, "overlap test");
  DemSettings s;
  s.time_step = 1e-7;  // one Rayleigh time: far too coarse at 100 m/s
  s.skin = 2e-5;
  DemSystem system(std::move(g), box, {}, law, law, GlobalDrag{}, s);
  StabilityMonitor monitor({}, rayleigh_time(glass, 1e-4));
  const StabilityReport r = run_checked(system, 100, 1, monitor);
  ASSERT_EQ(r.status, StabilityStatus::excessive_overlap) << r.message;
  EXPECT_NE(r.message.find("grain 1 and grain 2"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("time step too large"), std::string::npos) << r.message;
  EXPECT_GT(r.step, 0u);
}

TEST(Stability, DetectsEnergyGrowth) {
  // A moving wall doing work is not a blow-up; pumping energy in by hand between checks is.
  DemSystem system = gas(5e-9, 5.0);
  StabilityMonitor monitor({}, rayleigh_time(Material{}, 0.95e-4));
  ASSERT_TRUE(run_checked(system, 200, 50, monitor).ok());
  for (auto& v : system.mutable_particles().velocity) v *= 2.0;
  const StabilityReport r = monitor.check(system);
  EXPECT_EQ(r.status, StabilityStatus::energy_growth) << r.message;
  EXPECT_NE(r.message.find("energy grew"), std::string::npos);
}

// A floor moving up strikes a grain and throws it back within about 50 steps, all between two checks 100
// steps apart: the probe's wallv_5_100 and wallv_20_100 scenes. The walls' power sampled at the checks alone
// booked almost none of that work, and the exact elastic rebound was called an energy blow-up.
TEST(Stability, AWallsWorkBetweenTwoChecksIsBooked) {
  const Material glass;
  const double radius = 1e-3, approach = 0.5;
  for (const double wall_speed : {5.0, 20.0}) {
    ParticleSystem grain;
    grain.add(Vec3(0.0, 0.0, 1.2e-3), radius, glass.density, Vec3(0.0, 0.0, -approach));
    FlatWall floor;
    floor.name = "floor";
    floor.velocity = Vec3(0.0, 0.0, wall_speed);
    const ContactLaw law = law_for(glass, glass, ContactParameters{});  // undamped; a normal impact: no slip
    DemSettings s;
    s.time_step = 0.1 * rayleigh_time(glass, radius);
    s.skin = 0.2 * radius;
    DemSystem system(std::move(grain), open_box(0.1), {floor}, law, law, GlobalDrag{}, s);
    const double before = kinetic_energy(system.particles()).total();
    StabilityMonitor monitor({}, rayleigh_time(glass, radius));
    const StabilityReport r = run_checked(system, 3000, 100, monitor);
    ASSERT_TRUE(r.ok()) << "floor at " << wall_speed << " m/s: " << r.message;
    ASSERT_FALSE(system.wall_contacts()[0].touching[0]) << "the grain should have left the floor";
    const double gain = kinetic_energy(system.particles()).total() - before;
    // the approach speed reversed in the floor's frame: the grain leaves at 2 v_floor + v_approach
    const double rebound = 2.0 * wall_speed + approach;
    const double elastic_gain = 0.5 * system.particles().mass[0] * (rebound * rebound - approach * approach);
    EXPECT_NEAR(gain / elastic_gain, 1.0, 1e-3) << "floor at " << wall_speed << " m/s";
    EXPECT_NEAR(wall_work(system) / gain, 1.0, 1e-4) << "floor at " << wall_speed << " m/s";
  }
}

TEST(Stability, TimeStepSweepFindsTheIntegratorLimit) {
  const Material glass;
  const double speed = 5.0;
  const double t_r = rayleigh_time(glass, 0.95e-4);
  const double t_c = hertz_contact_time(glass, 1e-4, speed);
  std::printf("dt sweep, colliding gas (phi 0.35, 5 m/s, mu 0.3, no damping); t_R = %.3g s, t_c(5 m/s) = %.3g s\n",
              t_r, t_c);
  std::printf("%10s %8s %8s  %s\n", "dt [s]", "dt/t_R", "dt/t_c", "outcome over 4e-6 s");
  double first_failure = 0.0;
  double last_stable = 0.0;
  for (double ratio = 0.05; ratio < 20.0; ratio *= 1.5) {
    const double dt = ratio * t_r;
    DemSystem system = gas(dt, speed);
    // strict energy bookkeeping: 1 % growth between checks, checked every step
    StabilityLimits strict;
    strict.max_energy_growth = 0.01;
    StabilityMonitor monitor(strict, t_r);
    const auto steps = static_cast<std::uint64_t>(4e-6 / dt) + 1;
    const StabilityReport r = run_checked(system, steps, 1, monitor);
    const int bar = static_cast<int>(40.0 * std::log(ratio / 0.05) / std::log(400.0));
    std::printf("%10.3g %8.3f %8.3f  %-8s |%s\n", dt, ratio, dt / t_c, r.ok() ? "stable" : "FAILS",
                std::string(static_cast<std::size_t>(std::max(0, bar)), r.ok() ? '=' : 'x').c_str());
    if (r.ok()) {
      EXPECT_EQ(first_failure, 0.0) << "stable again above a failing dt: " << ratio;
      last_stable = ratio;
    } else if (first_failure == 0.0) {
      first_failure = ratio;
      std::printf("           first failure: %s\n", r.message.c_str());
    }
  }
  // the usual practice (dt <= 0.2 t_R) must be safe, and the monitor must catch the integrator before a
  // contact is crossed in a single step (dt = t_c)
  EXPECT_GE(last_stable, 0.2);
  ASSERT_GT(first_failure, 0.0) << "no failure found in the sweep";
  EXPECT_LT(first_failure * t_r, t_c);
}

}  // namespace
}  // namespace pressrig::dem
