// Scene JSON -> dem::Scene: every shipped scene parses to the values it states; malformed and unphysical
// scenes give located diagnostics (file:line:col and JSON pointer), all of them at once.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <set>
#include <sstream>
#include <string>

#include "dem_scene/load_scene.hpp"
#include "dem_scene_test_support.hpp"
#include "protocol/json_locator.hpp"
#include "sim/dem/contact_law.hpp"
#include "sim/dem/material.hpp"
#include "sim/dem/time_scales.hpp"

namespace pressrig::dem_scene {
namespace {

using testing::scene_path;
using testing::ScratchDir;

// A small valid scene; each malformed case replaces one piece of it.
const std::string valid_scene = R"({
  "name": "small_gas",
  "particles": { "source": "random_gas", "count": 50, "volume_fraction": 0.2,
                 "radius": 1.0e-4, "polydispersity": 0.05, "speed": 1.0, "seed": 3 },
  "material": { "shear_modulus": "29 GPa", "poisson_ratio": 0.2, "density": 2500.0 },
  "contact": { "friction": 0.3, "gamma_n": 2.0e-3 },
  "time_step_rayleigh": 0.1,
  "steps": 20,
  "record": { "thermo_every": 5 }
})";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::vector<protocol::Diagnostic> problems_of(const std::string& text, const std::string& file = "scene.json",
                                              const std::filesystem::path& base = ".") {
  try {
    parse_scene(text, file, base);
  } catch (const SceneError& error) {
    return error.diagnostics();
  }
  return {};
}

// The diagnostic at `pointer` must mention `words` and sit where `located_text` starts in the scene.
void expect_problem(const std::string& text, const std::string& pointer, const std::string& words,
                    const std::string& located_text) {
  const auto problems = problems_of(text);
  ASSERT_FALSE(problems.empty()) << "accepted:\n" << text;
  const protocol::Diagnostic* found = nullptr;
  for (const auto& d : problems)
    if (d.pointer == pointer) found = &d;
  ASSERT_NE(found, nullptr) << "no diagnostic at " << pointer << "; got:\n" << protocol::format(problems);
  EXPECT_NE(found->message.find(words), std::string::npos) << protocol::format(*found);
  const auto at = text.find(located_text);
  ASSERT_NE(at, std::string::npos);
  const protocol::TextLocation expected = protocol::location_of_offset(text, at);
  EXPECT_EQ(found->line, expected.line) << protocol::format(*found);
  EXPECT_EQ(found->column, expected.column) << protocol::format(*found);
  EXPECT_EQ(found->file, "scene.json");
  EXPECT_EQ(protocol::format(*found).rfind("scene.json:" + std::to_string(expected.line) + ":", 0), 0u);
}

TEST(DemSceneParse, ValidSceneMapsEveryValueIncludingUnits) {
  const dem::Scene s = parse_scene(valid_scene, "scene.json", ".");
  EXPECT_EQ(s.name, "small_gas");
  EXPECT_EQ(s.particles.kind, dem::ParticleSource::Kind::random_gas);
  EXPECT_EQ(s.particles.count, 50u);
  EXPECT_DOUBLE_EQ(s.particles.volume_fraction, 0.2);
  EXPECT_EQ(s.particles.seed, 3u);
  EXPECT_DOUBLE_EQ(s.material.shear_modulus, 29.0e9);  // from "29 GPa"
  EXPECT_DOUBLE_EQ(s.contact.gamma_n, 2.0e-3);
  EXPECT_DOUBLE_EQ(s.wall_contact.friction, 0.3);  // walls default to the grains' contact
  EXPECT_EQ(s.steps, 20u);
  EXPECT_EQ(s.thermo_every, 5u);
}

TEST(DemSceneParse, QuantitiesAcceptUnitTextAndInfinity) {
  std::string text = replaced(valid_scene, R"("radius": 1.0e-4)", R"("radius": "0.1 mm")");
  text = replaced(text, R"("friction": 0.3)", R"("friction": "infinity")");
  text = replaced(text, R"("time_step_rayleigh": 0.1)", R"("time_step": "5 ns")");
  const dem::Scene s = parse_scene(text, "scene.json", ".");
  EXPECT_NEAR(s.particles.radius, 1.0e-4, 1e-18);
  EXPECT_TRUE(std::isinf(s.contact.friction));
  EXPECT_NEAR(s.time_step, 5e-9, 1e-21);
}

TEST(DemSceneParse, EveryShippedSceneParses) {
  int parsed = 0;
  for (const auto& entry : std::filesystem::directory_iterator(PRESSRIG_DEM_SCENES_DIR)) {
    if (entry.path().extension() != ".json") continue;
    SCOPED_TRACE(entry.path().string());
    const LoadedScene loaded = load_scene_file(entry.path().string());
    EXPECT_EQ(loaded.scene.name, entry.path().stem().string());
    EXPECT_EQ(loaded.sha256.size(), 64u);
    ++parsed;
  }
  EXPECT_EQ(parsed, 9);
}

TEST(DemSceneParse, ShippedScenesCarryTheirStatedValues) {
  const dem::Scene cup = load_scene_file(scene_path("cup_uniaxial.json")).scene;
  EXPECT_EQ(cup.particles.kind, dem::ParticleSource::Kind::fcc);
  EXPECT_EQ(cup.particles.fcc_cells, 10);
  EXPECT_EQ(cup.tracked_ids, (std::vector<std::int64_t>{1, 2, 3}));
  EXPECT_EQ(cup.box_control.axes[2].mode, dem::AxisMode::stress);
  EXPECT_DOUBLE_EQ(cup.box_control.axes[2].target_stress, 5.0e5);
  EXPECT_EQ(cup.box_control.axes[0].mode, dem::AxisMode::fixed);
  const dem::Scene bench = load_scene_file(scene_path("lammps_bench.json")).scene;
  EXPECT_EQ(bench.particles.kind, dem::ParticleSource::Kind::lammps_data);
  EXPECT_TRUE(std::filesystem::is_regular_file(bench.particles.path)) << bench.particles.path;
  EXPECT_DOUBLE_EQ(bench.time_step, 1.0e-8);
  EXPECT_DOUBLE_EQ(bench.contact.eta_n0, 1.0e11);
  EXPECT_FALSE(bench.drag.rotational);
  const dem::Scene glass = load_scene_file(scene_path("impact_glass_spheres.json")).scene;
  EXPECT_EQ(glass.particles.kind, dem::ParticleSource::Kind::listed);
  ASSERT_EQ(glass.particles.grains.size(), 2u);
  EXPECT_NEAR(glass.material.youngs_modulus(), 48.0e9, 1e-3);
  EXPECT_DOUBLE_EQ(glass.particles.grains[1].velocity.x(), -10.0);
  EXPECT_FALSE(glass.periodic[0] || glass.periodic[1] || glass.periodic[2]);
  const dem::Scene press = load_scene_file(scene_path("compress_isotropic_1mpa.json")).scene;
  EXPECT_TRUE(press.box_control.isotropic);
  EXPECT_EQ(press.contacts_every, 50000u);
  EXPECT_TRUE(press.sort_grains);
}

TEST(DemSceneParse, TheDampingCheckCanBeSwitchedOffAndTakesOnlyABoolean) {
  EXPECT_TRUE(parse_scene(valid_scene, "scene.json", ".").stability.check_damping);
  const std::string off =
      replaced(valid_scene, R"("steps": 20)", R"("steps": 20, "stability": { "check_damping": false })");
  EXPECT_FALSE(parse_scene(off, "scene.json", ".").stability.check_damping);
  expect_problem(replaced(off, R"("check_damping": false)", R"("check_damping": "no")"),
                 "/stability/check_damping", "expected true or false", "\"no\"");
}

