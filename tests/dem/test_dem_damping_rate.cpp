// The damping's time-step limit: the rates damping_rate finds against two-body modes worked out by hand, and
// a sweep of dt across the limit it predicts for a compressed fcc packing, where velocity-Verlet must turn
// from decaying to growing (and the stability monitor must stop the growing side at its first check).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include "sim/dem/damping_rate.hpp"
#include "sim/dem/measurements.hpp"
#include "sim/dem/packing_reader.hpp"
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

// The monitor's screen of `system`, fed as the monitor feeds it.
// One grain in an open box with Stokes drag alone.
DemSystem one_dragged_grain(const GlobalDrag& drag) {
  const Material glass;
  ParticleSystem free;
  free.add(Vec3::Zero(), kRadius, glass.density);
  const ContactLaw undamped = damped(0.0, 0.0);
  return DemSystem(std::move(free), open_box(1e-2), {}, undamped, undamped, drag, settings(1e-9));
}

double screen_bound(const DemSystem& system) {
  DampingScreen screen(system);
  system.for_each_contact([&](const ContactView& c) { screen.add(c); });
  return screen.bound();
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
    const DampingRate rate = damping_rate(system);
    const double cn = coefficient(gamma_n), ct = coefficient(gamma_t);
    EXPECT_NEAR(rate.fastest / (std::max(2.0 * cn, 7.0 * ct) / m), 1.0, 1e-9)
        << "gamma_t / gamma_n " << ratio;
    EXPECT_NEAR(rate.one_grain / (std::max({cn, ct, 2.5 * ct}) / m), 1.0, 1e-9)
        << "gamma_t / gamma_n " << ratio;
    EXPECT_TRUE(rate.converged);
    EXPECT_GE(screen_bound(system), rate.fastest);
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
  EXPECT_NEAR(damping_rate(on_wall).fastest / (3.5 * c / m), 1.0, 1e-9);
  EXPECT_GE(screen_bound(on_wall), damping_rate(on_wall).fastest);

  // Stokes drag alone: 6 pi eta r / m on translation, 8 pi eta r^3 / I = 20 pi eta r / m on spin
  GlobalDrag drag;
  drag.viscosity = 2.0;
  const DemSystem dragged = one_dragged_grain(drag);
  const DampingRate rate = damping_rate(dragged);
  const double spin_rate = 20.0 * std::numbers::pi * drag.viscosity * kRadius / m;
  EXPECT_NEAR(rate.one_grain / spin_rate, 1.0, 1e-12);
  EXPECT_NEAR(rate.fastest / rate.one_grain, 1.0, 1e-9);
  EXPECT_GE(screen_bound(dragged), rate.fastest);

  // LAMMPS's fix viscous with a zero coefficient leaves the Stokes torque alone: it is still damping, and at
  // a time step past 2 / its rate the monitor stops the run (the spin flips sign and grows every step)
  ParticleSystem spinning;
  spinning.add(Vec3::Zero(), kRadius, glass.density, Vec3::Zero(), Vec3(0.0, 0.0, 1.0));
  GlobalDrag torque_only = drag;
  torque_only.fixed_coefficient = 0.0;
  const ContactLaw undamped = damped(0.0, 0.0);
  DemSystem spun(std::move(spinning), open_box(1e-2), {}, undamped, undamped, torque_only,
                 settings(2.2 / spin_rate));
  EXPECT_NEAR(damping_rate(spun).fastest / spin_rate, 1.0, 1e-12);
  StabilityMonitor monitor({}, rayleigh_time(glass, kRadius));
  const StabilityReport verdict = monitor.check(spun);
  EXPECT_EQ(verdict.status, StabilityStatus::damping_unstable) << verdict.message;
  spun.run(2);  // (the first step's kick takes the torque of the set-up evaluation)
  const double early = std::abs(spun.particles().angular_velocity[0].z());
  spun.run(18);
  EXPECT_NEAR(std::abs(spun.particles().angular_velocity[0].z()) / early, std::pow(1.2, 18),
              1e-6 * std::pow(1.2, 18));

  // and without any damping there is nothing to bound
  ParticleSystem still;
  still.add(Vec3::Zero(), kRadius, glass.density);
  const DemSystem bare(std::move(still), open_box(1e-2), {}, undamped, undamped, GlobalDrag{},
                       settings(1e-9));
  EXPECT_EQ(damping_rate(bare).fastest, 0.0);
}

