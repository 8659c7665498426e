// Continuing a run: `pressrig dem --state-out` saves the system as the run ends, and a scene whose particles
// are {"source": "state"} goes on from it with the rows the run would have recorded had it never stopped.
// A continued scene may give the state's walls new velocities; what it cannot change (the box, the walls'
// geometry) and a state that is not one are refused before any output.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli/exit_codes.hpp"
#include "dem_scene/dem_run_file.hpp"
#include "dem_scene/dem_state_file.hpp"
#include "dem_scene_test_support.hpp"

namespace pressrig::dem_scene {
namespace {

using testing::run_dem;
using testing::RunFileReader;
using testing::scene_path;
using testing::ScratchDir;

// A gas with friction and contact damping: contacts stick and slide, so their history carries forces.
const std::string material = R"(
  "material": { "shear_modulus": "29 GPa", "poisson_ratio": 0.2, "density": "2500 kg/m^3" },
  "contact": { "friction": 0.3, "gamma_n": 2.0e-3, "gamma_t": 2.0e-4 },
  "time_step_rayleigh": 0.1,)";

std::string gas_scene(int steps, const std::string& more = "") {
  return R"({ "name": "gas",
  "particles": { "source": "random_gas", "count": 120, "volume_fraction": 0.35,
                 "radius": "0.1 mm", "polydispersity": 0.05, "speed": 5.0, "seed": 3 },)" +
         material + more + R"( "steps": )" + std::to_string(steps) +
         R"(, "record": { "thermo_every": 50 } })";
}

std::string continued_scene(const std::string& state, int steps, const std::string& more = "") {
  return R"({ "name": "continued", "particles": { "source": "state", "path": ")" + state + R"(" },)" +
         material + more + R"( "steps": )" + std::to_string(steps) +
         R"(, "record": { "thermo_every": 50 } })";
}

const char* compared_columns[] = {"time",     "kinetic_energy", "elastic_energy",  "pressure",
                                  "sigma_zz", "coordination",   "sliding_fraction"};

TEST(DemContinue, AContinuedRunRecordsTheRowsOfTheRunThatNeverStopped) {
  ScratchDir dir;
  const std::string whole = dir.file("whole.h5"), half = dir.file("half.h5"), state = dir.file("state.h5"),
                    rest = dir.file("rest.h5");
  ASSERT_EQ(run_dem({dir.write("whole.json", gas_scene(1000)), "--out", whole}).code, cli::exit_ok);
  const auto saved = run_dem({dir.write("half.json", gas_scene(500)), "--out", half, "--state-out", state});
  ASSERT_EQ(saved.code, cli::exit_ok) << saved.err;
  EXPECT_NE(saved.out.find("saved the state to " + state), std::string::npos) << saved.out;
  const auto continued = run_dem({dir.write("rest.json", continued_scene(state, 500)), "--out", rest});
  ASSERT_EQ(continued.code, cli::exit_ok) << continued.err;

  RunFileReader through(whole), second(rest);
  const auto through_steps = through.uint64s("/thermo/step");
  const auto second_steps = second.uint64s("/thermo/step");
  ASSERT_EQ(through_steps.size(), 21u);
  ASSERT_EQ(second_steps.size(), 11u);  // steps 500 to 1000: the state's steps go on
  for (std::size_t row = 0; row < second_steps.size(); ++row) {
    ASSERT_EQ(second_steps[row], through_steps[row + 10]);
    for (const char* column : compared_columns)
      EXPECT_EQ(second.doubles(std::string("/thermo/") + column)[row],
                through.doubles(std::string("/thermo/") + column)[row + 10])
          << column << " at step " << second_steps[row];
  }
  EXPECT_GT(through.doubles("/thermo/sliding_fraction")[20], 0.0) << "contacts should slide";
  EXPECT_EQ(second.root_attributes().at("continued_from"), state);
  EXPECT_EQ(through.root_attributes().at("continued_from"), "");
  // which state it was, once the file at that path is replaced: its step, when and by which scene it was
  // saved
  EXPECT_EQ(second.root_attributes().at("continued_from_step"), "500");
  EXPECT_EQ(second.root_attributes().at("continued_from_scene_sha256"),
            RunFileReader(half).root_attributes().at("scene_sha256"));
  EXPECT_FALSE(second.root_attributes().at("continued_from_written_time").empty());
  EXPECT_EQ(through.root_attributes().count("continued_from_step"), 0u);
  // a state named relative to its scene is recorded by its absolute path, which names it from anywhere
  const std::string relative = dir.file("relative.h5");
  ASSERT_EQ(run_dem({dir.write("relative.json", continued_scene("state.h5", 50)), "--out", relative}).code,
            cli::exit_ok);
  EXPECT_EQ(RunFileReader(relative).root_attributes().at("continued_from"),
            std::filesystem::absolute(state).lexically_normal().string());
}