TEST(DemSceneParse, UnknownTopLevelKey) {
  expect_problem(replaced(valid_scene, R"("steps": 20)", R"("stpes": 20)"), "/stpes", "unknown key \"stpes\"",
                 "20");
}

TEST(DemSceneParse, ANameWithAControlCharacterIsRefused) {
  // printed on the terminal by `pressrig dem`, stored in the run file's attributes
  expect_problem(replaced(valid_scene, R"("name": "small_gas")", R"("name": "small\u0007gas")"), "/name",
                 "the text holds a control character (U+0007)", "\"small");
}

TEST(DemSceneParse, UnknownNestedKey) {
  expect_problem(replaced(valid_scene, R"("density": 2500.0)", R"("densty": 2500.0)"), "/material/densty",
                 "unknown key", "2500.0");
}

TEST(DemSceneParse, WrongUnit) {
  expect_problem(replaced(valid_scene, R"("radius": 1.0e-4)", R"("radius": "0.1 MPa")"), "/particles/radius",
                 "expected a length", "\"0.1 MPa\"");
}

TEST(DemSceneParse, UnknownUnit) {
  expect_problem(replaced(valid_scene, R"("shear_modulus": "29 GPa")", R"("shear_modulus": "29 furlongs")"),
                 "/material/shear_modulus", "furlongs", "\"29 furlongs\"");
}

TEST(DemSceneParse, NegativeRadius) {
  expect_problem(replaced(valid_scene, R"("radius": 1.0e-4)", R"("radius": -1.0e-4)"), "/particles/radius",
                 "must be > 0", "-1.0e-4");
}

// Radii whose volumes leave a double's range are refused at the radius: 1e150 m had overflowed the
// generator's positions ("ParticleSystem::add: non-finite position or velocity") and 1e-110 m given a box of
// length 0 ("the packing's Box: hi must exceed lo on axis 0"), both at /particles.
TEST(DemSceneParse, ARadiusBeyondADoublesVolumesIsRefusedAtTheRadius) {
  for (const char* radius : {"1.0e150", "1.0e-110"})
    expect_problem(replaced(valid_scene, R"("radius": 1.0e-4)", std::string(R"("radius": )") + radius),
                   "/particles/radius", "must lie in [1e-30 m, 1e30 m]", radius);
  const std::string listed = R"({ "name": "one", "particles": { "source": "list",
      "box": { "lo": [-1, -1, -1], "hi": [1, 1, 1] }, "grains": [ { "position": [0, 0, 0], "radius": 1e40 } ] } })";
  expect_problem(listed, "/particles/grains/0/radius", "must lie in [1e-30 m, 1e30 m]", "1e40");
}

TEST(DemSceneParse, PoissonRatioOutOfRange) {
  expect_problem(replaced(valid_scene, R"("poisson_ratio": 0.2)", R"("poisson_ratio": 0.6)"),
                 "/material/poisson_ratio", "(-1, 0.5)", "0.6");
}

TEST(DemSceneParse, TimeStepAboveTheStabilityLimitInRayleighTimes) {
  expect_problem(replaced(valid_scene, R"("time_step_rayleigh": 0.1)", R"("time_step_rayleigh": 2.0)"),
                 "/time_step_rayleigh", "stability limit", "2.0,");
}

TEST(DemSceneParse, BothTimeStepForms) {
  expect_problem(replaced(valid_scene, R"("time_step_rayleigh": 0.1)",
                          R"("time_step": 1e-9, "time_step_rayleigh": 0.1)"),
                 "/time_step_rayleigh", "not both", "0.1,");
}

TEST(DemSceneParse, UnknownParticleSource) {
  expect_problem(replaced(valid_scene, R"("source": "random_gas")", R"("source": "sphere_cloud")"),
                 "/particles/source", "unknown source", "\"sphere_cloud\"");
}

TEST(DemSceneParse, MissingParticleFile) {
  const std::string text = R"({
  "particles": { "source": "xyzr",
                 "path": "no_such_grains.xyzr" }
})";
  expect_problem(text, "/particles/path", "does not exist", "\"no_such_grains.xyzr\"");
}

TEST(DemSceneParse, GeneratorKeyWithFileSource) {
  const std::string text = R"({
  "particles": { "source": "lammps_data", "path": ")" +
                           scene_path("lammps_bench.json") + R"(", "radius": 1e-4 }
})";
  expect_problem(text, "/particles/radius", "does not apply to source \"lammps_data\"", "1e-4");
}

TEST(DemSceneParse, NegativeStepCount) {
  expect_problem(replaced(valid_scene, R"("steps": 20)", R"("steps": -5)"), "/steps", "cannot be negative",
                 "-5");
}

TEST(DemSceneParse, ANegativeThreadCountIsNotSaidToBeAllowedFromZero) {
  // "expected an integer >= 0" for a key whose range is [1, 1024]
  expect_problem(replaced(valid_scene, R"("steps": 20)", R"("steps": 20, "threads": -1)"), "/threads",
                 "cannot be negative", "-1");
}

TEST(DemSceneParse, AnFccFractionSaysWhyItsCrystalCannotTouch) {
  expect_problem(replaced(valid_scene, R"("source": "random_gas", "count": 50, "volume_fraction": 0.2)",
                          R"("source": "fcc", "fcc_cells": 2, "volume_fraction": 0.74)"),
                 "/particles/volume_fraction", "the generated crystal's grains do not touch", "0.74");
}

TEST(DemSceneParse, DampingCoefficientMustBeANumber) {
  expect_problem(replaced(valid_scene, R"("gamma_n": 2.0e-3)", R"("gamma_n": "2e-3 kg")"), "/contact/gamma_n",
                 "expected a number", "\"2e-3 kg\"");
}

TEST(DemSceneParse, BoxControlNeedsThreeAxes) {
  expect_problem(
      replaced(valid_scene, R"("steps": 20)",
               R"("steps": 20, "box_control": { "axes": [ { "mode": "fixed" }, { "mode": "fixed" } ] })"),
      "/box_control/axes", "three axis controls", "[ { \"mode\"");
}

TEST(DemSceneParse, BoxControlOnANonPeriodicAxis) {
  expect_problem(replaced(valid_scene, R"("steps": 20)",
                          R"("steps": 20, "periodic": [true, true, false],
  "box_control": { "axes": [ { "mode": "fixed" }, { "mode": "fixed" }, { "mode": "strain_rate", "strain_rate": "-10 1/s" } ] })"),
                 "/box_control/axes/2", "periodic", "{ \"mode\": \"strain_rate\"");
}

TEST(DemSceneParse, StressModeNeedsItsTarget) {
  expect_problem(
      replaced(
          valid_scene, R"("steps": 20)",
          R"("steps": 20, "box_control": { "axes": [ { "mode": "fixed" }, { "mode": "fixed" }, { "mode": "stress" } ] })"),
      "/box_control/axes/2/target_stress", "needs target_stress", "{ \"mode\": \"stress\" }");
}

// A servo to tension was run: the box grew until the grains parted (pressure 0.05 Pa), exit 0.
TEST(DemSceneParse, ATensileStressTargetIsRefused) {
  expect_problem(
      replaced(
          valid_scene, R"("steps": 20)",
          R"("steps": 20, "box_control": { "axes": [ { "mode": "fixed" }, { "mode": "fixed" }, { "mode": "stress", "target_stress": "-1 kPa" } ] })"),
      "/box_control/axes/2/target_stress", "cannot be held in tension", "\"-1 kPa\"");
}