// The reach at an overlap is the rate of one grain's contact at that overlap, as the screen bounds it: no
// less than what damping_rate finds for a pair that overlaps so (the same when gamma_t = gamma_n, whose slip
// mode is the fastest), 12 times its contacts' part with a grain's fill of them, and the drag's rate added.
TEST(DampingRate, TheReachAtAnOverlapBoundsAPairOverlappingSo) {
  const Material glass;
  const double m = sphere_mass(kRadius, glass.density);
  const double fraction = kOverlap / kRadius;
  for (const double ratio : {0.1, 1.0}) {
    ParticleSystem g;
    g.add(Vec3(1e-3, 1e-3, 1e-3), kRadius, glass.density);
    g.add(Vec3(1e-3 + 2.0 * kRadius - kOverlap, 1e-3, 1e-3), kRadius, glass.density);
    const ContactLaw law = damped(100.0, ratio * 100.0);
    const DemSystem pair(std::move(g), open_box(1e-2), {}, law, law, GlobalDrag{}, settings(1e-9));
    const DampingReach reach = damping_reach(pair, fraction);
    const double fastest = damping_rate(pair).fastest;
    EXPECT_GE(reach.one_contact, fastest * (1.0 - 1e-12)) << "gamma_t / gamma_n " << ratio;
    if (ratio == 1.0) {
      EXPECT_NEAR(reach.one_contact / fastest, 1.0, 1e-9);
    }
  }
  GlobalDrag drag;
  drag.viscosity = 2.0;
  const DemSystem dragged = one_dragged_grain(drag);
  const DampingReach reach = damping_reach(dragged, 0.05);
  EXPECT_NEAR(reach.one_contact / (20.0 * std::numbers::pi * drag.viscosity * kRadius / m), 1.0, 1e-12);
}

DemSystem squeezed_fcc(double dt, double gamma_n, int cells = 3, double tangential_ratio = 0.1);

// The monitor keeps nothing of a check's damping for the next: contacts that close elsewhere are judged as
// they are. A first version kept the last iteration's ratio of the fastest rate to the largest one-grain rate
// while that one-grain rate stayed put: here a grain on a floor (rate c_n / m) sets it, then a pair closes
// whose grains have that same one-grain rate but whose relative mode is damped twice as fast.
TEST(DampingRate, AMonitorJudgesEachCheckAfresh) {
  const Material glass;
  ParticleSystem g;
  g.add(Vec3(0.0, 0.0, kRadius - kOverlap), kRadius, glass.density);  // on the floor
  g.add(Vec3(2e-3, 0.0, 1e-3), kRadius, glass.density);               // a pair, apart
  g.add(Vec3(3e-3, 0.0, 1e-3), kRadius, glass.density);
  FlatWall floor;
  const ContactLaw law = damped(3000.0, 0.0);
  const double m = sphere_mass(kRadius, glass.density), cn = coefficient(3000.0);
  DemSystem system(std::move(g), open_box(1e-2), {floor}, law, law, GlobalDrag{},
                   settings(2.0 / (1.5 * cn / m)));
  StabilityLimits limits;
  limits.check_energy = false;  // closing the pair by hand adds its elastic energy
  StabilityMonitor monitor(limits, rayleigh_time(glass, kRadius));
  ASSERT_TRUE(monitor.check(system).ok()) << "the floor's grain alone: rate x dt 1.33";
  ASSERT_NEAR(damping_rate(system).fastest / (cn / m), 1.0, 1e-9);
  system.mutable_particles().position[2] = Vec3(2e-3 + 2.0 * kRadius - kOverlap, 0.0, 1e-3);
  system.refresh();
  const DampingRate closed = damping_rate(system);
  ASSERT_NEAR(closed.one_grain / (cn / m), 1.0, 1e-9) << "the largest one-grain rate did not change";
  ASSERT_NEAR(closed.fastest / (2.0 * cn / m), 1.0, 1e-9);
  EXPECT_EQ(monitor.check(system).status, StabilityStatus::damping_unstable);
}

