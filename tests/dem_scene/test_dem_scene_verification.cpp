// The shipped verification scenes (sim/dem/scenes/impact_*.json, gas_energy_conservation.json), each run as a
// user runs it, through the scene file and run_scene, and held to the theory it states. The expected values
// are computed here from the scene's own material and grains, so a scene edited into a different case is
// still checked against its theory, and a scene whose values drift from the case it names fails.
// (tests/dem holds the same cases built in C++, with angle, speed and damping sweeps.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "dem_scene/load_scene.hpp"
#include "sim/dem/material.hpp"
#include "sim/dem/scene.hpp"
#include "tests/dem/impact_runner.hpp"

namespace pressrig::dem {
namespace {

Scene shipped(const std::string& name) {
  return dem_scene::load_scene_file(std::string(PRESSRIG_DEM_SCENES_DIR) + "/" + name).scene;
}

double mass_of(const Scene& s, double radius) {
  return testing::sphere_mass(radius, s.material.density);
}

using Hertz = testing::HertzImpact;  // Hertz theory of a normal elastic impact at approach speed v

// What a run of an impact scene recorded: every contact snapshot and the tracked grains' last state.
struct ImpactRun {
  SceneResult result;
  double max_overlap = 0.0;
  double max_normal_force = 0.0;
  double worst_hertz_deviation =
      0.0;  // of |F_n - Hertz(d)| over the run, relative to the theory's peak force
  std::uint64_t contact_snapshots = 0;
  std::vector<TrajectoryRow> last;  // the tracked grains at the last trajectory step, in id order
};

ImpactRun run_impact_scene(const Scene& scene, const Hertz& theory) {
  ImpactRun run;
  SceneCallbacks callbacks;
  const double peak = theory.max_force();
  callbacks.contacts = [&](std::uint64_t, double, const std::vector<ContactRow>& rows) {
    if (!rows.empty()) ++run.contact_snapshots;
    for (const ContactRow& c : rows) {
      const double normal_force = c.force_on_i.dot(c.normal);
      run.max_overlap = std::max(run.max_overlap, c.overlap);
      run.max_normal_force = std::max(run.max_normal_force, normal_force);
      run.worst_hertz_deviation =
          std::max(run.worst_hertz_deviation, std::abs(normal_force - theory.force(c.overlap)) / peak);
    }
  };
  callbacks.trajectory = [&](const std::vector<TrajectoryRow>& rows) {
    run.last = rows;
    std::sort(run.last.begin(), run.last.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  };
  run.result = run_scene(scene, callbacks);
  return run;
}

// d_max within 0.1 %, F_max within 0.2 % and t_c within 0.5 % of Hertz (as tests/dem holds the C++ cases),
// and the force-overlap curve Hertz's at every recorded step.
void expect_hertz(const Scene& scene, const ImpactRun& run, const Hertz& theory) {
  ASSERT_EQ(scene.contacts_every, 1u) << "the contact time is counted in snapshots";
  const double contact_time = static_cast<double>(run.contact_snapshots) * run.result.time_step;
  std::printf("%s: d_max / Hertz %.6f, F_max / Hertz %.6f, t_c / Hertz %.6f, force-overlap deviation %.2e\n",
              scene.name.c_str(), run.max_overlap / theory.max_overlap(),
              run.max_normal_force / theory.max_force(), contact_time / theory.contact_time(),
              run.worst_hertz_deviation);
  EXPECT_NEAR(run.max_overlap / theory.max_overlap(), 1.0, 1e-3);
  EXPECT_NEAR(run.max_normal_force / theory.max_force(), 1.0, 2e-3);
  EXPECT_NEAR(contact_time / theory.contact_time(), 1.0, 5e-3);
  EXPECT_LT(run.worst_hertz_deviation, 1e-9) << "the force-overlap curve is Hertz's at every step";
}

void expect_completed(const Scene& scene, const ImpactRun& run) {
  EXPECT_TRUE(run.result.stability.ok()) << run.result.stability.message;
  EXPECT_EQ(run.result.steps_done, scene.steps);
  ASSERT_EQ(run.last.size(), scene.tracked_ids.size());
  EXPECT_EQ(run.last.front().step, scene.steps) << "the last trajectory row is the run's end";
}

TEST(VerificationScenes, GlassSpheresImpactFollowsHertz) {  // Chung & Ooi test 1
  const Scene scene = shipped("impact_glass_spheres.json");
  ASSERT_EQ(scene.particles.grains.size(), 2u);
  const ListedGrain& a = scene.particles.grains[0];
  const ListedGrain& b = scene.particles.grains[1];
  ASSERT_EQ(a.radius, b.radius);
  const double v = (a.velocity - b.velocity).norm();
  const Hertz theory{pair_moduli(scene.material, scene.material).e_star, a.radius / 2,
                     mass_of(scene, a.radius) / 2, v};
  const ImpactRun run = run_impact_scene(scene, theory);
  ASSERT_NO_FATAL_FAILURE(expect_completed(scene, run));
  ASSERT_NO_FATAL_FAILURE(expect_hertz(scene, run, theory));
  // elastic and head-on: each sphere leaves with the other's incoming velocity, and without spin
  EXPECT_LT((run.last[0].velocity - b.velocity).norm(), 1e-4 * v);
  EXPECT_LT((run.last[1].velocity - a.velocity).norm(), 1e-4 * v);
  EXPECT_LT(run.last[0].angular_velocity.norm(), 1e-9);
}

TEST(VerificationScenes, AluminiumSphereOnARigidPlaneFollowsHertz) {  // Chung & Ooi test 2
  const Scene scene = shipped("impact_aluminium_on_rigid_plane.json");
  ASSERT_EQ(scene.particles.grains.size(), 1u);
  ASSERT_EQ(scene.walls.size(), 1u);
  ASSERT_TRUE(std::isinf(scene.wall_material.shear_modulus)) << "the plane is rigid";
  const ListedGrain& g = scene.particles.grains[0];
  const double v = g.velocity.norm();
  const Hertz theory{pair_moduli(scene.material, scene.wall_material).e_star, g.radius,
                     mass_of(scene, g.radius), v};
  // against the rigid plane E* is the sphere's plane-strain modulus alone
  EXPECT_NEAR(theory.e_star,
              scene.material.youngs_modulus() / (1.0 - std::pow(scene.material.poisson_ratio, 2)),
              1e-9 * theory.e_star);
  const ImpactRun run = run_impact_scene(scene, theory);
  ASSERT_NO_FATAL_FAILURE(expect_completed(scene, run));
  ASSERT_NO_FATAL_FAILURE(expect_hertz(scene, run, theory));
  EXPECT_LT((run.last[0].velocity + g.velocity).norm(), 1e-4 * v) << "rebounds at its incoming speed";
}

TEST(VerificationScenes, ObliqueAluminaImpactSlidesAsRigidBodyTheorySays) {  // Chung & Ooi test 6
  const Scene scene = shipped("impact_oblique_alumina_45deg.json");
  ASSERT_EQ(scene.particles.grains.size(), 1u);
  const ListedGrain& g = scene.particles.grains[0];
  const double mu = scene.wall_contact.friction;
  const double v_n = -g.velocity.z(), v_t = g.velocity.x();
  ASSERT_GT(v_n, 0.0);
  EXPECT_NEAR(std::atan2(v_t, v_n) * 180.0 / std::numbers::pi, 45.0, 1e-9) << "the angle the scene names";
  EXPECT_NEAR(g.velocity.norm(), 3.9, 1e-12);
  const Hertz theory{pair_moduli(scene.material, scene.wall_material).e_star, g.radius,
                     mass_of(scene, g.radius), v_n};
  const ImpactRun run = run_impact_scene(scene, theory);
  ASSERT_NO_FATAL_FAILURE(expect_completed(scene, run));
  const TrajectoryRow& after = run.last[0];
  const double e = after.velocity.z() / v_n;
  const double e_t = after.velocity.x() / v_t;
  const double r_omega = g.radius * after.angular_velocity.y();
  std::printf("oblique 45 deg: e %.6f, e_t %.6f (theory %.6f), R omega / full slip %.6f\n", e, e_t,
              1.0 - mu * (1.0 + e) * v_n / v_t, r_omega / (2.5 * mu * (1.0 + e) * v_n));
  EXPECT_NEAR(e, 1.0, 1e-3) << "no damping: elastic in the normal direction";
  ASSERT_GT(v_t / v_n, 3.5 * mu * (1.0 + e)) << "the scene is in gross sliding";
  const double expected_e_t = 1.0 - mu * (1.0 + e) * v_n / v_t;
  EXPECT_NEAR(e_t, expected_e_t, 2e-3);
  // the friction acts at the contact plane, a lever R - d: the spin falls short of the rigid-body value by
  // the impulse-weighted overlap, at most d_max / R
  const double full_slip_spin = 2.5 * mu * (1.0 + e) * v_n;
  EXPECT_LE(r_omega / full_slip_spin, 1.0);
  EXPECT_GT(r_omega / full_slip_spin, 1.0 - theory.max_overlap() / g.radius);
  const double tan_after = after.velocity.x() / after.velocity.z();
  EXPECT_NEAR(tan_after, expected_e_t * v_t / (e * v_n), 2e-3 * tan_after);
}

TEST(VerificationScenes, DampedGlassImpactRestitutionFollowsTheSeries) {
  const Scene scene = shipped("impact_damped_glass_restitution.json");
  ASSERT_EQ(scene.particles.grains.size(), 2u);
  ASSERT_FALSE(scene.contact.forbid_attraction) << "the series is derived for the unclamped force";
  const ListedGrain& a = scene.particles.grains[0];
  const ListedGrain& b = scene.particles.grains[1];
  const double v = (a.velocity - b.velocity).norm();
  const double r_eff = a.radius / 2, m_eff = mass_of(scene, a.radius) / 2;
  const double e_star = pair_moduli(scene.material, scene.material).e_star;
  // Schwager & Poeschel: with the paper's gamma_n (the overlap xi = d/2 convention) c = gamma_n 2^(-3/2),
  // b = c / rho (rho / m*)^(2/5) v^(1/5), rho = 4/3 E* sqrt(R*)
  const double rho = 4.0 / 3.0 * e_star * std::sqrt(r_eff);
  const double c = scene.contact.gamma_n / std::pow(2.0, 1.5);
  const double damping = c / rho * std::pow(rho / m_eff, 0.4) * std::pow(v, 0.2);
  EXPECT_NEAR(damping, 0.05, 1e-4) << "the damping strength the scene names";
  const double expected = 1.0 - 1.15344 * damping + 0.79826 * damping * damping;
  const ImpactRun run = run_impact_scene(scene, Hertz{e_star, r_eff, m_eff, v});
  ASSERT_NO_FATAL_FAILURE(expect_completed(scene, run));
  const double e =
      (run.last[1].velocity - run.last[0].velocity).dot((b.position - a.position).normalized()) / v;
  std::printf("damped: e %.6f, series %.6f, (1 - e) / (1 - series) %.5f\n", e, expected,
              (1.0 - e) / (1.0 - expected));
  EXPECT_NEAR((1.0 - e) / (1.0 - expected), 1.0, 0.01) << "e = " << e << ", series " << expected;
}

TEST(VerificationScenes, UndampedFrictionlessGasConservesEnergy) {
  const Scene scene = shipped("gas_energy_conservation.json");
  ASSERT_EQ(scene.contact.friction, 0.0);
  ASSERT_EQ(scene.contact.gamma_n, 0.0);
  ASSERT_EQ(scene.contact.eta_n0, 0.0);
  std::vector<ThermoRow> rows;
  SceneCallbacks callbacks;
  callbacks.thermo = [&](const ThermoRow& row) { rows.push_back(row); };
  const SceneResult result = run_scene(scene, callbacks);
  EXPECT_TRUE(result.stability.ok()) << result.stability.message;
  ASSERT_EQ(rows.size(), scene.steps / scene.thermo_every + 1);
  const double e0 = rows.front().kinetic_energy + rows.front().elastic_energy;
  double worst = 0.0, coordination = 0.0;
  for (const ThermoRow& row : rows) {
    worst = std::max(worst, std::abs((row.kinetic_energy + row.elastic_energy) / e0 - 1.0));
    coordination += row.coordination;
  }
  std::printf("gas: largest |E / E0 - 1| %.2e over %zu thermo rows\n", worst, rows.size());
  EXPECT_GT(coordination, 0.1) << "the gas must actually collide";
  EXPECT_LT(worst, 2e-4);
}

}  // namespace
}  // namespace pressrig::dem