// Keys that do not apply are errors (dem.md): the stress servo's, without a stress axis, had been taken in
// silence, as had an axis without a mode and a comment that is not text.
TEST(DemSceneParse, TheStressServosKeysWithoutAStressAxisAreRefused) {
  const std::string strain_only =
      R"("steps": 20, "box_control": { "modulus": "1 GPa", "isotropic": true, "axes": [
    { "mode": "fixed" }, { "mode": "fixed" }, { "mode": "strain_rate", "strain_rate": "-10 1/s" } ] })";
  expect_problem(replaced(valid_scene, R"("steps": 20)", strain_only), "/box_control/modulus",
                 "applies to the stress servo only, and no axis has mode stress", "\"1 GPa\"");
  expect_problem(replaced(valid_scene, R"("steps": 20)", strain_only), "/box_control/isotropic",
                 "true, but no axis has mode stress", "true");
}

TEST(DemSceneParse, AnAxisWithoutAModeIsRefused) {
  expect_problem(
      replaced(valid_scene, R"("steps": 20)",
               R"("steps": 20, "box_control": { "axes": [ {}, { "mode": "fixed" }, { "mode": "fixed" } ] })"),
      "/box_control/axes/0/mode", "missing: fixed, strain_rate or stress", "{}");
}

TEST(DemSceneParse, AnInfinityWrittenOtherwiseSaysHowToWriteIt) {
  expect_problem(replaced(valid_scene, R"("friction": 0.3)", R"("friction": "Infinity")"),
                 "/contact/friction", "(write \"infinity\")", "\"Infinity\"");
}

TEST(DemSceneParse, ACommentIsText) {
  expect_problem(replaced(valid_scene, R"("steps": 20)", R"("steps": 20, "comment": 512)"), "/comment",
                 "string", "512");
}

TEST(DemSceneParse, DuplicateKey) {
  expect_problem(replaced(valid_scene, R"("steps": 20)", R"("steps": 20, "steps": 30)"), "/steps",
                 "duplicate key", "30");
}

TEST(DemSceneParse, TrackedIdsWithoutTrajectoryInterval) {
  expect_problem(replaced(valid_scene, R"("thermo_every": 5)", R"("thermo_every": 5, "tracked_ids": [1, 2])"),
                 "/record/tracked_ids", "trajectory_every", "[1, 2]");
}

TEST(DemSceneParse, ATrackedIdListedTwice) {
  expect_problem(replaced(valid_scene, R"("thermo_every": 5)",
                          R"("thermo_every": 5, "trajectory_every": 5, "tracked_ids": [3, 1, 3])"),
                 "/record/tracked_ids", "grain id 3 is listed more than once", "[3, 1, 3]");
}

TEST(DemSceneParse, TrackedIdBeyondTheIdRange) {
  expect_problem(
      replaced(valid_scene, R"("thermo_every": 5)",
               R"("thermo_every": 5, "trajectory_every": 5, "tracked_ids": [1, 9223372036854775808])"),
      "/record/tracked_ids", "below 2^63", "[1, 9223372036854775808]");
}

TEST(DemSceneParse, JsonSyntaxErrorIsLocated) {
  const std::string text = replaced(valid_scene, R"("steps": 20,)", R"("steps": 20)");  // missing comma
  const auto problems = problems_of(text);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].message.find("JSON syntax error"), std::string::npos);
  const auto at = text.find(R"("record")");
  EXPECT_EQ(problems[0].line, protocol::location_of_offset(text, at).line) << protocol::format(problems[0]);
}

TEST(DemSceneParse, EveryProblemIsReportedAtOnce) {
  std::string text = replaced(valid_scene, R"("radius": 1.0e-4)", R"("radius": -1.0e-4)");
  text = replaced(text, R"("density": 2500.0)", R"("density": "2500 m")");
  text = replaced(text, R"("steps": 20)", R"("stpes": 20)");
  const auto problems = problems_of(text);
  ASSERT_EQ(problems.size(), 3u) << protocol::format(problems);
  std::set<std::string> pointers;
  for (const auto& d : problems) pointers.insert(d.pointer);
  EXPECT_EQ(pointers, (std::set<std::string>{"/particles/radius", "/material/density", "/stpes"}));
}

TEST(DemSceneParse, ExplicitTimeStepAboveTheRayleighTimeIsRejectedWhenTheGrainsAreKnown) {
  ScratchDir dir;
  LoadedScene loaded;
  loaded.path = "scene.json";
  loaded.text = replaced(valid_scene, R"("time_step_rayleigh": 0.1)", R"("time_step": 1.0e-6)");
  loaded.scene = parse_scene(loaded.text, loaded.path, ".");
  try {
    prepare_scene(loaded);
    FAIL() << "accepted dt = 1e-6 s for 0.1 mm glass grains";
  } catch (const SceneError& error) {
    ASSERT_EQ(error.diagnostics().size(), 1u);
    const protocol::Diagnostic& d = error.diagnostics()[0];
    EXPECT_EQ(d.pointer, "/time_step");
    EXPECT_NE(d.message.find("Rayleigh times"), std::string::npos) << d.message;
    EXPECT_EQ(d.line, protocol::location_of_offset(loaded.text, loaded.text.find("1.0e-6")).line);
  }
}

TEST(DemSceneParse, PreparedSceneReportsTheGrainsAndTheChosenTimeStep) {
  LoadedScene loaded;
  loaded.path = "scene.json";
  loaded.text = valid_scene;
  loaded.scene = parse_scene(loaded.text, loaded.path, ".");
  const PreparedScene prepared = prepare_scene(loaded);
  EXPECT_EQ(prepared.grains, 50u);
  EXPECT_NEAR(prepared.time_step / prepared.rayleigh_time, 0.1, 1e-12);
}

// Two grains of a LAMMPS data file with their own density, 25 kg/m^3 (the scene's material says 2500).
const std::string light_pair_data =
    "two light grains\n\n2 atoms\n1 atom types\n-0.01 0.01 xlo xhi\n-0.01 0.01 ylo yhi\n-0.01 0.01 zlo "
    "zhi\n\n"
    "Atoms # sphere\n\n1 1 0.002 25 -0.0010001 0 0\n2 1 0.002 25 0.0010001 0 0\n";

// The grains' Rayleigh time is a tenth of what the material's density gives: "0.5 t_R" had run at 5 t_R.
TEST(DemSceneParse, TheTimeStepIsJudgedAgainstTheGrainsOwnDensity) {
  ScratchDir dir;
  dir.write("light.data", light_pair_data);
  LoadedScene loaded;
  loaded.path = "scene.json";
  loaded.text = R"({ "particles": { "source": "lammps_data", "path": "light.data" },
  "periodic": [false, false, false], "time_step_rayleigh": 0.5 })";
  loaded.scene = parse_scene(loaded.text, loaded.path, dir.file(""));
  dem::Material light;
  light.density = 25.0;
  const double t_r = dem::rayleigh_time(light, 1e-3);
  const PreparedScene prepared = prepare_scene(loaded);
  EXPECT_NEAR(prepared.rayleigh_time / t_r, 1.0, 1e-12);
  EXPECT_NEAR(prepared.time_step / t_r, 0.5, 1e-12);
  // 2 t_R of these grains, 0.2 t_R at the material's density
  loaded.text = replaced(loaded.text, R"("time_step_rayleigh": 0.5)", R"("time_step": 2.0e-7)");
  loaded.scene = parse_scene(loaded.text, loaded.path, dir.file(""));
  try {
    prepare_scene(loaded);
    FAIL() << "accepted dt = 2 t_R of the grains";
  } catch (const SceneError& error) {
    ASSERT_EQ(error.diagnostics().size(), 1u);
    const protocol::Diagnostic& d = error.diagnostics()[0];
    EXPECT_EQ(d.pointer, "/time_step");
    std::ostringstream expected;  // printed as the scene's check prints them, 6 significant digits
    expected << 2.0e-7 / t_r << " Rayleigh times (the grains' shortest t_R, " << t_r << " s";
    EXPECT_NE(d.message.find(expected.str()), std::string::npos) << expected.str() << "\n" << d.message;
    EXPECT_NE(d.message.find("grain 1's: r = 0.001 m, density 25 kg/m^3"), std::string::npos) << d.message;
  }
}