// A damping so strong that the iteration's numbers leave double range (a probe's gamma_n of 1e200 had the
// tridiagonal solver spin for seconds) is decided by the one-grain rate, a lower bound, without iterating.
TEST(DampingRate, ADampingBeyondAnyTimeStepIsStoppedWithoutIterating) {
  const Material glass;
  ParticleSystem g;
  g.add(Vec3(0.0, 0.0, 1e-3), kRadius, glass.density);
  g.add(Vec3(2.0 * kRadius - kOverlap, 0.0, 1e-3), kRadius, glass.density);
  const ContactLaw law = damped(1e200, 1e200);
  const DemSystem system(std::move(g), open_box(1e-2), {}, law, law, GlobalDrag{}, settings(1e-9));
  const DampingRate decided = damping_rate(system, {.decide_below = 2.0 / 1e-9});
  EXPECT_EQ(decided.iterations, 0);
  EXPECT_GE(decided.fastest * 1e-9, 2.0);
  StabilityMonitor monitor({}, rayleigh_time(glass, kRadius));
  const StabilityReport verdict = monitor.check(system);
  EXPECT_EQ(verdict.status, StabilityStatus::damping_unstable) << verdict.message;
  EXPECT_EQ(monitor.cost().damping_iterations, 0u);
  const DampingRate plain = damping_rate(system);  // no limit: iterates, and stops at the overflow
  EXPECT_GE(plain.fastest, decided.fastest);
}

// An iteration cut short is a lower bound, and says it did not converge.
TEST(DampingRate, AnIterationCutShortIsALowerBound) {
  const DemSystem crystal = squeezed_fcc(1e-9, 3000.0);
  const DampingRate full = damping_rate(crystal), cut = damping_rate(crystal, {.max_iterations = 3});
  ASSERT_TRUE(full.converged);
  EXPECT_FALSE(cut.converged);
  EXPECT_EQ(cut.iterations, 3);
  EXPECT_LE(cut.fastest, full.fastest);
  EXPECT_GE(cut.fastest, cut.one_grain);
}

// An fcc crystal squeezed so that each of its 12 contacts per grain overlaps by kOverlap, at rest but for a
// tiny random jiggle, with contact damping strong enough that its limit comes before the elastic one.
DemSystem squeezed_fcc(double dt, double gamma_n, int cells, double tangential_ratio) {
  const Material glass;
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
  const ContactLaw law = damped(gamma_n, tangential_ratio * gamma_n);
  GlobalDrag drag;
  drag.viscosity = 1.0;
  return DemSystem(std::move(g), box, {}, law, law, drag, settings(dt));
}