// A run interrupted, or given a length, that is not a multiple of its intervals: the continued scene still
// records, checks and controls its box at the steps the whole run does (they count in the system's steps),
// and records its first step besides.
TEST(DemContinue, AStateSavedBetweenTheRecordsContinuesOnTheWholeRunsSteps) {
  ScratchDir dir;
  const std::string squeeze =
      R"( "box_control": { "every": 10, "axes": [ { "mode": "fixed" }, { "mode": "fixed" },
                                  { "mode": "strain_rate", "strain_rate": "-20 1/s" } ] },)";
  const std::string whole = dir.file("whole.h5"), state = dir.file("state.h5"), rest = dir.file("rest.h5");
  ASSERT_EQ(run_dem({dir.write("whole.json", gas_scene(1000, squeeze)), "--out", whole}).code, cli::exit_ok);
  ASSERT_EQ(run_dem({dir.write("part.json", gas_scene(537, squeeze)), "--out", dir.file("part.h5"),
                     "--state-out", state})
                .code,
            cli::exit_ok);
  const auto continued =
      run_dem({dir.write("rest.json", continued_scene(state, 463, squeeze)), "--out", rest});
  ASSERT_EQ(continued.code, cli::exit_ok) << continued.err;
  RunFileReader through(whole), second(rest);
  const auto second_steps = second.uint64s("/thermo/step");
  ASSERT_EQ(second_steps.size(), 11u);  // 537, then 550 to 1000
  EXPECT_EQ(second_steps[0], 537u);
  EXPECT_EQ(second_steps[1], 550u);
  EXPECT_EQ(second.root_attributes().at("steps_done"), "463");
  for (std::size_t row = 1; row < second_steps.size(); ++row) {
    ASSERT_EQ(second_steps[row], through.uint64s("/thermo/step")[row + 10]);
    for (const char* column : {"time", "pressure", "sliding_fraction", "box_length_z"})
      EXPECT_EQ(second.doubles(std::string("/thermo/") + column)[row],
                through.doubles(std::string("/thermo/") + column)[row + 10])
          << column << " at step " << second_steps[row];
  }
  EXPECT_LT(through.doubles("/thermo/box_length_z").back(), through.doubles("/thermo/box_length_z").front());

  // no steps: the state as it was saved, recorded once
  const std::string still = dir.file("still.h5");
  ASSERT_EQ(run_dem({dir.file("rest.json"), "--out", still, "--steps", "0"}).code, cli::exit_ok);
  RunFileReader unmoved(still);
  EXPECT_EQ(unmoved.uint64s("/thermo/step"), std::vector<std::uint64_t>{537});
  EXPECT_EQ(unmoved.doubles("/thermo/pressure"), std::vector<double>{second.doubles("/thermo/pressure")[0]});
}

// A scene of a grain on a floor under a plate moving down; the continued scene stops the plate.
std::string plate_scene() {
  return R"({ "name": "plate",
  "particles": { "source": "list", "box": { "lo": ["-1 mm", "-1 mm", "-1 mm"], "hi": ["1 mm", "1 mm", "1 mm"] },
                 "grains": [ { "position": [0, 0, "-0.9 mm"], "radius": "0.1 mm" } ] },
  "periodic": [false, false, false],
  "walls": [ { "name": "floor", "point": [0, 0, "-1 mm"], "normal": [0, 0, 1] },
             { "name": "plate", "point": [0, 0, "1 mm"], "normal": [0, 0, -1], "velocity": [0, 0, "-1 m/s"] } ],)" +
         material + R"( "steps": 400 })";
}