TEST(DemSceneParse, MalformedParticleFileNamesItsLine) {
  ScratchDir dir;
  const std::string grains = dir.write("grains.xyzr", "0 0 0 1e-4\n1e-3 0 0\n");
  const std::string scene_text = R"({ "particles": { "source": "xyzr", "path": "grains.xyzr" } })";
  const std::string scene = dir.write("scene.json", scene_text);
  const LoadedScene loaded = load_scene_file(scene);
  try {
    prepare_scene(loaded);
    FAIL() << "accepted a line without a radius";
  } catch (const SceneError& error) {
    ASSERT_EQ(error.diagnostics().size(), 1u);
    EXPECT_NE(error.diagnostics()[0].message.find("grains.xyzr:2"), std::string::npos) << error.what();
    EXPECT_EQ(error.diagnostics()[0].pointer, "/particles");
  }
}

// Two grains given one by one, for impacts; the rest of the valid scene stays.
const std::string listed_particles = R"("particles": { "source": "list",
    "box": { "lo": ["-1 mm", "-1 mm", "-1 mm"], "hi": ["1 mm", "1 mm", "1 mm"] },
    "grains": [ { "position": ["-0.2 mm", 0, 0], "radius": "0.1 mm", "velocity": ["1 m/s", 0, 0] },
                { "id": 7, "position": [2.0e-4, 0, 0], "radius": 1.0e-4, "angular_velocity": [0, 0, 30] } ] })";

std::string listed_scene() {
  const auto from = valid_scene.find("\"particles\"");
  const auto to = valid_scene.find("\"material\"");
  return valid_scene.substr(0, from) + listed_particles + ",\n  " + valid_scene.substr(to);
}

// An angular velocity in rad/s, as dem.md gives it, or in 1/s; not an angle, nor a stress.
TEST(DemSceneParse, AnAngularVelocityIsReadInRadiansPerSecond) {
  for (const char* spin : {R"("30 rad/s")", R"("30 1/s")"}) {
    const std::string text = replaced(listed_scene(), R"("angular_velocity": [0, 0, 30])",
                                      std::string(R"("angular_velocity": [0, 0, )") + spin + "]");
    const dem::Scene s = parse_scene(text, "scene.json", ".");
    EXPECT_DOUBLE_EQ(s.particles.grains[1].angular_velocity.z(), 30.0) << spin;
  }
  expect_problem(replaced(listed_scene(), R"("angular_velocity": [0, 0, 30])",
                          R"("angular_velocity": [0, 0, "30 rad"])"),
                 "/particles/grains/1/angular_velocity/2",
                 "expected an angular velocity (rad/s), got an angle", "\"30 rad\"");
  expect_problem(
      replaced(listed_scene(), R"("angular_velocity": [0, 0, 30])", R"("angular_velocity": [0, 0, "1 Hz"])"),
      "/particles/grains/1/angular_velocity/2", "Hz is a cycle frequency", "\"1 Hz\"");
}

TEST(DemSceneParse, ListedGrainsMapWithUnitsAndIds) {
  const dem::Scene s = parse_scene(listed_scene(), "scene.json", ".");
  EXPECT_EQ(s.particles.kind, dem::ParticleSource::Kind::listed);
  ASSERT_EQ(s.particles.grains.size(), 2u);
  EXPECT_NEAR(s.particles.grains[0].position.x(), -2e-4, 1e-18);
  EXPECT_NEAR(s.particles.grains[0].radius, 1e-4, 1e-18);
  EXPECT_DOUBLE_EQ(s.particles.grains[0].velocity.x(), 1.0);
  EXPECT_EQ(s.particles.grains[0].id, -1);  // its place in the list, 1, when built
  EXPECT_EQ(s.particles.grains[1].id, 7);
  EXPECT_DOUBLE_EQ(s.particles.grains[1].angular_velocity.z(), 30.0);
  EXPECT_NEAR(s.particles.box.hi.y(), 1e-3, 1e-18);
  const dem::Packing built = dem::build_packing(s);
  ASSERT_EQ(built.particles.size(), 2u);
  EXPECT_EQ(built.particles.id, (std::vector<std::int64_t>{1, 7}));
  EXPECT_DOUBLE_EQ(built.particles.velocity[0].x(), 1.0);
  EXPECT_DOUBLE_EQ(built.particles.angular_velocity[1].z(), 30.0);
  EXPECT_NEAR(built.particles.mass[0], 2500.0 * 4.0 / 3.0 * std::numbers::pi * 1e-12,
              1e-20);  // the material's density
}

TEST(DemSceneParse, ListedGrainOutsideTheBox) {
  expect_problem(replaced(listed_scene(), R"("position": [2.0e-4, 0, 0])", R"("position": [2.0e-3, 0, 0])"),
                 "/particles/grains/1/position", "outside the box", "[2.0e-3");
}

TEST(DemSceneParse, ListedGrainWithoutRadius) {
  expect_problem(replaced(listed_scene(), R"(, "radius": "0.1 mm")", ""), "/particles/grains/0/radius",
                 "missing", "{ \"position\": [\"-0.2");
}

TEST(DemSceneParse, ListedGrainWithoutPositionIsReportedOnce) {
  // the box moved off the origin, where a grain without a centre would sit: grain 0 (-0.2 mm) is outside
  std::string text =
      replaced(listed_scene(), R"("lo": ["-1 mm", "-1 mm", "-1 mm"])", R"("lo": ["1 mm", "-1 mm", "-1 mm"])");
  text = replaced(text, R"("hi": ["1 mm", "1 mm", "1 mm"])", R"("hi": ["3 mm", "1 mm", "1 mm"])");
  text = replaced(text, R"("position": [2.0e-4, 0, 0], )", "");
  const auto problems = problems_of(text);
  ASSERT_EQ(problems.size(), 2u) << protocol::format(problems);
  EXPECT_EQ(problems[0].pointer, "/particles/grains/0/position");
  EXPECT_NE(problems[0].message.find("outside the box"), std::string::npos);
  EXPECT_EQ(problems[1].pointer, "/particles/grains/1/position");
  EXPECT_NE(problems[1].message.find("missing"), std::string::npos)
      << "missing, and not also outside the box";
  // a centre in the wrong unit is reported for its unit only
  text = replaced(text, R"("id": 7, )", R"("id": 7, "position": ["2 kg", 0, 0], )");
  const auto wrong_unit = problems_of(text);
  ASSERT_EQ(wrong_unit.size(), 2u) << protocol::format(wrong_unit);
  EXPECT_EQ(wrong_unit[1].pointer.rfind("/particles/grains/1/position", 0), 0u)
      << protocol::format(wrong_unit[1]);
  EXPECT_NE(wrong_unit[1].message.find("expected a length"), std::string::npos)
      << protocol::format(wrong_unit[1]);
}