// The operator is the integrator's own damping: the forces and torques of `refresh()` with one velocity or
// spin component set, less those at rest, are a column of -C. Its largest eigenvalue (scaled by the masses
// and inertias) against damping_rate's, on a crystal whose spins and tangential dampers matter.
TEST(DampingRate, TheRateIsThatOfTheIntegratorsDampingForces) {
  DemSystem system = squeezed_fcc(1e-9, 3000.0, 2, 1.0);
  auto& p = system.mutable_particles();
  for (auto& v : p.velocity) v.setZero();
  const std::size_t n = p.size(), dofs = 6 * n;
  system.refresh();
  const std::vector<Vec3> rest_force = system.particles().force, rest_torque = system.particles().torque;
  Eigen::MatrixXd c(dofs, dofs);
  for (std::size_t k = 0; k < dofs; ++k) {
    const std::size_t grain = k / 6, axis = k % 3;
    const bool spin = (k % 6) >= 3;
    const double step = spin ? 1e-6 / p.radius[grain] : 1e-6;  // the contact points move at 1e-6 m/s
    (spin ? p.angular_velocity : p.velocity)[grain][static_cast<Eigen::Index>(axis)] = step;
    system.refresh();
    for (std::size_t g = 0; g < n; ++g)
      for (int a = 0; a < 3; ++a) {
        const auto row = static_cast<Eigen::Index>(6 * g);
        const auto col = static_cast<Eigen::Index>(k);
        c(row + a, col) = -(system.particles().force[g][a] - rest_force[g][a]) / step;
        c(row + 3 + a, col) = -(system.particles().torque[g][a] - rest_torque[g][a]) / step;
      }
    (spin ? p.angular_velocity : p.velocity)[grain][static_cast<Eigen::Index>(axis)] = 0.0;
  }
  Eigen::VectorXd scale(dofs);
  for (std::size_t k = 0; k < dofs; ++k)
    scale[static_cast<Eigen::Index>(k)] = std::sqrt((k % 6) >= 3 ? p.inv_inertia[k / 6] : p.inv_mass[k / 6]);
  const Eigen::MatrixXd scaled = scale.asDiagonal() * c * scale.asDiagonal();
  // symmetric but for the lever arms: the slip takes r w, the torque r - d/2 (1e-3 of r here)
  EXPECT_LT((scaled - scaled.transpose()).norm(), 1e-3 * scaled.norm());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> exact(0.5 * (scaled + scaled.transpose()),
                                                       Eigen::EigenvaluesOnly);
  const double largest = exact.eigenvalues()[exact.eigenvalues().size() - 1];
  const DampingRate rate = damping_rate(system);
  // the operator takes the lever arms as r, the force loop as r - d/2 (1e-3 of r here): never below it
  EXPECT_GE(rate.fastest / largest, 1.0 - 1e-9);
  EXPECT_LE(rate.fastest / largest, 1.0 + 2e-3);
  EXPECT_GE(rate.fastest, rate.one_grain);
  EXPECT_GE(screen_bound(system), largest);
}

// The 4000-grain packing of the LAMMPS comparison (1 MPa, Z = 4.5) with the paper's damping law, strong: a
// disordered spectrum, where the top Ritz pair takes tens of iterations to settle.
DemSystem damped_packing(double gamma_n) {
  Packing packing = read_lammps_data_file(std::string(PRESSRIG_LAMMPS_BENCH_DIR) + "/packed.data");
  return DemSystem(std::move(packing.particles), packing.box, {}, damped(gamma_n, gamma_n),
                   damped(gamma_n, gamma_n), GlobalDrag{}, settings(1e-12));
}

// Kuczynski and Wozniakowski's bound as the test works it out from each step's Ritz value alone: the lowest
// over the first k steps of max(theta_j, one-grain rate) / (1 - eps_j), sqrt(eps_j) = log odds / (2j - 1),
// the log odds ln(1.648 sqrt(6n) 300 / (1e-9 / 2)) for n grains, the default 300 steps and its half of the
// failure chance.
double expected_any_spectrum_bound(const DemSystem& system, int k) {
  const double n = static_cast<double>(system.particles().size());
  const double log_odds = std::log(1.648 * std::sqrt(6.0 * n) * 300.0 / (0.5 * kUpperBoundFailure));
  double bound = std::numeric_limits<double>::infinity();
  for (int j = 1; j <= k; ++j) {
    const double root_eps = log_odds / (2.0 * j - 1.0);
    if (root_eps < 1.0)  // fastest after j steps: the top Ritz value, or the one-grain rate if larger
      bound =
          std::min(bound, damping_rate(system, {.max_iterations = j}).fastest / (1.0 - root_eps * root_eps));
  }
  return bound;
}

