// The damping's time-step limit: the rates damping_rate finds against two-body modes worked out by hand, and
// a sweep of dt across the limit it predicts for a compressed fcc packing, where velocity-Verlet must turn
// from decaying to growing (and the stability monitor must stop the growing side at its first check).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "sim/dem/damping_rate.hpp"
#include "sim/dem/measurements.hpp"
#include "sim/dem/stability.hpp"
#include "sim/dem/time_scales.hpp"
#include "tests/dem/dem_test_scenes.hpp"

namespace pressrig::dem {
namespace {

using namespace testing;

constexpr double kRadius = 1e-4, kOverlap = 2e-7;

// The Brilliantov coefficient c = gamma 2^(-3/2) sqrt(d) of one contact.
double coefficient(double gamma) {
  return gamma * std::pow(2.0, -1.5) * std::sqrt(kOverlap);
}

DemSettings settings(double dt) {
  DemSettings s;
  s.time_step = dt;
  s.skin = 0.2 * kRadius;
  return s;
}

ContactLaw damped(double gamma_n, double gamma_t) {
  ContactParameters p;
  p.friction = 0.3;
  p.gamma_n = gamma_n;
  p.gamma_t = gamma_t;
  return law_for(Material{}, Material{}, p);
}

TEST(DampingRate, TwoGrainsDampTheirRelativeMotion) {
  // Normal: the relative velocity over m* = m/2, rate 2 c_n / m. Tangential: the contact point's slip takes
  // both translations and both spins (r^2 / I = 2.5 / m each), rate c_t (2 + 5) / m. One grain alone:
  // c_n / m along the normal, c_t / m across it, 2.5 c_t / m spinning.
  const Material glass;
  const double m = sphere_mass(kRadius, glass.density);
  for (const double ratio : {0.1, 1.0}) {
    const double gamma_n = 100.0, gamma_t = ratio * gamma_n;
    ParticleSystem g;
    g.add(Vec3(1e-3, 1e-3, 1e-3), kRadius, glass.density);
    g.add(Vec3(1e-3 + 2.0 * kRadius - kOverlap, 1e-3, 1e-3), kRadius, glass.density);
    const ContactLaw law = damped(gamma_n, gamma_t);
    const DemSystem system(std::move(g), open_box(1e-2), {}, law, law, GlobalDrag{}, settings(1e-9));
    const DampingRate rate = damping_rate(system, 0.0, std::numeric_limits<double>::infinity());
    const double cn = coefficient(gamma_n), ct = coefficient(gamma_t);
    EXPECT_NEAR(rate.fastest / (std::max(2.0 * cn, 7.0 * ct) / m), 1.0, 1e-9)
        << "gamma_t / gamma_n " << ratio;
    EXPECT_NEAR(rate.one_grain / (std::max({cn, ct, 2.5 * ct}) / m), 1.0, 1e-9)
        << "gamma_t / gamma_n " << ratio;
    EXPECT_TRUE(rate.iterated());
  }
}

TEST(DampingRate, AWallIsRigidAndDragDampsEveryGrain) {
  const Material glass;
  const double m = sphere_mass(kRadius, glass.density);
  const double gamma = 100.0;
  ParticleSystem g;
  g.add(Vec3(0.0, 0.0, kRadius - kOverlap), kRadius, glass.density);
  FlatWall floor;
  const ContactLaw law = damped(gamma, gamma);
  const DemSystem on_wall(std::move(g), open_box(1e-2), {floor}, law, law, GlobalDrag{}, settings(1e-9));
  // against a wall that does not move: c_n / m, and c_t (1 + 2.5) / m for the slip of translation and spin
  const double c = coefficient(gamma);
  EXPECT_NEAR(damping_rate(on_wall, 0.0, 1e300).fastest / (3.5 * c / m), 1.0, 1e-9);

  // Stokes drag alone: 6 pi eta r / m on translation, 8 pi eta r^3 / I = 20 pi eta r / m on spin
  ParticleSystem free;
  free.add(Vec3::Zero(), kRadius, glass.density);
  GlobalDrag drag;
  drag.viscosity = 2.0;
  const ContactLaw undamped = damped(0.0, 0.0);
  const DemSystem dragged(std::move(free), open_box(1e-2), {}, undamped, undamped, drag, settings(1e-9));
  const DampingRate rate = damping_rate(dragged, 0.0, 1e300);
  EXPECT_NEAR(rate.one_grain / (20.0 * std::numbers::pi * drag.viscosity * kRadius / m), 1.0, 1e-12);
  EXPECT_NEAR(rate.fastest / rate.one_grain, 1.0, 1e-9);

  // and without any damping there is nothing to bound
  ParticleSystem still;
  still.add(Vec3::Zero(), kRadius, glass.density);
  const DemSystem bare(std::move(still), open_box(1e-2), {}, undamped, undamped, GlobalDrag{},
                       settings(1e-9));
  EXPECT_EQ(damping_rate(bare, 0.0, 1e300).fastest, 0.0);
}

// An fcc crystal squeezed so that each of its 12 contacts per grain overlaps by kOverlap, at rest but for a
// tiny random jiggle, with contact damping strong enough that its limit comes before the elastic one.
DemSystem squeezed_fcc(double dt, double gamma_n) {
  const Material glass;
  const int cells = 3;
  const double a = std::sqrt(2.0) * (2.0 * kRadius - kOverlap);  // nearest neighbours at a / sqrt(2)
  ParticleSystem g;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> jiggle(0.0, 1e-6);  // [m/s]
  const Vec3 basis[4] = {Vec3(0, 0, 0), Vec3(0.5, 0.5, 0), Vec3(0.5, 0, 0.5), Vec3(0, 0.5, 0.5)};
  for (int x = 0; x < cells; ++x)
    for (int y = 0; y < cells; ++y)
      for (int z = 0; z < cells; ++z)
        for (const Vec3& b : basis)
          g.add(a * (Vec3(x + 0.25, y + 0.25, z + 0.25) + b), kRadius, glass.density,
                Vec3(jiggle(rng), jiggle(rng), jiggle(rng)));
  Box box;
  box.hi = Vec3::Constant(cells * a);
  const ContactLaw law = damped(gamma_n, 0.1 * gamma_n);
  return DemSystem(std::move(g), box, {}, law, law, GlobalDrag{}, settings(dt));
}

TEST(DampingRate, VelocityVerletFailsWhereThePredictedLimitIs) {
  const double gamma_n = 3000.0, t_r = rayleigh_time(Material{}, kRadius);
  const DampingRate rate = damping_rate(squeezed_fcc(1e-9, gamma_n), 0.0, 1e300);
  const double limit = 2.0 / rate.fastest;
  std::printf(
      "squeezed fcc, 108 grains, 12 contacts each, gamma_n %.0f: fastest damping rate %.4g 1/s "
      "(one grain %.4g, %d Lanczos steps), dt limit %.4g s = %.3f t_R\n",
      gamma_n, rate.fastest, rate.one_grain, rate.iterations, limit, limit / t_r);
  ASSERT_LT(limit, 0.2 * t_r) << "the damping's limit must come before the elastic one here";
  std::printf("%10s %8s  %-22s %s\n", "dt [s]", "dt/limit", "kinetic energy x", "monitor");
  for (const double fraction : {0.8, 0.95, 1.05, 1.2}) {
    DemSystem system = squeezed_fcc(fraction * limit, gamma_n);
    const double before = kinetic_energy(system.particles()).total();
    system.run(400);
    const double growth = kinetic_energy(system.particles()).total() / before;
    StabilityMonitor monitor({}, t_r);
    const StabilityReport verdict = monitor.check(squeezed_fcc(fraction * limit, gamma_n));
    std::printf("%10.4g %8.2f  %-22.3g %s\n", fraction * limit, fraction, growth,
                verdict.ok() ? "stable" : "damping_unstable");
    if (fraction < 1.0) {
      EXPECT_LT(growth, 0.1) << "dt " << fraction << " of the limit: the jiggle should have died down";
      EXPECT_TRUE(verdict.ok()) << verdict.message;
    } else {
      EXPECT_GT(growth, 1e3) << "dt " << fraction << " of the limit: the fastest mode should have grown";
      ASSERT_EQ(verdict.status, StabilityStatus::damping_unstable) << verdict.message;
      EXPECT_EQ(verdict.step, 0u);
      EXPECT_NE(verdict.message.find("velocity-Verlet needs it below 2"), std::string::npos)
          << verdict.message;
      EXPECT_NE(verdict.message.find("dt below"), std::string::npos) << verdict.message;
    }
  }
}

}  // namespace
}  // namespace pressrig::dem