TEST(DemSceneParse, ListedGrainsWithTheSameId) {
  expect_problem(replaced(listed_scene(), R"("id": 7)", R"("id": 1)"), "/particles/grains/1",
                 "grain id 1 is already grain 0's", "{ \"id\": 1");
}

// Ids start at 1, as the list's places and LAMMPS's do: a grain or a tracked id of 0 had been taken.
TEST(DemSceneParse, GrainIdsStartAtOne) {
  expect_problem(replaced(listed_scene(), R"("id": 7)", R"("id": 0)"), "/particles/grains/1/id",
                 "must be >= 1", "0, \"position\": [2.0e-4");
  expect_problem(replaced(valid_scene, R"("thermo_every": 5)",
                          R"("thermo_every": 5, "trajectory_every": 5, "tracked_ids": [3, 0])"),
                 "/record/tracked_ids", "grain ids start at 1 (as the list's places and LAMMPS's do), got 0",
                 "[3, 0]");
}

TEST(DemSceneParse, ListedSourceNeedsItsBox) {
  const std::string text = listed_scene();
  const auto from = text.find("\"box\"");
  const auto to = text.find("\"grains\"");
  expect_problem(text.substr(0, from) + text.substr(to), "/particles/box", "missing",
                 "{ \"source\": \"list\"");
}

TEST(DemSceneParse, GrainsDoNotApplyToAGenerator) {
  expect_problem(replaced(valid_scene, R"("seed": 3)", R"("seed": 3, "grains": [])"), "/particles/grains",
                 "does not apply to source \"random_gas\"", "[]");
}

TEST(DemSceneParse, YoungsModulusGivesTheShearModulus) {
  const std::string text =
      replaced(valid_scene, R"("shear_modulus": "29 GPa")", R"("young_modulus": "48 GPa")");
  const dem::Scene s = parse_scene(text, "scene.json", ".");
  EXPECT_NEAR(s.material.shear_modulus, 20.0e9, 1e-3);  // E / (2 (1 + nu)), nu = 0.2
  EXPECT_NEAR(s.material.youngs_modulus(), 48.0e9, 1e-3);
  EXPECT_NEAR(s.wall_material.shear_modulus, 20.0e9, 1e-3);  // walls default to the grains' material
}

TEST(DemSceneParse, BothModuliAreAnError) {
  expect_problem(replaced(valid_scene, R"("shear_modulus": "29 GPa")",
                          R"("shear_modulus": "29 GPa", "young_modulus": "70 GPa")"),
                 "/material/young_modulus", "either shear_modulus or young_modulus", "\"70 GPa\"");
}

TEST(DemSceneParse, UnreadableSceneIsAFileError) {
  EXPECT_THROW(load_scene_file("/nonexistent/scene.json"), SceneFileError);
  ScratchDir dir;
  EXPECT_THROW(load_scene_file(dir.file("")), SceneFileError);  // a directory
}

TEST(DemSceneParse, WallsMapWithUnitsAndNormalisedDirections) {
  const std::string text =
      replaced(valid_scene, R"("steps": 20)", R"("steps": 20, "periodic": [true, true, false],
  "wall_material": { "shear_modulus": "infinity", "poisson_ratio": 0.25, "density": 7800 },
  "wall_contact": { "friction": 0.1 },
  "walls": [ { "name": "floor", "shape": "plane", "point": [0, 0, "0 mm"], "normal": [0, 0, 2] },
             { "name": "cup", "shape": "cylinder", "point": [0.001, 0.001, 0], "axis": [0, 0, 1],
               "radius": "1.4 cm", "velocity": [0, 0, "-1 mm/s"] } ])");
  const dem::Scene s = parse_scene(text, "scene.json", ".");
  ASSERT_EQ(s.walls.size(), 2u);
  EXPECT_EQ(s.walls[0].name, "floor");
  EXPECT_EQ(s.walls[0].shape, dem::WallShape::plane);
  EXPECT_DOUBLE_EQ(s.walls[0].normal.z(), 1.0);
  EXPECT_EQ(s.walls[1].shape, dem::WallShape::cylinder);
  EXPECT_NEAR(s.walls[1].radius, 0.014, 1e-15);
  EXPECT_NEAR(s.walls[1].velocity.z(), -1e-3, 1e-15);
  EXPECT_TRUE(std::isinf(s.wall_material.shear_modulus));
  EXPECT_DOUBLE_EQ(s.wall_contact.friction, 0.1);
  EXPECT_DOUBLE_EQ(s.contact.friction, 0.3);
  EXPECT_FALSE(s.periodic[2]);
}

// Messages name walls ("grain 3 and wall floor"), so two walls of one name would leave them ambiguous.
TEST(DemSceneParse, WallNamesAreUnique) {
  const std::string walls = R"("steps": 20, "periodic": [false, false, false], "walls": [
    { "name": "floor", "normal": [0, 0, 1] }, { "name": "lid", "normal": [0, 0, -1] },
    { "name": "floor", "point": [0, 0, 1], "normal": [0, 0, -1] } ])";
  expect_problem(replaced(valid_scene, R"("steps": 20)", walls), "/walls/2/name",
                 "wall name \"floor\" is already wall 0's", "\"floor\", \"point\"");
  // an unnamed wall is "wall K"
  expect_problem(replaced(valid_scene, R"("steps": 20)",
                          R"("steps": 20, "periodic": [false, false, false], "walls": [
    { "normal": [0, 0, 1] }, { "name": "wall 0", "normal": [0, 0, -1] } ])"),
                 "/walls/1/name", "wall name \"wall 0\" is already wall 0's", "\"wall 0\"");
}

TEST(DemSceneParse, CylinderWithoutRadius) {
  expect_problem(replaced(valid_scene, R"("steps": 20)",
                          R"("steps": 20, "walls": [ { "shape": "cylinder", "axis": [0, 0, 1] } ])"),
                 "/walls/0/radius", "missing", "{ \"shape\"");
}

TEST(DemSceneParse, WallWithoutDirection) {
  expect_problem(replaced(valid_scene, R"("steps": 20)",
                          R"("steps": 20, "walls": [ { "shape": "cylinder", "radius": "1 cm" } ])"),
                 "/walls/0/axis", "missing: the cylinder's axis", "{ \"shape\"");
  expect_problem(replaced(valid_scene, R"("steps": 20)",
                          R"("steps": 20, "walls": [ { "shape": "plane", "point": [0, 0, 0] } ])"),
                 "/walls/0/normal", "missing: the plane's normal", "{ \"shape\"");
}

// A grain that crosses a periodic axis wraps to the box's other end: behind a plane with a component along
// it.
TEST(DemSceneParse, APlaneWhoseNormalHasAComponentAlongAPeriodicAxisIsRefused) {
  const std::string floor = R"("walls": [ { "name": "floor", "point": [0, 0, 0], "normal": [0, 0, 1] } ])";
  expect_problem(replaced(valid_scene, R"("steps": 20)", R"("steps": 20, )" + floor), "/walls/0/normal",
                 "wall \"floor\": its normal has a component along periodic axis z", "[0, 0, 1]");
  const std::string tilted = R"("periodic": [false, true, false],
  "walls": [ { "name": "ramp", "point": [0, 0, 0], "normal": [1, 1, 0] } ])";
  expect_problem(replaced(valid_scene, R"("steps": 20)", R"("steps": 20, )" + tilted), "/walls/0/normal",
                 "wall \"ramp\": its normal has a component along periodic axis y", "[1, 1, 0]");
  // across the periodic axes, and a cylinder along one (the cup), are what walls in a periodic box are for
  const std::string across = R"("periodic": [true, true, false], )" + floor.substr(0, floor.size() - 2) +
                             R"(, { "name": "cup", "shape": "cylinder", "axis": [0, 0, 1], "radius": 1 } ])";
  EXPECT_TRUE(problems_of(replaced(valid_scene, R"("steps": 20)", R"("steps": 20, )" + across)).empty())
      << protocol::format(problems_of(replaced(valid_scene, R"("steps": 20)", R"("steps": 20, )" + across)));
}