// Asked only whether the fastest rate is below a limit, the iteration stops as soon as its upper bound is:
// with the limit at 1.5 times the rate, in 20 iterations, where settling it takes 48-51 (the bound for any
// spectrum alone would take 29). Both bounds are above the settled rate at each of the starts (one per step
// count), the one for any spectrum is the theorem's, and the estimate is still a lower bound.
TEST(DampingRate, AnUpperBoundDecidesBeforeTheRateSettles) {
  DemSystem system = damped_packing(2000.0);
  for (int start = 0; start < 4; ++start) {
    system.run(1);
    const DampingRate settled = damping_rate(system);
    ASSERT_TRUE(settled.converged);
    ASSERT_GT(settled.iterations, 30);
    const double limit = 1.5 * settled.fastest;
    const DampingRate decided = damping_rate(system, {.decide_below = limit});
    std::printf(
        "start %d: settled at %.6g 1/s in %d iterations; below %.6g 1/s after %d (upper bound %.6g)\n", start,
        settled.fastest, settled.iterations, limit, decided.iterations, decided.upper);
    EXPECT_FALSE(decided.converged);
    EXPECT_LT(decided.upper, limit);
    EXPECT_GE(decided.upper, settled.fastest);
    EXPECT_LE(decided.fastest, settled.fastest * (1.0 + 1e-9));
    EXPECT_LT(2 * decided.iterations, settled.iterations);
    EXPECT_GE(decided.upper_any_spectrum, settled.fastest);
    EXPECT_GE(decided.upper_polynomial, settled.fastest);
    EXPECT_EQ(decided.upper, std::min(decided.upper_any_spectrum, decided.upper_polynomial));
    if (start == 0) {
      EXPECT_NEAR(decided.upper_any_spectrum / expected_any_spectrum_bound(system, decided.iterations), 1.0,
                  1e-12);
      EXPECT_GE(damping_rate(system, {.max_iterations = decided.iterations - 1}).upper, limit)
          << "it went on past its answer";
    }
    // ten iterations are too few for the bound for any spectrum (2k - 1 is below its log odds, 29.3 for a
    // cap of 10), not for the polynomial's
    const DampingRate ten = damping_rate(system, {.decide_below = limit, .max_iterations = 10});
    EXPECT_TRUE(std::isinf(ten.upper_any_spectrum));
    EXPECT_TRUE(std::isfinite(ten.upper_polynomial));
    EXPECT_GE(ten.upper_polynomial, settled.fastest);
  }
}

// The Lanczos polynomial's bound on its own. One step: p_1 = (lambda - alpha_1) / beta_1, so the bound is
// alpha_1 + beta_1 / gamma. Then Lanczos on diagonal matrices whose spectra are known (3000 modes, the top
// one apart, or bunched with others): from 200 random starts, with gamma for a failure chance of 1e-3, the
// bound is never below the largest eigenvalue, and after 40 steps it is within 5 % of it; with gamma = 1
// (the start's component along the top mode not allowed for) it falls below in most starts after 5 steps.
TEST(DampingRate, TheLanczosPolynomialBoundsTheLargestEigenvalue) {
  const std::vector<double> one_alpha{2.0}, one_beta{0.5};
  EXPECT_NEAR(lanczos_polynomial_bound(one_alpha, one_beta, 2.0, std::log(1e3)), 2.0 + 0.5e3, 1e-9);
  const int n = 3000;
  std::mt19937_64 random(5);
  std::normal_distribution<double> gaussian;
  const double log_inverse_gamma = -std::log(1e-3 * std::sqrt(std::numbers::pi / (2.0 * n)));
  for (const bool bunched : {false, true}) {
    Eigen::VectorXd spectrum(n);
    for (int i = 0; i < n; ++i) spectrum[i] = bunched ? 1.0 - 1e-4 * (n - 1 - i) / 10.0 : 0.9 * i / (n - 1);
    spectrum[n - 1] = 1.0;
    int below_without_gamma = 0, loose = 0;
    for (int start = 0; start < 200; ++start) {
      Eigen::VectorXd q(n), previous = Eigen::VectorXd::Zero(n);
      for (int i = 0; i < n; ++i) q[i] = gaussian(random);
      q.normalize();
      std::vector<double> alpha, beta;
      for (int k = 1; k <= 40; ++k) {
        Eigen::VectorXd w = spectrum.cwiseProduct(q);
        alpha.push_back(q.dot(w));
        w -= alpha.back() * q + (beta.empty() ? 0.0 : beta.back()) * previous;
        beta.push_back(w.norm());
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ritz;
        ritz.computeFromTridiagonal(Eigen::Map<Eigen::VectorXd>(alpha.data(), k),
                                    Eigen::Map<Eigen::VectorXd>(beta.data(), k - 1), Eigen::EigenvaluesOnly);
        const double theta = ritz.eigenvalues()[k - 1];
        ASSERT_GE(lanczos_polynomial_bound(alpha, beta, theta, log_inverse_gamma), 1.0)
            << "start " << start << ", step " << k << (bunched ? ", bunched" : "");
        if (k == 5) below_without_gamma += lanczos_polynomial_bound(alpha, beta, theta, 0.0) < 1.0;
        if (k == 40) loose += lanczos_polynomial_bound(alpha, beta, theta, log_inverse_gamma) > 1.05;
        previous = q;
        q = w / beta.back();
      }
    }
    EXPECT_EQ(loose, 0) << (bunched ? "bunched" : "apart");
    EXPECT_GT(below_without_gamma, 100) << (bunched ? "bunched" : "apart");
  }
}

