// Scenes: validation messages, generators, the box servo (isotropic and uniaxial), strain-rate axes, and the
// callbacks run_scene reports through.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <tuple>

#include "sim/dem/overlaps.hpp"
#include "sim/dem/scene.hpp"
#include "sim/dem/time_scales.hpp"

namespace pressrig::dem {
namespace {

std::string error_of(const Scene& s) {
  try {
    validate_scene(s);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(Scene, MalformedScenesGetClearErrors) {
  Scene s;
  s.name = "bad";
  s.particles.kind = ParticleSource::Kind::lammps_data;
  EXPECT_NE(error_of(s).find("Scene bad: particles.path is required"), std::string::npos) << error_of(s);
  s = Scene{};
  s.name = "dense";
  s.particles.volume_fraction = 0.9;
  EXPECT_NE(error_of(s).find("volume_fraction"), std::string::npos);
  s = Scene{};
  s.contact.friction = -1.0;
  EXPECT_NE(error_of(s).find("friction"), std::string::npos);
  s = Scene{};
  s.time_step_rayleigh = 3.0;
  EXPECT_NE(error_of(s).find("time_step_rayleigh"), std::string::npos);
  s = Scene{};
  s.periodic = {true, true, false};
  s.box_control.axes[2].mode = AxisMode::stress;
  EXPECT_NE(error_of(s).find("periodic axis"), std::string::npos);
  s = Scene{};
  s.walls = {Wall{}};  // a floor, normal +z, in a box periodic in z: grains would wrap behind it
  s.walls[0].name = "floor";
  EXPECT_NE(error_of(s).find("wall floor: its normal has a component along periodic axis z"),
            std::string::npos)
      << error_of(s);
  s.periodic = {true, true, false};
  EXPECT_EQ(error_of(s), "no error");
  s.walls.push_back(s.walls[0]);  // messages name walls
  s.walls[1].normal = -Vec3::UnitZ();
  EXPECT_NE(error_of(s).find("walls: the name floor is used twice"), std::string::npos) << error_of(s);
  s = Scene{};
  s.box_control.isotropic = true;
  s.box_control.axes[0] = {AxisMode::stress, 0.0, 1e5};
  s.box_control.axes[2] = {AxisMode::stress, 0.0, 2e5};
  EXPECT_NE(error_of(s).find("an isotropic servo needs the same target stress on every stress axis"),
            std::string::npos)
      << error_of(s);
  s.box_control.axes[2].target_stress = 1e5;
  EXPECT_EQ(error_of(s), "no error");
  s = Scene{};
  s.particles.volume_fraction = 0.5;
  s.particles.count = 300;
  try {
    build_packing(s);
    FAIL() << "a random gas at 0.5 cannot be placed";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("jams"), std::string::npos);
  }
}

TEST(Scene, ListedGrainsAreCheckedAndBuilt) {
  Scene s;
  s.name = "pair";
  s.particles.kind = ParticleSource::Kind::listed;
  EXPECT_NE(error_of(s).find("Scene pair: particles.grains: a listed source needs at least one grain"),
            std::string::npos)
      << error_of(s);
  s.particles.box.lo = Vec3::Constant(-1e-3);
  s.particles.box.hi = Vec3::Constant(1e-3);
  s.particles.grains = {{Vec3(-2e-4, 0, 0), 1e-4, Vec3(1, 0, 0), Vec3::Zero(), -1},
                        {Vec3(2e-4, 0, 0), 1e-4, Vec3::Zero(), Vec3(0, 0, 5), 1}};
  EXPECT_NE(error_of(s).find("grain id 1 is used twice"), std::string::npos) << error_of(s);
  s.particles.grains[1].id = 0;  // ids start at 1
  EXPECT_NE(error_of(s).find("particles.grains[1]: id must be >= 1"), std::string::npos) << error_of(s);
  s.particles.grains[1].id = 2;
  EXPECT_EQ(error_of(s), "no error");
  s.particles.grains[1].position.x() = 1e-3;  // the box is [lo, hi)
  EXPECT_NE(error_of(s).find("particles.grains[1]: centre lies outside particles.box on axis 0"),
            std::string::npos)
      << error_of(s);
  s.particles.grains[1].position.x() = 2e-4;
  s.particles.grains[0].radius = 0.0;
  EXPECT_NE(error_of(s).find("particles.grains[0]: radius must be > 0"), std::string::npos) << error_of(s);
  s.particles.grains[0].radius = 1e-4;
  s.periodic = {false, true, true};
  const Packing p = build_packing(s);
  ASSERT_EQ(p.particles.size(), 2u);
  EXPECT_EQ(p.particles.id[0], 1);
  EXPECT_EQ(p.particles.velocity[0], Vec3(1, 0, 0));
  EXPECT_EQ(p.particles.angular_velocity[1], Vec3(0, 0, 5));
  EXPECT_DOUBLE_EQ(p.particles.mass[0], s.material.density * 4.0 / 3.0 * std::numbers::pi * 1e-12);
  EXPECT_EQ(p.box.lo, s.particles.box.lo);
  EXPECT_FALSE(p.box.periodic[0]);
  EXPECT_TRUE(p.box.periodic[1]);
}

// A probe's plate at 1e6 m/s carried a grain through itself between two checks. A wall that closes on the
// grains by more than the overlap limit in one step is refused, with the numbers; one that recedes or slides
// in its own surface at any speed is not.
TEST(Scene, AWallThatClosesByMoreThanTheOverlapLimitInAStepIsRefused) {
  Scene s;
  s.name = "plate";
  s.particles.kind = ParticleSource::Kind::listed;
  s.particles.box.lo = Vec3::Constant(-1e-3);
  s.particles.box.hi = Vec3::Constant(1e-3);
  s.particles.grains = {{Vec3(0, 0, 0), 1e-4, Vec3::Zero(), Vec3::Zero(), 1},
                        {Vec3(4e-4, 0, 0), 2e-4, Vec3::Zero(), Vec3::Zero(), 2}};
  s.periodic = {false, false, false};
  s.time_step = 1e-8;
  s.steps = 1;
  Wall top;
  top.name = "top";
  top.point = Vec3(0, 0, 5e-4);
  top.normal = -Vec3::UnitZ();
  Wall cup;
  cup.name = "cup";
  cup.shape = WallShape::cylinder;
  cup.point = Vec3::Zero();
  cup.normal = Vec3::UnitZ();
  cup.radius = 9e-4;
  s.walls = {top, cup};
  ASSERT_EQ(error_of(s), "no error");
  const Packing p = build_packing(s);
  const auto refusal = [&] {
    try {
      validate_wall_speeds(s, p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // the limit: 5 % of the smallest radius, 5e-6 m per 1e-8 s step, 500 m/s
  s.walls[0].velocity = Vec3(0, 0, -499.0);
  EXPECT_EQ(refusal(), "no error");
  s.walls[0].velocity = Vec3(0, 0, -501.0);
  EXPECT_NE(refusal().find("wall top closes on the grains by 5.01e-06 m per time step (501 m/s x 1e-08 s), "
                           "more than the 5 % of the smallest grain radius (0.0001 m)"),
            std::string::npos)
      << refusal();
  EXPECT_THROW(run_scene(s, p), std::invalid_argument);
  s.walls[0].velocity = Vec3(1e6, 0, 1e6);  // sliding in its plane, and receding
  EXPECT_EQ(refusal(), "no error");
  s.walls[1].velocity = Vec3(0, 0, 1e6);  // the cylinder along its axis
  EXPECT_EQ(refusal(), "no error");
  s.walls[1].velocity = Vec3(300, 399, 0);  // across it, 499 m/s
  EXPECT_EQ(refusal(), "no error");
  s.walls[1].velocity = Vec3(300, 401, 0);
  EXPECT_NE(refusal().find("wall cup closes on the grains"), std::string::npos) << refusal();
}

TEST(Scene, GeneratorsGiveTheRequestedPackings) {
  Scene s;
  s.particles.kind = ParticleSource::Kind::fcc;
  s.particles.fcc_cells = 3;
  s.particles.volume_fraction = 0.5;
  const Packing f = build_packing(s);
  ASSERT_EQ(f.particles.size(), 108u);
  double volume = 0.0;
  for (double r : f.particles.radius) volume += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_NEAR(volume / f.box.volume(), 0.5, 1e-9);
  s.particles.kind = ParticleSource::Kind::random_gas;
  s.particles.count = 400;
  s.particles.volume_fraction = 0.3;
  s.particles.polydispersity = 0.05;
  const Packing g = build_packing(s);
  ASSERT_EQ(g.particles.size(), 400u);
  const double length = g.box.length().x();
  for (std::size_t i = 0; i < g.particles.size(); ++i)
    for (std::size_t j = i + 1; j < g.particles.size(); ++j) {
      Vec3 d = g.particles.position[i] - g.particles.position[j];
      for (int k = 0; k < 3; ++k) d[k] -= length * std::round(d[k] / length);
      ASSERT_GE(d.norm(), g.particles.radius[i] + g.particles.radius[j]);
    }
}

TEST(Scene, DiluteGasIsPlacedWithoutAGridPerGrainDiameter) {
  // A box 8e3 grain diameters wide: a bucket grid of that many per axis would be 5e11 buckets.
  Scene s;
  s.particles.count = 1000;
  s.particles.volume_fraction = 1e-9;
  const Packing g = build_packing(s);
  ASSERT_EQ(g.particles.size(), 1000u);
  const double length = g.box.length().x();
  EXPECT_GT(length / (2.0 * s.particles.radius), 8000.0);
  for (std::size_t i = 0; i < g.particles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      ASSERT_GE(g.particles.position[i][k], 0.0);
      ASSERT_LT(g.particles.position[i][k], length);
    }
}

TEST(Scene, PackingsThatCannotRunAreRefusedBeforeTheSystemIsBuilt) {
  Scene s;
  s.name = "one_cell";
  s.particles.kind = ParticleSource::Kind::fcc;
  s.particles.fcc_cells = 1;  // 3.2 r long at phi 0.5
  s.particles.volume_fraction = 0.5;
  const Packing one_cell = build_packing(s);
  try {
    validate_packing(s, one_cell);
    FAIL() << "accepted a periodic box too short for its grains";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("Scene one_cell: the packing's Box: periodic axis 0 is"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("too short for its largest grain"), std::string::npos) << e.what();
  }
  EXPECT_THROW(run_scene(s), std::invalid_argument);
  s.particles.fcc_cells = 2;
  const Packing two_cells = build_packing(s);
  EXPECT_NO_THROW(validate_packing(s, two_cells));
  s.tracked_ids = {1, 33};  // 32 grains
  try {
    validate_tracked_ids(s, two_cells);
    FAIL() << "accepted a tracked id that no grain has";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no grain has id 33"), std::string::npos) << e.what();
  }
  s.tracked_ids = {0, 32};
  try {
    validate_tracked_ids(s, two_cells);
    FAIL() << "accepted a tracked id of 0";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("record.tracked_ids: grain ids start at 1, got 0"),
              std::string::npos)
        << e.what();
  }
  s.tracked_ids = {1, 32};
  EXPECT_NO_THROW(validate_tracked_ids(s, two_cells));
}

// Grains of their own density (as a LAMMPS data file gives them), 25 kg/m^3 against the material's 2500: the
// time step in Rayleigh times, and dt / t_R in a blow-up's message, are those of the grains as simulated.
TEST(Scene, RayleighTimesAreThoseOfTheGrainsAsSimulated) {
  Scene s;
  s.name = "light grains";
  s.periodic = {false, false, false};
  s.time_step_rayleigh = 0.5;
  s.steps = 10;
  s.check_every = 1;
  auto light_pair = [] {  // closing at 2 km/s: 10 % of the radius overlapped after one step of 0.5 t_R
    Packing p;
    p.box.lo = Vec3::Constant(-0.01);
    p.box.hi = Vec3::Constant(0.01);
    p.box.periodic = {false, false, false};
    p.particles.add(Vec3(-1.0001e-3, 0, 0), 1e-3, 25.0, Vec3(1000, 0, 0));
    p.particles.add(Vec3(1.0001e-3, 0, 0), 1e-3, 25.0, Vec3(-1000, 0, 0));
    return p;
  };
  Material light = s.material;
  light.density = 25.0;
  const double t_r = rayleigh_time(light, 1e-3);
  EXPECT_NEAR(scene_settings(s, light_pair()).time_step / t_r, 0.5, 1e-12);
  s.time_step = 0.5 * t_r;
  const SceneResult r = run_scene(s, light_pair());
  ASSERT_EQ(r.stability.status, StabilityStatus::excessive_overlap) << r.stability.message;
  EXPECT_NE(r.stability.message.find(" = 0.5 Rayleigh times"), std::string::npos) << r.stability.message;
  EXPECT_NE(r.stability.message.find("time step too large"), std::string::npos) << r.stability.message;
}

// The deepest overlap of grains placed at random, on the cell grid and among every pair: in periodic boxes of
// many cells and of two per axis (where the cells on either side of one are one cell), with grains up to a
// box length outside (as a LAMMPS file may have them), and in an open box.
TEST(Scene, TheDeepestOverlapOnTheCellGridIsTheDeepestOfAllPairs) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const auto& [length, count, periodic] :
       {std::tuple{2e-3, 400, true}, std::tuple{5e-4, 12, true}, std::tuple{2e-3, 400, false}}) {
    SCOPED_TRACE(std::to_string(count) + " grains, periodic " + std::to_string(periodic));
    Box box;
    box.hi = Vec3::Constant(length);
    box.periodic = {periodic, periodic, periodic};
    ParticleSystem g;
    for (int n = 0; n < count; ++n) {
      Vec3 x = length * Vec3(u(rng), u(rng), u(rng));
      if (periodic && n % 7 == 0) x.x() += length;
      if (periodic && n % 11 == 0) x.z() -= length;
      g.add(x, 1e-4 * (0.5 + 0.5 * u(rng)), 2500.0);
    }
    PairOverlap expected;
    for (std::size_t i = 0; i < g.size(); ++i)
      for (std::size_t j = i + 1; j < g.size(); ++j) {
        Vec3 d = g.position[i] - g.position[j];
        for (int k = 0; k < 3; ++k)
          if (periodic) d[k] -= length * std::round(d[k] / length);
        const double fraction = (g.radius[i] + g.radius[j] - d.norm()) / std::min(g.radius[i], g.radius[j]);
        if (fraction > expected.fraction) expected = {i, j, fraction, false};
      }
    ASSERT_GT(expected.fraction, 0.0);
    const PairOverlap found = deepest_overlap(g, box);
    EXPECT_EQ(found.i, expected.i);
    EXPECT_EQ(found.j, expected.j);
    EXPECT_EQ(found.fraction, expected.fraction);
    EXPECT_FALSE(found.same_centre);
  }
}

Scene servo_scene(double target, bool isotropic) {
  Scene s;
  s.name = isotropic ? "isotropic servo" : "uniaxial servo";
  s.particles.kind = ParticleSource::Kind::fcc;  // 256 grains at phi 0.5, jiggled by their velocities
  s.particles.fcc_cells = 4;
  s.particles.volume_fraction = 0.5;
  s.particles.polydispersity = 0.05;
  s.particles.speed = 1.0;
  s.contact.eta_n0 = 1e11;
  s.drag.viscosity = 0.1;
  s.time_step_rayleigh = 0.1;
  s.steps = 40000;
  s.thermo_every = 1000;
  s.box_control.isotropic = isotropic;
  s.box_control.modulus = 1e7;
  s.box_control.time_constant = 1e-5;
  s.box_control.max_strain_rate = 2000.0;
  for (int k = 0; k < 3; ++k)
    if (isotropic || k == 2) s.box_control.axes[k] = {AxisMode::stress, 0.0, target};
  return s;
}

TEST(Scene, IsotropicStressServoReachesTheTargetPressure) {
  std::vector<ThermoRow> rows;
  SceneCallbacks cb;
  cb.thermo = [&](const ThermoRow& r) { rows.push_back(r); };
  const SceneResult r = run_scene(servo_scene(1e5, true), cb);
  ASSERT_TRUE(r.stability.ok()) << r.stability.message;
  ASSERT_EQ(rows.size(), 41u);
  std::printf("isotropic servo: P = %.4g Pa, Z = %.3f\n", r.last.pressure, r.last.coordination);
  EXPECT_NEAR(r.last.pressure / 1e5, 1.0, 0.1);
  EXPECT_GT(r.last.coordination, 3.0);  // jammed
  EXPECT_NEAR(r.last.box_length.x(), r.last.box_length.z(), 1e-9 * r.last.box_length.x());
}

TEST(Scene, UniaxialServoKeepsTheLateralAxesFixed) {
  const Scene s = servo_scene(1e5, false);
  const double l0 = build_packing(s).box.length().x();
  const SceneResult r = run_scene(s);
  ASSERT_TRUE(r.stability.ok()) << r.stability.message;
  EXPECT_EQ(r.last.box_length.x(), l0);
  EXPECT_EQ(r.last.box_length.y(), l0);
  EXPECT_LT(r.last.box_length.z(), 0.8 * l0);
  std::printf("uniaxial servo: sigma_zz = %.4g Pa, sigma_xx = %.4g Pa\n", r.last.normal_stress.z(),
              r.last.normal_stress.x());
  EXPECT_NEAR(r.last.normal_stress.z() / 1e5, 1.0, 0.1);
}

TEST(Scene, StrainRateAxisAndTrajectories) {
  Scene s;
  s.particles.count = 100;
  s.particles.speed = 1.0;
  s.steps = 2000;
  s.thermo_every = 500;
  s.trajectory_every = 1000;
  s.contacts_every = 1000;
  s.tracked_ids = {7, 3};  // in no particular order
  s.box_control.axes[0] = {AxisMode::strain_rate, -50.0, 0.0};
  s.box_control_every = 10;
  const double l0 = build_packing(s).box.length().x();
  std::size_t trajectory_rows = 0, snapshots = 0;
  SceneCallbacks cb;
  cb.trajectory = [&](const std::vector<TrajectoryRow>& rows) {
    trajectory_rows += rows.size();
    for (const auto& row : rows) EXPECT_TRUE(row.id == 3 || row.id == 7);
  };
  cb.contacts = [&](std::uint64_t, double, const std::vector<ContactRow>&) { ++snapshots; };
  const SceneResult r = run_scene(s, cb);
  ASSERT_TRUE(r.stability.ok()) << r.stability.message;
  EXPECT_EQ(trajectory_rows, 6u);  // steps 0, 1000, 2000
  EXPECT_EQ(snapshots, 3u);
  EXPECT_NEAR(r.last.box_length.x() / l0, std::exp(-50.0 * 2000 * r.time_step), 1e-9);
  EXPECT_EQ(r.last.box_length.y(), l0);
}

// A servo that drives the box beyond what a box can be (here its lengths overflow within a few corrections)
// ends the run as a blow-up at that step, with the rows up to it, instead of throwing out of run_scene (which
// the CLI took for an invalid scene: exit 2, "0 of 100 steps").
TEST(Scene, ARunawayBoxServoEndsTheRunAtItsStep) {
  Scene s;
  s.particles.count = 100;
  s.steps = 1000;
  s.thermo_every = 10;
  for (auto& axis : s.box_control.axes) axis = {AxisMode::strain_rate, 1e9, 0.0};
  s.box_control_every = 10;
  std::uint64_t last_thermo_step = 0;
  SceneCallbacks cb;
  cb.thermo = [&](const ThermoRow& row) { last_thermo_step = row.step; };
  const SceneResult r = run_scene(s, cb);
  ASSERT_EQ(r.stability.status, StabilityStatus::runaway_box) << r.stability.message;
  EXPECT_LT(r.steps_done, s.steps);
  EXPECT_EQ(r.stability.step, r.steps_done);
  EXPECT_EQ(last_thermo_step, r.steps_done);  // the row of the failing step is reported too
  EXPECT_NE(r.stability.message.find("the box servo asked for an impossible box (axis x inf m long)"),
            std::string::npos)
      << r.stability.message;
  EXPECT_TRUE(std::isfinite(r.last.box_length.x())) << "the box is kept as it was";
}

// A strain rate that shrinks the box below what its neighbour list needs (2 (2 r + skin), checked when the
// system is built) ends the run at the box-control step that would cross it, with the rows up to it, of a box
// still long enough. The probe's self_image scene: one grain of 0.1 mm in a 1 mm box "completed" with the box
// 3.8e-14 m long and a pressure of 0.
TEST(Scene, ABoxShrunkBelowWhatItsGrainsNeedEndsTheRunAtItsStep) {
  Scene s;
  s.particles.kind = ParticleSource::Kind::listed;
  s.particles.box.hi = Vec3::Constant(1e-3);
  s.particles.grains = {{Vec3::Constant(5e-4), 1e-4, Vec3::Zero(), Vec3::Zero(), -1}};
  s.time_step = 1e-8;
  s.steps = 120000;
  s.thermo_every = 10;
  s.box_control.axes[0] = {AxisMode::strain_rate, -20000.0, 0.0};
  s.box_control.max_strain_rate = 1e5;
  s.box_control_every = 10;
  std::vector<ThermoRow> rows;
  SceneCallbacks cb;
  cb.thermo = [&](const ThermoRow& row) { rows.push_back(row); };
  const SceneResult r = run_scene(s, cb);
  ASSERT_EQ(r.stability.status, StabilityStatus::runaway_box) << r.stability.message;
  const double minimum = 2.0 * (2.0 * 1e-4 + s.skin_radii * 1e-4);  // 0.44 mm
  // L = 1 mm exp(-20000 t) reaches it after 4105 steps; the box control acts every 10, at the start of a
  // step: at step 4100 it would set the box of step 4110
  EXPECT_EQ(r.steps_done, 4100u);
  EXPECT_EQ(r.stability.step, r.steps_done);
  ASSERT_EQ(rows.size(), 411u);  // steps 0 to 4100: the failing step's row too
  EXPECT_EQ(rows.back().step, r.steps_done);
  EXPECT_GT(rows.back().box_length.x(), minimum);  // the box the grains were run in, not the one refused
  EXPECT_LT(rows.back().box_length.x(), 1.001 * minimum);
  for (const char* part : {"step 4100", "shrink periodic axis x to 0.0004396 m", "needs more than 0.00044 m",
                           "r = 0.0001 m", "skin, 2e-05 m", "kept at 0.0004404 m"})
    EXPECT_NE(r.stability.message.find(part), std::string::npos) << part << " in: " << r.stability.message;
}

// A one-step strain's row shows the strained grains' stress: the box changes at the start of the step, before
// the step's forces are evaluated. A simple cubic lattice, frictionless and undamped, whose every grain's
// forces cancel (it does not move), so its stress is Hertz's in closed form: sigma_zz = N F(d_z) a_z / V.
TEST(Scene, AOneStepStrainsRowHasTheStrainedStress) {
  constexpr double r = 1e-4, closeness = 1e-3, strain = 1e-3;
  constexpr int n = 4;
  const double spacing = 2.0 * r * (1.0 - closeness);
  Scene s;
  s.particles.kind = ParticleSource::Kind::listed;
  s.particles.box.hi = Vec3::Constant(n * spacing);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        s.particles.grains.push_back(
            {spacing * Vec3(i + 0.5, j + 0.5, k + 0.5), r, Vec3::Zero(), Vec3::Zero(), -1});
  s.contact.friction = 0.0;
  s.time_step = 1e-8;
  s.steps = 1;
  s.thermo_every = 1;
  s.box_control.axes[2] = {AxisMode::strain_rate, std::log(1.0 - strain) / s.time_step, 0.0};
  s.box_control.max_strain_rate = 1e6;
  s.box_control_every = 1;
  std::vector<ThermoRow> rows;
  SceneCallbacks cb;
  cb.thermo = [&](const ThermoRow& row) { rows.push_back(row); };
  const SceneResult result = run_scene(s, cb);
  ASSERT_TRUE(result.stability.ok()) << result.stability.message;
  ASSERT_EQ(rows.size(), 2u);
  const Material& m = s.material;
  const double e_star = m.youngs_modulus() / (2.0 * (1.0 - m.poisson_ratio * m.poisson_ratio));
  const auto hertz = [&](double overlap) {
    return 4.0 / 3.0 * e_star * std::sqrt(0.5 * r) * std::pow(overlap, 1.5);
  };
  const auto sigma_zz = [&](double a_z) {
    const double volume = std::pow(n * spacing, 2) * n * a_z;
    return n * n * n * hertz(2.0 * r - a_z) * a_z / volume;
  };
  EXPECT_NEAR(rows[0].normal_stress.z(), sigma_zz(spacing), 1e-9 * sigma_zz(spacing));
  const double strained = sigma_zz(spacing * (1.0 - strain));  // about 2.9 times the first
  EXPECT_NEAR(rows[1].normal_stress.z(), strained, 1e-6 * strained);
  EXPECT_NEAR(rows[1].box_length.z(), n * spacing * (1.0 - strain), 1e-12 * n * spacing);
}

// `pressrig dem` reads a particle file once: the packing it built and checked is the one run_scene runs.
TEST(Scene, RunsFromThePackingItIsGiven) {
  Scene s;
  s.name = "given packing";
  s.particles.count = 100;
  s.particles.speed = 1.0;
  s.steps = 200;
  s.thermo_every = 100;
  const SceneResult built_here = run_scene(s);
  const SceneResult given = run_scene(s, build_packing(s));
  EXPECT_EQ(given.last.kinetic_energy, built_here.last.kinetic_energy);
  EXPECT_EQ(given.last.pressure, built_here.last.pressure);
  EXPECT_EQ(given.steps_done, 200u);

  Packing faster = build_packing(s);
  for (auto& v : faster.particles.velocity) v *= 2.0;
  EXPECT_GT(run_scene(s, std::move(faster)).last.kinetic_energy, 2.0 * built_here.last.kinetic_energy);
  // and it is checked as a built one is
  EXPECT_THROW(run_scene(s, Packing{}), std::invalid_argument);
}

}  // namespace
}  // namespace pressrig::dem