// An isotropic servo drives every stress axis by the pressure: with different targets it never settled.
TEST(DemSceneParse, IsotropicBoxControlNeedsOneTargetStress) {
  const std::string control = R"("steps": 20, "box_control": { "isotropic": true, "axes": [
    { "mode": "stress", "target_stress": "0.1 MPa" }, { "mode": "stress", "target_stress": "0.2 MPa" },
    { "mode": "stress", "target_stress": "0.3 MPa" } ] })";
  const std::string text = replaced(valid_scene, R"("steps": 20)", control);
  expect_problem(
      text, "/box_control/axes/1/target_stress",
      "isotropic box control (/box_control/isotropic) servoes every stress axis on the pressure, so "
      "their target_stress must be equal: axis x has \"0.1 MPa\", axis y \"0.2 MPa\"",
      "\"0.2 MPa\"");
  EXPECT_EQ(problems_of(text).size(), 1u) << protocol::format(problems_of(text));
  EXPECT_TRUE(problems_of(replaced(replaced(text, "0.2 MPa", "100 kPa"), R"("0.3 MPa")", "1e5")).empty());
  // each axis on its own stress: different targets are what it is for
  EXPECT_TRUE(problems_of(replaced(text, R"("isotropic": true)", R"("isotropic": false)")).empty());
}

// A fixed drag coefficient has no torque to go with it: "rotational": true had been accepted and ignored.
TEST(DemSceneParse, RotationalDragDoesNotApplyToAFixedCoefficient) {
  const std::string text =
      replaced(valid_scene, R"("steps": 20)",
               R"("steps": 20, "drag": { "fixed_coefficient": "1e-4 kg/s", "rotational": true })");
  expect_problem(text, "/drag/rotational",
                 "comes with viscosity only: fixed_coefficient, as LAMMPS's fix viscous, applies no torque",
                 "true }");
  EXPECT_TRUE(problems_of(replaced(text, "true }", "false }")).empty());
  EXPECT_TRUE(problems_of(replaced(text, R"("fixed_coefficient": "1e-4 kg/s")", R"("viscosity": "0.1 Pa*s")"))
                  .empty());
}

// The message names both ways a wall may be made rigid: wall_material.young_modulus "infinity" runs too, and
// the text had named the shear modulus alone. Through the API, two rigid materials (rigid grains) had given a
// contact of infinite stiffness and NaN forces: pair_moduli refuses them.
TEST(DemSceneParse, RigidGrainsAreRejected) {
  expect_problem(replaced(valid_scene, R"("shear_modulus": "29 GPa")", R"("shear_modulus": "infinity")"),
                 "/material/shear_modulus",
                 "\"infinity\" is accepted only for friction and a wall material's shear_modulus or "
                 "young_modulus (a rigid wall)",
                 "\"infinity\"");
  EXPECT_TRUE(
      problems_of(replaced(valid_scene, R"("time_step_rayleigh")",
                           R"("wall_material": { "young_modulus": "infinity" }, "time_step_rayleigh")"))
          .empty());
  dem::Material rigid, glass;
  rigid.shear_modulus = std::numeric_limits<double>::infinity();
  EXPECT_GT(dem::pair_moduli(glass, rigid).e_star, 0.0);  // a rigid wall against grains
  try {
    dem::make_contact_law(rigid, rigid, {}, "rigid grains");
    ADD_FAILURE() << "two rigid materials made a contact law";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("two rigid materials (shear modulus infinity) cannot touch"),
              std::string::npos)
        << e.what();
  }
}

// Messages begin "Scene NAME: " and name walls by their names: an empty name had made them "Scene : ...".
TEST(DemSceneParse, AnEmptySceneOrWallNameIsRefused) {
  expect_problem(replaced(valid_scene, R"("name": "small_gas")", R"("name": "")"), "/name",
                 "must not be empty: messages and the run file name the scene by it", "\"\"");
  expect_problem(replaced(valid_scene, R"("name": "small_gas")", R"("name": "  ")"), "/name",
                 "must not be empty", "\"  \"");
  const std::string walled = replaced(
      listed_scene(), R"("steps": 20)",
      R"("steps": 20, "periodic": [false, false, false], "walls": [ { "name": "", "normal": [1, 0, 0], "point": ["-1 mm", 0, 0] } ])");
  expect_problem(walled, "/walls/0/name",
                 "must not be empty: messages name the wall by it (leave the key out for \"wall 0\")",
                 "\"\"");
}

TEST(DemSceneParse, AbsurdGrainCount) {
  expect_problem(replaced(valid_scene, R"("count": 50)", R"("count": 1e12)"), "/particles/count", "[1, 1e8]",
                 "1e12");
}

TEST(DemSceneParse, NumberBeyondADoubleIsLocated) {
  // nlohmann throws out_of_range, not parse_error, for it, with no offset
  const std::string text = replaced(valid_scene, R"("time_step_rayleigh": 0.1)", R"("time_step": 1e400)");
  const auto problems = problems_of(text);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].message.find("out of range"), std::string::npos) << protocol::format(problems[0]);
  EXPECT_NE(problems[0].message.find("1e400"), std::string::npos) << protocol::format(problems[0]);
  const protocol::TextLocation expected = protocol::location_of_offset(text, text.find("1e400"));
  EXPECT_EQ(problems[0].line, expected.line);
  EXPECT_EQ(problems[0].column, expected.column);
}

TEST(DemSceneParse, NestingBeyondSixtyFourLevelsIsRefusedBeforeParsing) {
  // 30 000 nested arrays overflowed the stack of the locator's recursive scan
  const std::string deep = std::string(30000, '[') + std::string(30000, ']');
  const std::string text = replaced(valid_scene, R"("steps": 20)", R"("steps": 20, "comment": )" + deep);
  const auto problems = problems_of(text);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].message.find("nested deeper than 64 levels"), std::string::npos)
      << problems[0].message.substr(0, 200);
  const protocol::TextLocation expected = protocol::location_of_offset(text, text.find('[') + 63);
  EXPECT_EQ(problems[0].line, expected.line);
  EXPECT_EQ(problems[0].column, expected.column);
}

TEST(DemSceneParse, DampingRatioGivenAsTextIsCheckedToo) {
  expect_problem(
      replaced(valid_scene, R"("gamma_n": 2.0e-3)", R"("gamma_n": 2.0e-3, "eta_tangential_ratio": "-1")"),
      "/contact/eta_tangential_ratio", "must be >= 0", "\"-1\"");
}