// A finder asked again keeps nothing but its buffers' capacity: after a large system and a small one, each
// answer is the fresh function's, to the bit.
TEST(DampingRate, AFinderAskedAgainAnswersAsAFreshOne) {
  const DemSystem packing = damped_packing(2000.0), crystal = squeezed_fcc(1e-9, 3000.0, 2, 1.0);
  DampingRateFinder finder;
  for (const DemSystem* system : {&packing, &crystal, &packing, &crystal}) {
    const DampingRate again = finder(*system), fresh = damping_rate(*system);
    EXPECT_EQ(again.fastest, fresh.fastest);
    EXPECT_EQ(again.one_grain, fresh.one_grain);
    EXPECT_EQ(again.grain, fresh.grain);
    EXPECT_EQ(again.iterations, fresh.iterations);
    EXPECT_EQ(again.upper, fresh.upper);
  }
  DampingRateFinder moved = std::move(finder);
  EXPECT_EQ(finder(crystal).fastest, moved(crystal).fastest) << "a moved-from finder still answers";
}

// A limit below the rate is not decided early: the iteration settles, and the rate is above the limit. A
// limit just above it is not decided by the settling: a settled Ritz value is near an eigenvalue, not surely
// the largest, so the iteration goes on until the bound is below the limit (1 % above: after 48-51).
TEST(DampingRate, OnlyTheBoundDecidesALimitAboveTheRate) {
  const DemSystem system = damped_packing(2000.0);
  const DampingRate settled = damping_rate(system);
  const DampingRate below = damping_rate(system, {.decide_below = 0.9 * settled.fastest});
  EXPECT_TRUE(below.converged);
  EXPECT_EQ(below.iterations, settled.iterations);
  EXPECT_EQ(below.fastest, settled.fastest);
  const DampingRate above = damping_rate(system, {.decide_below = 1.01 * settled.fastest});
  std::printf(
      "settled in %d iterations; a limit 1 %% above decided after %d (upper bound %.6g of the rate)\n",
      settled.iterations, above.iterations, above.upper / settled.fastest);
  EXPECT_TRUE(above.converged);
  EXPECT_GT(above.iterations, settled.iterations);
  EXPECT_LT(above.upper, 1.01 * settled.fastest);
  EXPECT_GE(above.upper, settled.fastest);
}