TEST(DemContinue, AContinuedSceneGivesTheStatesWallsNewVelocities) {
  ScratchDir dir;
  const std::string first = dir.file("first.h5"), second = dir.file("second.h5");
  ASSERT_EQ(
      run_dem({dir.write("plate.json", plate_scene()), "--out", dir.file("a.h5"), "--state-out", first}).code,
      cli::exit_ok);
  const auto stopped = run_dem({dir.write("stop.json", continued_scene(first, 400, R"(
    "walls": [ { "name": "plate", "velocity": [0, 0, 0] } ],)")),
                                "--out", dir.file("b.h5"), "--state-out", second});
  ASSERT_EQ(stopped.code, cli::exit_ok) << stopped.err;
  const auto moved = read_dem_state_walls(first);
  const auto held = read_dem_state_walls(second);
  ASSERT_EQ(moved.size(), 2u);
  ASSERT_EQ(held.size(), 2u);
  EXPECT_LT(moved[1].point.z(), 1e-3) << "the plate moved down in the first run";
  EXPECT_EQ(held[1].point, moved[1].point) << "and stopped in the second";
  EXPECT_EQ(held[1].velocity, dem::Vec3::Zero());
  EXPECT_EQ(held[0].point, moved[0].point);
}

struct Refusal {
  const char* what;
  std::string more;  // the continued scene's extra keys
  std::string words;
};

TEST(DemContinue, WhatAContinuedSceneCannotChangeIsRefusedBeforeAnyOutput) {
  ScratchDir dir;
  const std::string state = dir.file("state.h5");
  ASSERT_EQ(
      run_dem({dir.write("plate.json", plate_scene()), "--out", dir.file("a.h5"), "--state-out", state}).code,
      cli::exit_ok);
  const Refusal refusals[] = {
      {"a wall the state does not have", R"( "walls": [ { "name": "piston", "velocity": [0, 0, 0] } ],)",
       "the state has no wall piston to give a new velocity (its walls: floor, plate)"},
      {"a wall moved", R"( "walls": [ { "name": "plate", "point": [0, 0, 0], "velocity": [0, 0, 0] } ],)",
       "/walls/0/point: a continued scene's walls are its state's"},
      {"the box's axes", R"( "periodic": [true, true, true],)",
       "/periodic: a continued scene's box is its state's"},
      {"box control on a bounded axis",
       R"( "box_control": { "axes": [ { "mode": "fixed" }, { "mode": "fixed" },
                                    { "mode": "strain_rate", "strain_rate": -1.0 } ] },)",
       "box control on axis z needs a periodic axis, and the state's box is bounded there"},
  };
  for (const Refusal& refusal : refusals) {
    const std::string out = dir.file("refused.h5");
    const auto result =
        run_dem({dir.write("bad.json", continued_scene(state, 10, refusal.more)), "--out", out});
    EXPECT_EQ(result.code, cli::exit_invalid_input) << refusal.what << ": " << result.err;
    EXPECT_NE(result.err.find(refusal.words), std::string::npos) << refusal.what << ": " << result.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << refusal.what;
  }
}

TEST(DemContinue, AStateThatIsNotOneIsRefusedNamingTheFile) {
  ScratchDir dir;
  const std::string run = dir.file("run.h5");
  ASSERT_EQ(run_dem({dir.write("gas.json", gas_scene(10)), "--out", run}).code, cli::exit_ok);
  const auto missing =
      run_dem({dir.write("a.json", continued_scene(dir.file("none.h5"), 10)), "--out", dir.file("a.h5")});
  EXPECT_EQ(missing.code, cli::exit_invalid_input);
  EXPECT_NE(missing.err.find("/particles/path: state file \"" + dir.file("none.h5") + "\" does not exist"),
            std::string::npos)
      << missing.err;
  const auto a_run_file = run_dem({dir.write("b.json", continued_scene(run, 10)), "--out", dir.file("b.h5")});
  EXPECT_EQ(a_run_file.code, cli::exit_invalid_input);
  EXPECT_NE(a_run_file.err.find("pressrig-dem-run"), std::string::npos) << a_run_file.err;
  EXPECT_NE(a_run_file.err.find("--state-out"), std::string::npos) << a_run_file.err;
}