TEST(DemSceneParse, PlainTableHasNoPeriodicBox) {
  ScratchDir dir;
  dir.write("grains.xyzr", "0 0 0 1e-4\n1e-3 0 0 1e-4\n");
  const std::string particles = R"({ "source": "xyzr", "path": "grains.xyzr" })";
  const std::string text = R"({ "particles": )" + particles + R"(, "periodic": [true, false, false] })";
  const auto problems = problems_of(text, "scene.json", dir.file(""));
  ASSERT_EQ(problems.size(), 1u) << protocol::format(problems);
  EXPECT_EQ(problems[0].pointer, "/periodic");
  EXPECT_NE(problems[0].message.find("no periodic box"), std::string::npos) << protocol::format(problems[0]);
  // box control needs periodic axes, which a plain table never has, though "periodic" defaults to true
  const std::string controlled =
      R"({ "particles": )" + particles +
      R"(, "box_control": { "axes": [ { "mode": "stress", "target_stress": "1 MPa" },
                                   { "mode": "fixed" }, { "mode": "fixed" } ] } })";
  const auto control_problems = problems_of(controlled, "scene.json", dir.file(""));
  ASSERT_EQ(control_problems.size(), 1u) << protocol::format(control_problems);
  EXPECT_EQ(control_problems[0].pointer, "/box_control/axes/0");
  const dem::Scene plain = parse_scene(R"({ "particles": )" + particles + "}", "scene.json", dir.file(""));
  EXPECT_EQ(plain.periodic, (std::array<bool, 3>{false, false, false}));
}

// What parse_scene cannot know until the grains exist: checked by prepare_scene, before any output.
// `available_bytes`: the memory prepare_scene takes the machine to have (0: this machine's own).
std::vector<protocol::Diagnostic> preparation_problems_of(const std::string& text,
                                                          std::uint64_t available_bytes = 0) {
  LoadedScene loaded;
  loaded.path = "scene.json";
  loaded.text = text;
  loaded.scene = parse_scene(loaded.text, loaded.path, ".");
  try {
    if (available_bytes > 0)
      prepare_scene(loaded, available_bytes);
    else
      prepare_scene(loaded);
  } catch (const SceneError& error) {
    return error.diagnostics();
  }
  return {};
}

TEST(DemSceneParse, PeriodicBoxTooShortForItsGrainsIsReportedWhenPrepared) {
  // one fcc cell at phi 0.5 is 3.2 r long: a grain would meet two images of one partner
  const std::string text =
      replaced(valid_scene, R"("source": "random_gas", "count": 50, "volume_fraction": 0.2,)",
               R"("source": "fcc", "fcc_cells": 1, "volume_fraction": 0.5,)");
  const auto problems = preparation_problems_of(text);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].pointer, "/particles");
  EXPECT_NE(problems[0].message.find("too short for its largest grain"), std::string::npos)
      << protocol::format(problems[0]);
  EXPECT_TRUE(preparation_problems_of(replaced(text, R"("fcc_cells": 1)", R"("fcc_cells": 2)")).empty());
}

TEST(DemSceneParse, TrackedIdThatNoGrainHasIsReportedWhenPrepared) {
  const std::string text = replaced(valid_scene, R"("thermo_every": 5)",
                                    R"("thermo_every": 5, "trajectory_every": 5, "tracked_ids": [3, 51])");
  const auto problems = preparation_problems_of(text);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].pointer, "/record/tracked_ids");
  // (the pointer names the key and the file the scene: the message does not say them again, as it had in
  // "Scene small_gas: record.tracked_ids: no grain has id 51")
  EXPECT_EQ(problems[0].message.rfind("no grain has id 51", 0), 0u) << protocol::format(problems[0]);
  EXPECT_TRUE(preparation_problems_of(replaced(text, "[3, 51]", "[3, 50]")).empty());
}

// A generator that cannot place its grains is located at /particles, and its message does not repeat the
// scene's name (it had read "/particles: Scene small_gas: random gas: could not place grain ...").
TEST(DemSceneParse, AGasThatCannotBePlacedIsReportedWithoutTheScenesNameAgain) {
  const auto problems = preparation_problems_of(
      replaced(valid_scene, R"("volume_fraction": 0.2)", R"("volume_fraction": 0.5)"));
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].pointer, "/particles");
  EXPECT_EQ(problems[0].message.rfind("random gas: could not place grain ", 0), 0u)
      << protocol::format(problems[0]);
}

// The largest generator the scene format takes (fcc_cells 292: 9.96e7 grains) needs about 100 GB: refused at
// once, naming the need and what the machine has, where building it had run for 17 s into bad_alloc (or the
// OOM killer) and then called the scene malformed.
TEST(DemSceneParse, AGeneratorThisMachineCannotHoldIsRefusedBeforeBuilding) {
  const std::string problem = memory_problem(99'588'352, std::uint64_t{24} << 30);
  EXPECT_NE(problem.find("9.96e+07 grains need about 102 GB (up to 1024 bytes each"), std::string::npos)
      << problem;
  EXPECT_NE(problem.find("this machine has 25.8 GB available"), std::string::npos) << problem;
  EXPECT_TRUE(memory_problem(1'000'000, std::uint64_t{24} << 30).empty());
  EXPECT_TRUE(memory_problem(99'588'352, 0).empty());  // unknown: not refused

  const std::string text = replaced(valid_scene, R"("source": "random_gas", "count": 50,)",
                                    R"("source": "fcc", "fcc_cells": 292,)");
  // on a machine of this project's kind (24 GiB): refused before building, which would take 100 GB
  const auto problems = preparation_problems_of(text, std::uint64_t{24} << 30);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].pointer, "/particles");
  EXPECT_NE(problems[0].message.find("9.96e+07 grains need about 102 GB"), std::string::npos)
      << protocol::format(problems[0]);
}

// A grain so fast that it moves more than half the overlap limit (2.5 % of its radius) in one time step could
// pass into or through another between checks: at 1e5 m/s one went through its partner and the run said
// completed, at 1e300 m/s it was a blow-up once the output file existed. Refused when prepared, naming the
// grain and where the scene gives its velocity; non-finite velocities (a state file's) too.
TEST(DemSceneParse, AGrainTooFastForTheTimeStepIsReportedWhenPrepared) {
  // dt = 0.1 t_R = 1.0145e-8 s, r = 0.1 mm: 2.5e-6 m a step is 246 m/s
  for (const char* speed : {"1e3 m/s", "1e300 m/s"}) {
    const auto problems = preparation_problems_of(
        replaced(listed_scene(), R"(["1 m/s", 0, 0])", std::string("[\"") + speed + "\", 0, 0]"));
    ASSERT_EQ(problems.size(), 1u) << protocol::format(problems);
    EXPECT_EQ(problems[0].pointer, "/particles/grains/0/velocity");
    EXPECT_NE(problems[0].message.find("grain 1 starts at "), std::string::npos)
        << protocol::format(problems[0]);
    EXPECT_NE(problems[0].message.find("m/s: it would move "), std::string::npos)
        << protocol::format(problems[0]);
    EXPECT_NE(
        problems[0].message.find("more than 2.5 % of its radius (0.0001 m), half the overlap a contact may "
                                 "reach (stability.max_overlap_fraction, 5 %)"),
        std::string::npos)
        << protocol::format(problems[0]);
  }
  EXPECT_TRUE(preparation_problems_of(replaced(listed_scene(), R"(["1 m/s", 0, 0])", R"(["240 m/s", 0, 0])"))
                  .empty());
  // the generator's speed is where a gas's velocities come from
  const auto gas = preparation_problems_of(replaced(valid_scene, R"("speed": 1.0)", R"("speed": "1 km/s")"));
  ASSERT_EQ(gas.size(), 1u) << protocol::format(gas);
  EXPECT_EQ(gas[0].pointer, "/particles/speed");

  LoadedScene loaded;
  loaded.scene = parse_scene(listed_scene(), "scene.json", ".");
  dem::Packing packing = dem::build_packing(loaded.scene);
  std::string pointer;
  EXPECT_EQ(initial_velocity_problem(loaded.scene, packing, 1e-8, pointer), "");
  packing.particles.angular_velocity[1].z() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(initial_velocity_problem(loaded.scene, packing, 1e-8, pointer),
            "grain 7: its angular velocity is not a finite number");
  EXPECT_EQ(pointer, "/particles/grains/1/angular_velocity");
  loaded.scene.particles.kind = dem::ParticleSource::Kind::state;  // a state file's grains
  loaded.scene.particles.path = "saved.state.h5";
  packing.particles.angular_velocity[1].z() = 0.0;
  packing.particles.velocity[0].x() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(initial_velocity_problem(loaded.scene, packing, 1e-8, pointer),
            "grain 1 (in saved.state.h5): its velocity is not a finite number");
  EXPECT_EQ(pointer, "/particles");
  // but a state's fast grain goes on at the state's time step, as it would have had its run never stopped
  // (a hot gas); at another step it is a new start's, and checked
  packing.particles.velocity[0].x() = 1e5;
  packing.continued = std::make_shared<dem::DemState>();
  packing.continued->clock.time_step = 1e-8;
  EXPECT_EQ(initial_velocity_problem(loaded.scene, packing, 1e-8, pointer), "");
  EXPECT_NE(initial_velocity_problem(loaded.scene, packing, 1e-7, pointer).find("starts at 1e+05 m/s"),
            std::string::npos);
}