// The monitor asks only whether the rate is below 2/dt: on the damped packing at 2/3 of the limit it is
// answered in the bound's iterations, fewer than settling takes; at 0.98 of it the run goes on, at 1.02 it
// stops.
TEST(DampingRate, TheMonitorDecidesOnTheBound) {
  DemSystem system = damped_packing(2000.0);
  const DampingRate settled = damping_rate(system);
  const double t_r = rayleigh_time(Material{}, kRadius);
  for (const double fraction : {2.0 / 3.0, 0.98, 1.02}) {
    system.set_time_step(fraction * 2.0 / settled.fastest);
    StabilityMonitor monitor({}, t_r);
    const StabilityReport verdict = monitor.check(system);
    ASSERT_EQ(monitor.cost().damping_iterated, 1u) << "the screen should not prove this packing stable";
    const auto iterations = monitor.cost().damping_iterations;
    std::printf("rate x dt %.2f: %s after %llu iterations\n", 2.0 * fraction,
                verdict.ok() ? "stable" : "unstable", static_cast<unsigned long long>(iterations));
    if (fraction < 1.0) {
      EXPECT_TRUE(verdict.ok()) << verdict.message;
      const auto asked = damping_rate(system, {.decide_below = 2.0 / system.settings().time_step});
      EXPECT_EQ(iterations, static_cast<unsigned long long>(asked.iterations));
      if (fraction < 0.9) {
        EXPECT_LT(iterations, static_cast<unsigned long long>(settled.iterations));
      }
    } else {
      EXPECT_EQ(verdict.status, StabilityStatus::damping_unstable) << verdict.message;
      EXPECT_NE(verdict.message.find("grows by a factor"), std::string::npos) << verdict.message;
    }
  }
}

TEST(DampingRate, VelocityVerletFailsWhereThePredictedLimitIs) {
  const double gamma_n = 3000.0, t_r = rayleigh_time(Material{}, kRadius);
  const DampingRate rate = damping_rate(squeezed_fcc(1e-9, gamma_n));
  const double limit = 2.0 / rate.fastest;
  std::printf(
      "squeezed fcc, 108 grains, 12 contacts each, gamma_n %.0f: fastest damping rate %.4g 1/s "
      "(one grain %.4g, %d Lanczos steps), dt limit %.4g s = %.3f t_R\n",
      gamma_n, rate.fastest, rate.one_grain, rate.iterations, limit, limit / t_r);
  ASSERT_TRUE(rate.converged);
  ASSERT_LT(limit, 0.2 * t_r) << "the damping's limit must come before the elastic one here";
  std::printf("%10s %8s  %-24s %s\n", "dt [s]", "dt/limit", "peak kinetic energy x", "monitor");
  for (const double fraction : {0.8, 0.97, 1.03, 1.2}) {
    DemSystem system = squeezed_fcc(fraction * limit, gamma_n);
    const double before = kinetic_energy(system.particles()).total();
    double peak = before;
    for (int k = 0; k < 300; ++k) {  // the growth saturates (the contacts' clamp) and decays: take its peak
      system.run(1);
      peak = std::max(peak, kinetic_energy(system.particles()).total());
    }
    StabilityMonitor monitor({}, t_r);
    const StabilityReport verdict = monitor.check(squeezed_fcc(fraction * limit, gamma_n));
    std::printf("%10.4g %8.2f  %-24.3g %s\n", fraction * limit, fraction, peak / before,
                verdict.ok() ? "stable" : "damping_unstable");
    if (fraction < 1.0) {
      EXPECT_LT(peak / before, 1.5) << "dt " << fraction << " of the limit: the jiggle should not grow";
      EXPECT_TRUE(verdict.ok()) << verdict.message;
    } else {
      EXPECT_GT(peak / before, 1e3) << "dt " << fraction << " of the limit: the fastest mode should grow";
      ASSERT_EQ(verdict.status, StabilityStatus::damping_unstable) << verdict.message;
      EXPECT_EQ(verdict.step, 0u);
      EXPECT_NE(verdict.message.find("velocity-Verlet needs it below 2"), std::string::npos)
          << verdict.message;
      EXPECT_NE(verdict.message.find("dt below"), std::string::npos) << verdict.message;
      StabilityLimits unchecked;
      unchecked.check_damping = false;
      EXPECT_TRUE(StabilityMonitor(unchecked, t_r).check(squeezed_fcc(fraction * limit, gamma_n)).ok());
    }
  }
}

}  // namespace
}  // namespace pressrig::dem