// A damaged state is found before the output file is touched: a run file the command would have replaced
// keeps its bytes, and the message names the state file and what is wrong with it.
TEST(DemContinue, ADamagedStateLeavesAnExistingRunFileAlone) {
  ScratchDir dir;
  const std::string state = dir.file("state.h5"), precious = dir.file("precious.h5");
  ASSERT_EQ(run_dem({dir.write("gas.json", gas_scene(100)), "--out", precious, "--state-out", state}).code,
            cli::exit_ok);
  LoadedDemState saved = read_dem_state_file(state);
  saved.state.particles.id[7] = saved.state.particles.id[3];
  const std::string damaged = dir.file("damaged.h5");
  write_dem_state_file(damaged, saved.state, saved.info);
  std::ifstream before_in(precious, std::ios::binary);
  const std::string before((std::istreambuf_iterator<char>(before_in)), {});
  const auto result =
      run_dem({dir.write("c.json", continued_scene(damaged, 10)), "--out", precious, "--overwrite"});
  EXPECT_EQ(result.code, cli::exit_invalid_input) << result.err;
  EXPECT_NE(
      result.err.find("/particles: DEM state file " + damaged + ": DemSystem: state has two grains with id"),
      std::string::npos)
      << result.err;
  std::ifstream after_in(precious, std::ios::binary);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(after_in)), {}), before)
      << "the run file was replaced";
}

// Steps counted on from a state stay within the step column's signed 64 bits; a wall is given one new
// velocity.
TEST(DemContinue, StepsPastTheCountAndAWallGivenTwiceAreRefused) {
  ScratchDir dir;
  const std::string state = dir.file("state.h5");
  ASSERT_EQ(
      run_dem({dir.write("plate.json", plate_scene()), "--out", dir.file("a.h5"), "--state-out", state}).code,
      cli::exit_ok);
  std::string text = continued_scene(state, 10);
  text.replace(text.find(R"("steps": 10)"), 11, R"("steps": 18446744073709551615)");
  const auto past = run_dem({dir.write("past.json", text), "--out", dir.file("past.h5")});
  EXPECT_EQ(past.code, cli::exit_invalid_input) << past.err;
  EXPECT_NE(past.err.find("would count past step 9223372036854775807"), std::string::npos) << past.err;
  EXPECT_FALSE(std::filesystem::exists(dir.file("past.h5")));
  const auto twice =
      run_dem({dir.write("twice.json",
                         continued_scene(state, 10, R"( "walls": [ { "name": "plate", "velocity": [0, 0, 0] },
                                               { "name": "plate", "velocity": [0, 0, 1] } ],)")),
               "--out", dir.file("twice.h5")});
  EXPECT_EQ(twice.code, cli::exit_invalid_input) << twice.err;
  EXPECT_NE(twice.err.find("wall plate is given a new velocity twice"), std::string::npos) << twice.err;
}

TEST(DemContinue, TheStateOutIsNeitherTheRunFileNorAnInput) {
  ScratchDir dir;
  const std::string scene = dir.write("gas.json", gas_scene(10));
  const auto same = run_dem({scene, "--out", dir.file("x.h5"), "--state-out", dir.file("x.h5")});
  EXPECT_EQ(same.code, cli::exit_usage);
  EXPECT_NE(same.err.find("is the run file"), std::string::npos) << same.err;
  const auto over_the_scene = run_dem({scene, "--out", dir.file("y.h5"), "--state-out", scene});
  EXPECT_EQ(over_the_scene.code, cli::exit_usage);
  EXPECT_NE(over_the_scene.err.find("is the scene file"), std::string::npos) << over_the_scene.err;
  const std::string state = dir.file("state.h5");
  ASSERT_EQ(run_dem({scene, "--out", dir.file("z.h5"), "--state-out", state}).code, cli::exit_ok);
  const auto over_its_state = run_dem(
      {dir.write("c.json", continued_scene(state, 10)), "--out", dir.file("w.h5"), "--state-out", state});
  EXPECT_EQ(over_its_state.code, cli::exit_usage);
  EXPECT_NE(over_its_state.err.find("is the state the scene continues from"), std::string::npos)
      << over_its_state.err;
}