// The listed grains (centres at x = -0.2 mm and 0.2 mm, r = 0.1 mm) in an open box with `walls`.
std::string listed_scene_with_walls(const std::string& walls) {
  return replaced(listed_scene(), R"("steps": 20)",
                  R"("steps": 20, "periodic": [false, false, false], "walls": )" + walls);
}

// Pushed through the wall at once, such a grain had been reported as a blow-up at step 0 ("loading too
// fast").
TEST(DemSceneParse, AGrainBehindAWallIsReportedWhenPrepared) {
  const auto behind = preparation_problems_of(
      listed_scene_with_walls(R"([ { "name": "side", "point": [0, 0, 0], "normal": [1, 0, 0] } ])"));
  ASSERT_EQ(behind.size(), 1u) << protocol::format(behind);
  EXPECT_EQ(behind[0].pointer, "/walls");
  EXPECT_NE(
      behind[0].message.find("grain 1 (r = 0.0001 m) lies behind wall side: its centre is 0.0002 m on the "
                             "side the wall's normal points away from"),
      std::string::npos)
      << protocol::format(behind[0]);
  const auto outside = preparation_problems_of(listed_scene_with_walls(
      R"([ { "name": "cup", "shape": "cylinder", "axis": [0, 0, 1], "radius": "0.15 mm" } ])"));
  ASSERT_EQ(outside.size(), 1u) << protocol::format(outside);
  EXPECT_EQ(outside[0].pointer, "/walls");
  EXPECT_NE(
      outside[0].message.find("grain 1 (r = 0.0001 m) lies outside wall cup: its centre is 0.0002 m from "
                              "the cylinder's axis, whose radius is 0.00015 m"),
      std::string::npos)
      << protocol::format(outside[0]);
  EXPECT_TRUE(
      preparation_problems_of(listed_scene_with_walls(
                                  R"([ { "name": "side", "point": ["-0.5 mm", 0, 0], "normal": [1, 0, 0] },
             { "name": "cup", "shape": "cylinder", "axis": [0, 0, 1], "radius": "0.5 mm" } ])"))
          .empty());
}

// Grains that start overlapping beyond the monitor's limit (of the smaller radius) had run into a blow-up at
// step 0 blamed on the loading; two sharing a centre into a -nan pressure. Smaller overlaps, as packings from
// files have, are fine.
TEST(DemSceneParse, GrainsOverlappingBeyondTheStabilityLimitAreReportedWhenPrepared) {
  const auto grain_7_at = [](const std::string& x) {  // grain 1 is at x = -0.2 mm, both of r = 0.1 mm
    return replaced(listed_scene(), R"("position": [2.0e-4, 0, 0])", R"("position": [)" + x + ", 0, 0]");
  };
  const auto deep = preparation_problems_of(grain_7_at("-0.5e-4"));
  ASSERT_EQ(deep.size(), 1u) << protocol::format(deep);
  EXPECT_EQ(deep[0].pointer, "/particles");
  EXPECT_NE(
      deep[0].message.find("grains 1 and 7 overlap by 50 % of the smaller radius at the start, beyond the "
                           "stability limit of 5 % (stability.max_overlap_fraction)"),
      std::string::npos)
      << protocol::format(deep[0]);
  const auto shared = preparation_problems_of(grain_7_at("-2.0e-4"));
  ASSERT_EQ(shared.size(), 1u) << protocol::format(shared);
  EXPECT_NE(shared[0].message.find("grains 1 and 7 have the same centre (-0.0002 m, 0 m, 0 m)"),
            std::string::npos)
      << protocol::format(shared[0]);
  // across the periodic box's boundary: 0.1 mm apart through it
  std::string across = replaced(grain_7_at("0.95e-3"), R"("position": ["-0.2 mm", 0, 0])",
                                R"("position": ["-0.95 mm", 0, 0])");
  const auto wrapped = preparation_problems_of(across);
  ASSERT_EQ(wrapped.size(), 1u) << protocol::format(wrapped);
  EXPECT_NE(wrapped[0].message.find("grains 1 and 7 overlap by 100 %"), std::string::npos)
      << protocol::format(wrapped[0]);
  EXPECT_TRUE(preparation_problems_of(grain_7_at("-2.0e-6")).empty());  // 2 %
  EXPECT_TRUE(preparation_problems_of(replaced(grain_7_at("-0.5e-4"), R"("record")",
                                               R"("stability": { "max_overlap_fraction": 0.6 }, "record")"))
                  .empty());
  // a wall: the cylinder's surface 0.05 mm from both centres
  const auto wall = preparation_problems_of(listed_scene_with_walls(
      R"([ { "name": "cup", "shape": "cylinder", "axis": [0, 0, 1], "radius": "0.25 mm" } ])"));
  ASSERT_EQ(wall.size(), 1u) << protocol::format(wall);
  EXPECT_EQ(wall[0].pointer, "/walls");
  EXPECT_NE(
      wall[0].message.find("grain 1 (r = 0.0001 m) overlaps wall cup by 50 % of its radius at the start, "
                           "beyond the stability limit of 5 %"),
      std::string::npos)
      << protocol::format(wall[0]);
}

TEST(DemSceneParse, GrainTooSmallForItsInertiaIsReportedWhenPrepared) {
  // m r^2 underflows: the inverse inertia is infinite and the first step would be NaN. (A scene's own radii
  // are bounded where it gives them, since 2026-12-25; a particle file's are checked as the grains are
  // built.)
  ScratchDir dir;
  const std::string grains = dir.write("tiny.xyzr", "0 0 0 1e-4\n1e-3 0 0 1e-80\n");
  const std::string text = R"({ "particles": { "source": "xyzr", "path": ")" + grains + R"(" } })";
  const auto problems = preparation_problems_of(text);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].message.find("grain 2"), std::string::npos) << protocol::format(problems[0]);
  EXPECT_NE(problems[0].message.find("moment of inertia"), std::string::npos)
      << protocol::format(problems[0]);
}

}  // namespace
}  // namespace pressrig::dem_scene