// A --state-out another run is still writing (here a run file open in this process, whose lock is taken as
// another process's would be) is refused before this run starts, as --out is: the state's rename would have
// put the state where that run's file was, and that run's rows would have gone with it.
TEST(DemContinue, AStateOutAnotherRunIsWritingIsRefusedBeforeTheRun) {
  ScratchDir dir;
  const std::string busy = dir.file("busy.h5");
  DemRunFile other(busy, DemRunInfo{"other", "other.json", "{}", "", "test", "2026-12-21T00:00:00Z", 1, 1e-8,
                                    1e-7, 10, 1, "", "", "", 0});
  dem::ThermoRow row{};
  row.step = 7;
  other.callbacks().thermo(row);
  const std::string out = dir.file("x.h5");
  const auto refused = run_dem({dir.write("gas.json", gas_scene(5)), "--out", out, "--state-out", busy});
  EXPECT_EQ(refused.code, cli::exit_io_error) << refused.err;
  EXPECT_NE(refused.err.find("cannot save the state to " + busy + ": another pressrig run is writing it"),
            std::string::npos)
      << refused.err;
  EXPECT_FALSE(std::filesystem::exists(out)) << "refused before the run file was created";
  EXPECT_FALSE(std::filesystem::exists(busy + ".partial"));
  EXPECT_TRUE(other.still_at_path());
  other.finish(dem::SceneResult{}, end_completed, "2026-12-21T00:00:01Z");
  EXPECT_EQ(RunFileReader(busy).uint64s("/thermo/step"), (std::vector<std::uint64_t>{7}));
}

// A blown-up system is not worth continuing: no state is written.
TEST(DemContinue, ABlownUpRunSavesNoState) {
  ScratchDir dir;
  const std::string scene = dir.write("pair.json", testing::colliding_pair_scene);
  const std::string state = dir.file("state.h5");
  const auto result = run_dem({scene, "--out", dir.file("pair.h5"), "--state-out", state});
  EXPECT_EQ(result.code, cli::exit_press_failure) << result.err;
  EXPECT_FALSE(std::filesystem::exists(state));
  EXPECT_EQ(result.out.find("saved the state"), std::string::npos) << result.out;
  EXPECT_NE(result.err.find("no state was saved to " + state +
                            " (a blown-up system is not one to continue "
                            "from)\n"),
            std::string::npos)
      << result.err;
}

// The state an earlier run left at the path stays, but a chain would continue from it as if it were this
// run's end: stderr says it is not.
TEST(DemContinue, ABlownUpRunSaysTheStateAlreadyThereIsAnEarlierRuns) {
  ScratchDir dir;
  const std::string state = dir.file("state.h5");
  ASSERT_EQ(
      run_dem({dir.write("gas.json", gas_scene(10)), "--out", dir.file("gas.h5"), "--state-out", state}).code,
      cli::exit_ok);
  const auto earlier = std::filesystem::last_write_time(state);
  const auto result = run_dem({dir.write("pair.json", testing::colliding_pair_scene), "--out",
                               dir.file("pair.h5"), "--state-out", state});
  EXPECT_EQ(result.code, cli::exit_press_failure) << result.err;
  EXPECT_NE(result.err.find("no state was saved to " + state +
                            " (a blown-up system is not one to continue from); the file there is an earlier "
                            "run's, not where this run ended"),
            std::string::npos)
      << result.err;
  EXPECT_EQ(std::filesystem::last_write_time(state), earlier);
  EXPECT_EQ(read_dem_state_file(state).info.scene_name, "gas");
}

// The shipped chain for the paper's step strain (sim/dem/scenes/step_strain/): the 1 MPa packing, the strain
// and the hold, each continuing the last, a few steps each, with the state files in the test's directory.
TEST(DemContinue, TheShippedStepStrainChainContinuesScenesFromEachOthersStates) {
  ScratchDir dir;
  auto shipped_with_state = [&](const std::string& name, const std::string& state) {
    std::ifstream in(scene_path("step_strain/" + name));
    std::stringstream text;
    text << in.rdbuf();
    std::string scene = text.str();
    const auto at = scene.find("../../../../out/");
    EXPECT_NE(at, std::string::npos) << name << " should continue from a state in the repository's out/";
    const auto end = scene.find('"', at);
    scene.replace(at, end - at, state);
    return dir.write(name, scene);
  };
  const std::string packing = dir.file("packing.h5"), strained = dir.file("strained.h5");
  const auto compressed = run_dem({scene_path("compress_isotropic_1mpa.json"), "--out", dir.file("a.h5"),
                                   "--state-out", packing, "--steps", "20", "--threads", "1"});
  ASSERT_EQ(compressed.code, cli::exit_ok) << compressed.err;
  const auto strain = run_dem({shipped_with_state("strain.json", packing), "--out", dir.file("b.h5"),
                               "--state-out", strained, "--steps", "20", "--threads", "1"});
  ASSERT_EQ(strain.code, cli::exit_ok) << strain.err;
  const auto hold = run_dem({shipped_with_state("hold.json", strained), "--out", dir.file("c.h5"), "--steps",
                             "20", "--threads", "1"});
  ASSERT_EQ(hold.code, cli::exit_ok) << hold.err;

  RunFileReader strain_file(dir.file("b.h5")), hold_file(dir.file("c.h5"));
  EXPECT_EQ(strain_file.uint64s("/thermo/step").front(), 20u);
  EXPECT_EQ(hold_file.uint64s("/thermo/step").front(), 40u);
  const auto z = strain_file.doubles("/thermo/box_length_z");
  const auto x = strain_file.doubles("/thermo/box_length_x");
  // -100 1/s for 20 steps of 10 ns: ln(L_z) falls by 2e-5; the lateral lengths stay
  EXPECT_NEAR(std::log(z.back() / z.front()), -2e-5, 1e-12);
  EXPECT_EQ(x.back(), x.front());
  const auto held = hold_file.doubles("/thermo/box_length_z");
  EXPECT_EQ(held.front(), z.back());
  EXPECT_EQ(held.back(), z.back());

  // the other branch: the instantaneous step (one step, however long the packing ran) and the overdamped hold
  const std::string stepped = dir.file("stepped.h5");
  const auto step = run_dem({shipped_with_state("instant_step.json", packing), "--out", dir.file("d.h5"),
                             "--state-out", stepped, "--threads", "1"});
  ASSERT_EQ(step.code, cli::exit_ok) << step.err;
  const auto overdamped = run_dem({shipped_with_state("hold_overdamped.json", stepped), "--out",
                                   dir.file("e.h5"), "--steps", "20", "--threads", "1"});
  ASSERT_EQ(overdamped.code, cli::exit_ok) << overdamped.err;
  RunFileReader step_file(dir.file("d.h5")), overdamped_file(dir.file("e.h5"));
  EXPECT_EQ(step_file.uint64s("/thermo/step"), (std::vector<std::uint64_t>{20u, 21u}));
  const auto stepped_z = step_file.doubles("/thermo/box_length_z");
  EXPECT_NEAR(std::log(stepped_z.back() / stepped_z.front()), std::log(1.0 - 1e-4), 1e-9);
  EXPECT_EQ(overdamped_file.doubles("/thermo/box_length_z").back(), stepped_z.back());
  EXPECT_EQ(overdamped_file.uint64s("/thermo/step").back(), 41u);
}

}  // namespace
}  // namespace pressrig::dem_scene
