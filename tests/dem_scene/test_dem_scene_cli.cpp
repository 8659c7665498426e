// `pressrig dem`: exit codes, the run file's layout and contents, the shipped scenes run for a few steps, and
// a blow-up recorded with its message.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <functional>
#include <future>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <thread>

#include "cli/exit_codes.hpp"
#include "dem_scene/dem_run_reader.hpp"
#include "dem_scene/load_scene.hpp"
#include "dem_scene_test_support.hpp"
#include "protocol/sha256.hpp"
#include "record/run_recorder.hpp"
#include "sim/dem/time_scales.hpp"

namespace pressrig::dem_scene {
namespace {

using testing::run_dem;
using testing::RunFileReader;
using testing::scene_path;
using testing::ScratchDir;

const std::string small_gas = R"({
  "name": "small_gas",
  "particles": { "source": "random_gas", "count": 60, "volume_fraction": 0.3,
                 "radius": "0.1 mm", "polydispersity": 0.05, "speed": 2.0, "seed": 11 },
  "material": { "shear_modulus": "29 GPa", "poisson_ratio": 0.2, "density": "2500 kg/m^3" },
  "contact": { "friction": 0.3, "gamma_n": 2.0e-3, "gamma_t": 2.0e-4 },
  "time_step_rayleigh": 0.1,
  "steps": 60,
  "record": { "thermo_every": 10, "trajectory_every": 20, "tracked_ids": [1, 5], "contacts_every": 30 },
  "threads": 1
})";

// small_gas run for `steps` steps, recording only `record` (the "record" object's text).
std::string long_gas(const std::string& steps, const std::string& record) {
  std::string text = small_gas;
  text.replace(text.find(R"("steps": 60)"), 11, R"("steps": )" + steps);
  const auto at = text.find(R"("record")");
  text.replace(at, text.find('}', at) + 1 - at, R"("record": )" + record);
  return text;
}

const char* thermo_columns[] = {"step",
                                "time",
                                "kinetic_energy",
                                "elastic_energy",
                                "pressure",
                                "contact_pressure",
                                "sigma_xx",
                                "sigma_yy",
                                "sigma_zz",
                                "coordination",
                                "coordination_without_rattlers",
                                "sliding_fraction",
                                "box_length_x",
                                "box_length_y",
                                "box_length_z"};

// The bytes of the file at `path`.
std::string read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(DemCli, HelpAndBadFlags) {
  const auto help = run_dem({"--help"});
  EXPECT_EQ(help.code, cli::exit_ok);
  EXPECT_NE(help.out.find("the run ended failed"), std::string::npos);
  EXPECT_NE(help.out.find("130 interrupted (Ctrl-C, SIGTERM, SIGHUP)"), std::string::npos) << help.out;
  EXPECT_EQ(run_dem({}).code, cli::exit_usage);
  EXPECT_EQ(run_dem({scene_path("colliding_gas_dt_sweep.json")}).code, cli::exit_usage);  // no --out
  EXPECT_EQ(run_dem({"a.json", "--out", "a.h5", "--bogus"}).code, cli::exit_usage);
  EXPECT_EQ(run_dem({"a.json", "--out", "a.h5", "--threads", "0"}).code, cli::exit_usage);
  EXPECT_EQ(run_dem({"a.json", "--out", "a.h5", "--steps", "ten"}).code, cli::exit_usage);
  EXPECT_EQ(run_dem({"a.json", "--out", "a.h5", "--steps", " -1"}).code, cli::exit_usage);
  EXPECT_EQ(run_dem({"a.json", "--out", "a.h5", "--threads", " 2"}).code, cli::exit_usage);
  EXPECT_EQ(run_dem({"a.json", "b.json", "--out", "a.h5"}).code, cli::exit_usage);
  const auto missing_value = run_dem({"a.json", "--out"});
  EXPECT_EQ(missing_value.code, cli::exit_usage);
  EXPECT_NE(missing_value.err.find("--out needs a value"), std::string::npos);
}

TEST(DemCli, UnreadableSceneAndUnwritableOutputAreIoErrors) {
  ScratchDir dir;
  const auto unreadable = run_dem({dir.file("none.json"), "--out", dir.file("o.h5")});
  EXPECT_EQ(unreadable.code, cli::exit_io_error);
  EXPECT_NE(unreadable.err.find("none.json"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir.file("o.h5")));
  const std::string scene = dir.write("gas.json", small_gas);
  const auto unwritable = run_dem({scene, "--out", dir.file("no_dir/o.h5")});
  EXPECT_EQ(unwritable.code, cli::exit_io_error);
  EXPECT_NE(unwritable.err.find("no_dir/o.h5"), std::string::npos);
}

TEST(DemCli, MalformedSceneExitsTwoWithLocatedMessages) {
  ScratchDir dir;
  std::string text = small_gas;
  text.replace(text.find("\"0.1 mm\""), 8, "\"-0.1 mm\"");
  text.replace(text.find("\"threads\""), 9, "\"thread\"");
  const std::string scene = dir.write("bad.json", text);
  const auto result = run_dem({scene, "--out", dir.file("o.h5")});
  EXPECT_EQ(result.code, cli::exit_invalid_input);
  EXPECT_NE(result.err.find(scene + ":4:"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("/particles/radius: radius must be > 0"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find(scene + ":10:"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("/thread: unknown key"), std::string::npos) << result.err;
  EXPECT_FALSE(std::filesystem::exists(dir.file("o.h5")));  // nothing written for a scene that never ran
}

TEST(DemCli, AGrainBehindAWallExitsTwoNamingTheGrainAndTheWall) {
  ScratchDir dir;
  const std::string scene = dir.write("behind.json", R"({
  "particles": { "source": "list", "box": { "lo": [-0.01, -0.01, -0.01], "hi": [0.01, 0.01, 0.01] },
                 "grains": [ { "position": [0, 0, -0.0005], "radius": 0.001 } ] },
  "walls": [ { "name": "floor", "point": [0, 0, 0], "normal": [0, 0, 1] } ],
  "periodic": [false, false, false]
})");
  const auto result = run_dem({scene, "--out", dir.file("o.h5")});
  EXPECT_EQ(result.code, cli::exit_invalid_input) << result.err;
  EXPECT_NE(result.err.find(scene + ":4:"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("/walls: grain 1 (r = 0.001 m) lies behind wall floor"), std::string::npos)
      << result.err;
  EXPECT_FALSE(std::filesystem::exists(dir.file("o.h5")));
}

TEST(DemCli, MissingParticleFileExitsTwo) {
  ScratchDir dir;
  const std::string scene = dir.write(
      "file.json", "{\n  \"particles\": { \"source\": \"lammps_data\", \"path\": \"missing.data\" }\n}\n");
  const auto result = run_dem({scene, "--out", dir.file("o.h5")});
  EXPECT_EQ(result.code, cli::exit_invalid_input);
  EXPECT_NE(result.err.find(scene + ":2:"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("/particles/path"), std::string::npos) << result.err;
}

TEST(DemCli, TimeStepAboveTheStabilityLimitExitsTwo) {
  ScratchDir dir;
  std::string text = small_gas;
  text.replace(text.find("\"time_step_rayleigh\": 0.1"), 25, "\"time_step\": \"2 us\"");
  const std::string scene = dir.write("fast.json", text);
  const auto result = run_dem({scene, "--out", dir.file("o.h5")});
  EXPECT_EQ(result.code, cli::exit_invalid_input);
  EXPECT_NE(result.err.find(scene + ":7:"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("/time_step: "), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("stability limit"), std::string::npos) << result.err;
}

TEST(DemCli, TimeStepAboveTheAccurateRangeRunsWithAWarning) {
  ScratchDir dir;
  std::string text = small_gas;
  text.replace(text.find("\"time_step_rayleigh\": 0.1"), 25, "\"time_step_rayleigh\": 0.5");
  const auto coarse = run_dem({dir.write("coarse.json", text), "--out", dir.file("coarse.h5")});
  EXPECT_EQ(coarse.code, cli::exit_ok) << coarse.err;
  EXPECT_NE(coarse.err.find("warning: dt"), std::string::npos) << coarse.err;
  EXPECT_NE(coarse.err.find(" is 0.5 Rayleigh times (the grains' shortest t_R): above 0.4 t_R"),
            std::string::npos)
      << coarse.err;
  const auto usual = run_dem({dir.write("usual.json", small_gas), "--out", dir.file("usual.h5")});
  EXPECT_EQ(usual.code, cli::exit_ok) << usual.err;
  EXPECT_EQ(usual.err.find("warning"), std::string::npos) << usual.err;
}

// Grains whose particle file gives them a hundredth of the material's density (25 kg/m^3), so a tenth of its
// Rayleigh time: the warning and the file's rayleigh_time are these grains' (dt had been 5 of their t_R).
TEST(DemCli, RayleighTimeIsThatOfTheGrainsInTheParticleFile) {
  ScratchDir dir;
  dir.write(
      "light.data",
      "two light grains\n\n2 atoms\n1 atom types\n-0.01 0.01 xlo xhi\n-0.01 0.01 ylo yhi\n"
      "-0.01 0.01 zlo zhi\n\nAtoms # sphere\n\n1 1 0.002 25 -0.0010001 0 0\n2 1 0.002 25 0.0010001 0 0\n");
  const std::string scene = dir.write("light.json", R"({
  "particles": { "source": "lammps_data", "path": "light.data" },
  "periodic": [false, false, false], "time_step_rayleigh": 0.5, "steps": 4
})");
  const auto result = run_dem({scene, "--out", dir.file("light.h5")});
  ASSERT_EQ(result.code, cli::exit_ok) << result.err;
  EXPECT_NE(result.err.find(" is 0.5 Rayleigh times (the grains' shortest t_R)"), std::string::npos)
      << result.err;
  dem::Material light;
  light.density = 25.0;
  RunFileReader file(dir.file("light.h5"));
  ASSERT_TRUE(file.valid());
  EXPECT_NEAR(std::stod(file.root_attributes().at("rayleigh_time")) / dem::rayleigh_time(light, 1e-3), 1.0,
              1e-9);
}

TEST(DemCli, ShortRunFileHasTheTablesWithUnitsInStepOrder) {
  ScratchDir dir;
  const std::string scene = dir.write("gas.json", small_gas);
  const std::string out = dir.file("gas.h5");
  const auto result = run_dem({scene, "--out", out});
  ASSERT_EQ(result.code, cli::exit_ok) << result.err;
  EXPECT_NE(result.out.find("60 grains"), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("0.1 t_R"), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("particle-steps/s"), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("s building the system"), std::string::npos) << result.out;

  RunFileReader file(out);
  ASSERT_TRUE(file.valid());
  const auto root = file.root_attributes();
  EXPECT_EQ(root.at("format"), "pressrig-dem-run");
  EXPECT_EQ(root.at("scene_name"), "small_gas");
  EXPECT_EQ(root.at("scene_text"), small_gas);
  EXPECT_EQ(root.at("scene_sha256"), protocol::sha256_hex(small_gas));
  EXPECT_EQ(root.at("end_status"), "completed");
  EXPECT_EQ(root.at("blowup_message"), "");
  EXPECT_EQ(root.at("steps_done"), "60");
  EXPECT_EQ(root.at("grains"), "60");
  EXPECT_FALSE(root.at("software_version").empty());
  EXPECT_EQ(root.at("start_time").size(), 20u);  // 2026-12-15T00:42:22Z

  for (const char* name : thermo_columns) {
    const std::string path = std::string("/thermo/") + name;
    ASSERT_TRUE(file.exists(path)) << path;
    EXPECT_EQ(file.shape(path), (std::vector<hsize_t>{7})) << path;  // steps 0, 10, ..., 60
    EXPECT_TRUE(file.attributes(path).count("units")) << path;
    EXPECT_FALSE(file.attributes(path)["long_name"].empty()) << path;
  }
  for (const char* path : {"/trajectories/position", "/contacts/force_on_i", "/contacts/sliding"})
    EXPECT_FALSE(file.attributes(path)["long_name"].empty()) << path;
  EXPECT_EQ(file.attributes("/thermo/pressure").at("units"), "Pa");
  EXPECT_EQ(file.attributes("/thermo/kinetic_energy").at("units"), "J");
  EXPECT_EQ(file.attributes("/thermo/time").at("units"), "s");
  EXPECT_EQ(file.attributes("/thermo/box_length_x").at("units"), "m");
  EXPECT_EQ(file.uint64s("/thermo/step"), (std::vector<std::uint64_t>{0, 10, 20, 30, 40, 50, 60}));
  const auto time = file.doubles("/thermo/time");
  EXPECT_TRUE(std::is_sorted(time.begin(), time.end()));
  EXPECT_NEAR(time.back(), 60 * std::stod(root.at("time_step")), 1e-20);
  const auto kinetic = file.doubles("/thermo/kinetic_energy");
  EXPECT_GT(kinetic.front(), 0.0);  // the gas was given speeds
  const auto box = file.doubles("/thermo/box_length_x");
  EXPECT_GT(box.front(), 0.0);

  // tracked grains 1 and 5 at steps 0, 20, 40, 60
  EXPECT_EQ(file.shape("/trajectories/position"), (std::vector<hsize_t>{8, 3}));
  EXPECT_EQ(file.attributes("/trajectories/position").at("units"), "m");
  EXPECT_EQ(file.attributes("/trajectories/velocity").at("units"), "m/s");
  const auto ids = file.int64s("/trajectories/id");
  EXPECT_EQ(std::count(ids.begin(), ids.end(), 1), 4);
  EXPECT_EQ(std::count(ids.begin(), ids.end(), 5), 4);
  const auto trajectory_steps = file.uint64s("/trajectories/step");
  EXPECT_TRUE(std::is_sorted(trajectory_steps.begin(), trajectory_steps.end()));

  // contact snapshots at steps 0, 30, 60: same row count in every column, forces 3-vectors
  const auto contact_steps = file.uint64s("/contacts/step");
  const std::size_t contacts = contact_steps.size();
  for (const char* column : {"/contacts/i", "/contacts/j", "/contacts/overlap", "/contacts/sliding"})
    EXPECT_EQ(file.shape(column), (std::vector<hsize_t>{contacts})) << column;
  EXPECT_EQ(file.shape("/contacts/force_on_i"), (std::vector<hsize_t>{contacts, 3}));
  EXPECT_EQ(file.attributes("/contacts/force_on_i").at("units"), "N");
  EXPECT_EQ(file.attributes("/contacts/overlap").at("units"), "m");
  for (std::uint64_t s : contact_steps) EXPECT_TRUE(s == 0 || s == 30 || s == 60) << s;
  for (double d : file.doubles("/contacts/overlap")) EXPECT_GT(d, 0.0);
  EXPECT_EQ(file.shape("/contacts/normal"), (std::vector<hsize_t>{contacts, 3}));
  EXPECT_EQ(file.attributes("/contacts/normal_force").at("units"), "N");
  const auto normal_force = file.doubles("/contacts/normal_force");
  ASSERT_EQ(normal_force.size(), contacts);
  const auto normals = file.doubles("/contacts/normal");
  const auto forces = file.doubles("/contacts/force_on_i");
  for (std::size_t c = 0; c < contacts; ++c) {
    const double dot = forces[3 * c] * normals[3 * c] + forces[3 * c + 1] * normals[3 * c + 1] +
                       forces[3 * c + 2] * normals[3 * c + 2];
    EXPECT_NEAR(normal_force[c], dot, 1e-12 * (1 + std::abs(dot)));
    EXPECT_NEAR(normals[3 * c] * normals[3 * c] + normals[3 * c + 1] * normals[3 * c + 1] +
                    normals[3 * c + 2] * normals[3 * c + 2],
                1.0, 1e-9);
  }
}

TEST(DemCli, FlagsOverrideStepsAndThreads) {
  ScratchDir dir;
  const std::string scene = dir.write("gas.json", small_gas);
  const std::string out = dir.file("gas.h5");
  const auto result = run_dem({scene, "--out", out, "--steps", "25", "--threads", "2"});
  ASSERT_EQ(result.code, cli::exit_ok) << result.err;
  RunFileReader file(out);
  const auto root = file.root_attributes();
  EXPECT_EQ(root.at("steps_requested"), "25");
  EXPECT_EQ(root.at("steps_done"), "25");
  EXPECT_EQ(root.at("threads"), "2");
  // thermo rows on multiples of thermo_every, and the state the run ended on
  EXPECT_EQ(file.uint64s("/thermo/step"), (std::vector<std::uint64_t>{0, 10, 20, 25}));

  // --steps 0, as "steps": 0 in a scene: the grains as built, recorded at step 0
  const std::string as_built = dir.file("built.h5");
  const auto built = run_dem({scene, "--out", as_built, "--steps", "0"});
  ASSERT_EQ(built.code, cli::exit_ok) << built.err;
  EXPECT_EQ(RunFileReader(as_built).root_attributes().at("steps_done"), "0");
  EXPECT_EQ(RunFileReader(as_built).uint64s("/thermo/step"), (std::vector<std::uint64_t>{0}));
}

TEST(DemCli, EveryShippedSceneRunsAFewStepsAndReadsBack) {
  ScratchDir dir;
  int ran = 0;
  for (const auto& entry : std::filesystem::directory_iterator(PRESSRIG_DEM_SCENES_DIR)) {
    if (entry.path().extension() != ".json") continue;
    SCOPED_TRACE(entry.path().string());
    const std::string out = dir.file(entry.path().stem().string() + ".h5");
    const auto result = run_dem({entry.path().string(), "--out", out, "--steps", "4", "--threads", "1"});
    ASSERT_EQ(result.code, cli::exit_ok) << result.err;
    RunFileReader file(out);
    ASSERT_TRUE(file.valid());
    const auto root = file.root_attributes();
    EXPECT_EQ(root.at("scene_name"), entry.path().stem().string());
    EXPECT_EQ(root.at("end_status"), "completed");
    EXPECT_EQ(root.at("steps_done"), "4");
    const auto steps = file.uint64s("/thermo/step");
    ASSERT_FALSE(steps.empty());
    EXPECT_EQ(steps.front(), 0u);
    EXPECT_TRUE(std::is_sorted(steps.begin(), steps.end()));
    for (double p : file.doubles("/thermo/pressure")) EXPECT_TRUE(std::isfinite(p));
    ++ran;
  }
  EXPECT_EQ(ran, 9);
}

TEST(DemCli, PackingThatCannotRunExitsTwoBeforeAnyOutput) {
  ScratchDir dir;
  std::string text = small_gas;
  // one fcc cell (4 grains) is shorter than two grain diameters plus the skin: no periodic box holds it
  text.replace(text.find(R"("source": "random_gas", "count": 60,)"), 36,
               R"("source": "fcc", "fcc_cells": 1,)");
  text.replace(text.find(R"("tracked_ids": [1, 5])"), 21, R"("tracked_ids": [1, 2])");
  const std::string scene = dir.write("cell.json", text);
  const auto result = run_dem({scene, "--out", dir.file("o.h5")});
  EXPECT_EQ(result.code, cli::exit_invalid_input) << result.err;
  EXPECT_NE(result.err.find(scene + ":3:"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("/particles: "), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("too short for its largest grain"), std::string::npos) << result.err;
  EXPECT_FALSE(std::filesystem::exists(dir.file("o.h5")));
}

// `pressrig dem ARGS`, sent SIGINT once its handler is in place (the default one would end this test
// process) and the run has gone on for 0.3 s; `before` is done just before the signal (`signal`, SIGINT
// unless given).
testing::CommandResult interrupted_run_dem(const cli::Args& args, const std::function<void()>& before = {},
                                           int signal = SIGINT) {
  std::atomic<bool> done{false};
  std::thread interrupter([&] {
    for (int waited = 0; waited < 6000 && !done; ++waited) {
      struct sigaction current {};
      sigaction(signal, nullptr, &current);
      if (current.sa_handler != SIG_DFL) {
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        if (!done && before) before();
        if (!done) ::kill(::getpid(), signal);
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  });
  auto result = run_dem(args);
  done = true;
  interrupter.join();
  return result;
}

// SIGINT while a long scene runs: the run ends at the next stretch of steps, exits 130, and the file keeps
// every thermo row recorded until then, marked aborted.
TEST(DemCli, InterruptEndsTheRunAndKeepsWhatWasRecorded) {
  ScratchDir dir;
  // 1.2e9 particle-steps, a minute's run; thermo only, so that even a run that failed to stop stays small
  const std::string scene = dir.write("long.json", long_gas("20000000", R"({ "thermo_every": 100 })"));
  const std::string out = dir.file("long.h5");
  const auto result = interrupted_run_dem({scene, "--out", out});
  EXPECT_EQ(result.code, cli::exit_aborted) << result.err;
  EXPECT_NE(result.err.find("interrupted after step"), std::string::npos) << result.err;
  RunFileReader file(out);
  ASSERT_TRUE(file.valid());
  const auto root = file.root_attributes();
  EXPECT_EQ(root.at("end_status"), "aborted");
  const std::uint64_t steps_done = std::stoull(root.at("steps_done"));
  EXPECT_GT(steps_done, 0u);
  EXPECT_LT(steps_done, 20000000u);
  // the file says why it ended, as a blown-up run's does (it had been empty)
  EXPECT_NE(root.at("blowup_message")
                .find("interrupted (Ctrl-C, SIGTERM or SIGHUP) after step " + std::to_string(steps_done)),
            std::string::npos)
      << root.at("blowup_message");
  const auto steps = file.uint64s("/thermo/step");
  ASSERT_FALSE(steps.empty());
  EXPECT_EQ(steps.size(), steps_done / 100 + 1);  // every 100 steps from step 0: none lost
  EXPECT_EQ(steps.back(), steps_done / 100 * 100);
}

// A FIFO at --state-out (nothing a state can be written to): it had held the run before it started (the check
// of who writes it opened it blocking), and later the state's rename replaced it. It is refused at once now,
// as every path that is no regular file is, and left where it is.
TEST(DemCli, AFifoAtTheStateOutIsRefusedAtOnceAndLeftAlone) {
  ScratchDir dir;
  const std::string scene = dir.write("gas.json", small_gas);
  const std::string fifo = dir.file("state.h5");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  auto run = std::async(std::launch::async, [&] {
    return run_dem({scene, "--out", dir.file("gas.h5"), "--state-out", fifo, "--steps", "5"});
  });
  if (run.wait_for(std::chrono::seconds(30)) != std::future_status::ready) {
    ADD_FAILURE() << "the run is held at the FIFO";
    while (run.wait_for(std::chrono::milliseconds(100)) != std::future_status::ready)
      ::close(::open(fifo.c_str(), O_WRONLY | O_NONBLOCK));
  }
  const auto result = run.get();
  EXPECT_EQ(result.code, cli::exit_io_error) << result.err;
  EXPECT_NE(result.err.find("--state-out " + fifo + " is not a regular file (a device, a pipe or a socket)"),
            std::string::npos)
      << result.err;
  EXPECT_TRUE(std::filesystem::is_fifo(fifo));
  EXPECT_FALSE(std::filesystem::exists(dir.file("gas.h5")));
}

// A --state-out that is a symbolic link: the state goes to the file it names, and the link stays. The rename
// of the partial file had replaced the link with the new state, its target keeping the old one.
TEST(DemCli, AStateOutThatIsALinkReplacesTheFileItNames) {
  ScratchDir dir;
  const std::string scene = dir.write("gas.json", small_gas);
  const std::string target = dir.file("state.h5"), link = dir.file("link.h5");
  ASSERT_EQ(run_dem({scene, "--out", dir.file("first.h5"), "--state-out", target, "--steps", "5"}).code,
            cli::exit_ok);
  std::filesystem::create_symlink(target, link);
  const std::string first_state = read_file_bytes(target);
  const auto second = run_dem({scene, "--out", dir.file("second.h5"), "--state-out", link, "--steps", "7"});
  EXPECT_EQ(second.code, cli::exit_ok) << second.err;
  EXPECT_TRUE(std::filesystem::is_symlink(link)) << "the link was replaced";
  EXPECT_NE(read_file_bytes(target), first_state) << "the state did not reach the file the link names";
  EXPECT_FALSE(std::filesystem::exists(target + ".partial"));
  EXPECT_FALSE(std::filesystem::exists(link + ".partial"));
}

// A run file replaced under the run (another file renamed onto its path) keeps nothing there: the interrupted
// run says so once, not that the file keeps what was recorded.
TEST(DemCli, AnInterruptedRunWhoseFileWasReplacedDoesNotSayTheFileKeepsItsRows) {
  ScratchDir dir;
  const std::string scene = dir.write("long.json", long_gas("20000000", R"({ "thermo_every": 100 })"));
  const std::string out = dir.file("long.h5");
  const std::string other = dir.write("other.h5", "another file");
  const auto result =
      interrupted_run_dem({scene, "--out", out}, [&] { std::filesystem::rename(other, out); });
  EXPECT_EQ(result.code, cli::exit_io_error) << result.err;
  EXPECT_NE(result.err.find("pressrig dem: interrupted after step "), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("the file was removed or replaced while it was written"), std::string::npos)
      << result.err;
  EXPECT_EQ(result.err.find("keeps"), std::string::npos) << result.err;
  std::ostringstream text;
  text << std::ifstream(out).rdbuf();
  EXPECT_EQ(text.str(), "another file");
}

// A closed terminal (SIGHUP) ends the run as Ctrl-C does, and the file's message names it among the
// interrupts (it had said "Ctrl-C or SIGTERM" after a SIGHUP).
TEST(DemCli, AHangUpEndsTheRunAsAnInterrupt) {
  ScratchDir dir;
  const std::string scene = dir.write("long.json", long_gas("20000000", R"({ "thermo_every": 100 })"));
  const std::string out = dir.file("long.h5");
  const auto result = interrupted_run_dem({scene, "--out", out}, {}, SIGHUP);
  EXPECT_EQ(result.code, cli::exit_aborted) << result.err;
  RunFileReader file(out);
  ASSERT_TRUE(file.valid());
  EXPECT_EQ(file.root_attributes().at("end_status"), "aborted");
  EXPECT_NE(
      file.root_attributes().at("blowup_message").find("interrupted (Ctrl-C, SIGTERM or SIGHUP) after step"),
      std::string::npos)
      << file.root_attributes().at("blowup_message");
}

// A scene whose records and checks are further apart than its run is as quick to interrupt: the run goes in
// stretches of at most 1e7 particle-steps whatever its intervals.
TEST(DemCli, AnInterruptIsHeardBetweenFarApartEvents) {
  ScratchDir dir;
  nlohmann::json scene =
      nlohmann::json::parse(long_gas("20000000", R"({ "thermo_every": 4611686018427387904 })"));
  scene["stability"] = {{"check_every", 4611686018427387904ULL}};
  const std::string path = dir.write("far.json", scene.dump(2));
  const std::string out = dir.file("far.h5");
  const auto result = interrupted_run_dem({path, "--out", out});
  EXPECT_EQ(result.code, cli::exit_aborted) << result.err;
  RunFileReader file(out);
  ASSERT_TRUE(file.valid());
  EXPECT_EQ(file.root_attributes().at("end_status"), "aborted");
  EXPECT_LT(std::stoull(file.root_attributes().at("steps_done")), 20000000u);
}

// A run killed outright (SIGKILL, a crash, the machine going down) keeps every row up to its last flush, at
// most a second old, in a file marked "running" that a SWMR reader opens.
TEST(DemCli, AKilledRunKeepsTheRowsItFlushed) {
  ScratchDir dir;
  const std::string scene = dir.write(
      "endless.json",
      long_gas("2000000000", R"({ "thermo_every": 1000, "trajectory_every": 1000, "tracked_ids": [1, 5] })"));
  const std::string out = dir.file("endless.h5");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::ostringstream discard;
    cli::dem_command({scene, "--out", out}, discard, discard);
    _exit(0);  // not reached: the run outlasts the test
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  ::kill(child, SIGKILL);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));

  RunFileReader file(out, true);
  ASSERT_TRUE(file.valid());
  const auto root = file.root_attributes();
  EXPECT_EQ(root.at("end_status"), "running");
  EXPECT_EQ(root.at("format_version"), "2");
  const auto steps = file.uint64s("/thermo/step");
  ASSERT_GE(steps.size(), 2u);  // flushed at least once, a second into the run
  for (std::size_t row = 0; row < steps.size(); ++row) ASSERT_EQ(steps[row], 1000 * row) << "row " << row;
  for (const char* column : thermo_columns)
    EXPECT_EQ(file.shape(std::string("/thermo/") + column)[0], steps.size()) << column;
  // and the tracked grains' rows of the same steps: a flush comes after a step's records
  const auto trajectory_steps = file.uint64s("/trajectories/step");
  EXPECT_EQ(trajectory_steps.size(), 2 * steps.size());
  for (std::size_t row = 0; row < trajectory_steps.size(); ++row)
    ASSERT_EQ(trajectory_steps[row], 1000 * (row / 2)) << "row " << row;
  EXPECT_EQ(file.shape("/trajectories/position"), (std::vector<hsize_t>{trajectory_steps.size(), 3}));

  std::ostringstream text, err;
  EXPECT_EQ(cli::inspect_command({out}, text, err), cli::exit_ok);
  EXPECT_NE(text.str().find("INTERRUPTED"), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("thermo          " + std::to_string(steps.size()) + " rows"), std::string::npos)
      << text.str();
  EXPECT_NE(err.str().find("is an interrupted run"), std::string::npos) << err.str();
}

// A disk that fills up mid-run (the file size capped with RLIMIT_FSIZE, in a child process) ends the run
// at the next stretch of steps, with exit code 5 and the reason, instead of running on without a record.
TEST(DemCli, AFileThatCannotBeWrittenEndsTheRunWithExitFive) {
  ScratchDir dir;
  const std::string scene = dir.write("endless.json", long_gas("2000000000", R"({ "thermo_every": 1 })"));
  const std::string out = dir.file("endless.h5");
  const std::string state =
      dir.file("state.h5");  // a few kB: it would fit under the cap, but must not be saved
  const std::string err_path = dir.file("err.txt");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    signal(SIGXFSZ, SIG_IGN);  // writes past the cap fail with EFBIG instead of ending the process
    const rlimit cap{1 << 20, RLIM_INFINITY};
    setrlimit(RLIMIT_FSIZE, &cap);
    std::ostringstream out_text, err_text;
    const int code = cli::dem_command({scene, "--out", out, "--state-out", state}, out_text, err_text);
    const rlimit lifted{RLIM_INFINITY, RLIM_INFINITY};
    setrlimit(RLIMIT_FSIZE, &lifted);
    std::ofstream(err_path) << err_text.str();
    _exit(code);
  }
  int status = 0;
  for (int waited = 0; waited < 600 && waitpid(child, &status, WNOHANG) == 0; ++waited)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  if (waitpid(child, &status, WNOHANG) == 0) {  // still running after 30 s: it did not stop
    ::kill(child, SIGKILL);
    waitpid(child, &status, 0);
    FAIL() << "the run went on after its file could no longer be written";
  }
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), cli::exit_io_error);
  std::ostringstream err;
  err << std::ifstream(err_path).rdbuf();
  EXPECT_NE(err.str().find("pressrig dem: cannot write " + out), std::string::npos) << err.str();
  // the run stopped because its rows could not be kept: not a state to continue from
  EXPECT_FALSE(std::filesystem::exists(state));
  EXPECT_EQ(err.str().find("state"), std::string::npos) << err.str();
}

TEST(DemCli, AStateThatCouldNotBeSavedIsFoundBeforeTheRun) {
  ScratchDir dir;
  const std::string out = dir.file("run.h5");
  const auto result = run_dem(
      {dir.write("gas.json", small_gas), "--out", out, "--state-out", dir.file("no/such/dir/state.h5")});
  EXPECT_EQ(result.code, cli::exit_io_error);
  EXPECT_NE(result.err.find("--state-out " + dir.file("no/such/dir/state.h5") + " is in " +
                            dir.file("no/such/dir") + ", a directory that does not exist; name a STATE.h5\n"),
            std::string::npos)
      << result.err;
  EXPECT_FALSE(std::filesystem::exists(out)) << "found before the run file was created";
}

// Shrinks one column of a run file to `rows` rows, or sets its first element, with HDF5 itself: the damage a
// bad disk or a careless script leaves.
void shrink_column(const std::string& path, const std::string& column, hsize_t rows) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t dataset = H5Dopen2(file, column.c_str(), H5P_DEFAULT);
  ASSERT_GE(dataset, 0) << column;
  EXPECT_GE(H5Dset_extent(dataset, &rows), 0) << column;
  H5Dclose(dataset);
  H5Fclose(file);
}

void set_first_flag(const std::string& path, const std::string& column, std::uint8_t value) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t dataset = H5Dopen2(file, column.c_str(), H5P_DEFAULT);
  ASSERT_GE(dataset, 0) << column;
  const hid_t space = H5Dget_space(dataset);
  const hsize_t start = 0, count = 1;
  H5Sselect_hyperslab(space, H5S_SELECT_SET, &start, nullptr, &count, nullptr);
  const hid_t memory = H5Screate_simple(1, &count, nullptr);
  EXPECT_GE(H5Dwrite(dataset, H5T_NATIVE_UINT8, memory, space, H5P_DEFAULT, &value), 0);
  H5Sclose(memory);
  H5Sclose(space);
  H5Dclose(dataset);
  H5Fclose(file);
}

// A file its run finished has every column end on the same row and flags of 0 or 1: one that does not is
// refused as damaged, naming the column, where it used to be summarised and analysed as if sound.
TEST(DemCli, ADamagedRunFileIsRefusedNamingTheColumn) {
  ScratchDir dir;
  nlohmann::json scene = nlohmann::json::parse(std::ifstream(scene_path("lammps_bench.json")));
  scene["particles"]["path"] = load_scene_file(scene_path("lammps_bench.json")).scene.particles.path;
  scene["steps"] = 20;
  scene["record"] = {{"thermo_every", 10}, {"contacts_every", 10}};  // 3 rows, 3 snapshots of 8900 contacts
  const std::string good = dir.file("packing.h5");
  ASSERT_EQ(run_dem({dir.write("packing.json", scene.dump(2)), "--out", good}).code, cli::exit_ok);
  const std::string short_thermo = dir.file("short_thermo.h5"),
                    short_contacts = dir.file("short_contacts.h5"), bad_flag = dir.file("bad_flag.h5");
  for (const std::string& copy : {short_thermo, short_contacts, bad_flag})
    std::filesystem::copy_file(good, copy);
  shrink_column(short_thermo, "/thermo/step", 2);
  shrink_column(short_contacts, "/contacts/i", 3);
  set_first_flag(bad_flag, "/contacts/sliding", 7);
  std::ostringstream text, err;
  EXPECT_EQ(cli::inspect_command({good}, text, err), cli::exit_ok) << err.str();
  EXPECT_NE(cli::inspect_command({short_thermo}, text, err), cli::exit_ok);
  EXPECT_NE(err.str().find("damaged file: dataset '/thermo/time' has 3 rows and /thermo/step 2"),
            std::string::npos)
      << err.str();
  EXPECT_NO_THROW(read_dem_contacts(good));
  try {
    read_dem_contacts(short_contacts);
    ADD_FAILURE() << "ragged /contacts columns were read";
  } catch (const pressrig::record::RecorderError& e) {
    EXPECT_NE(
        std::string(e.what()).find("the /contacts columns hold different numbers of rows (the shortest 3)"),
        std::string::npos)
        << e.what();
  }
  try {
    read_dem_contacts(bad_flag);
    ADD_FAILURE() << "a sliding flag of 7 was read";
  } catch (const pressrig::record::RecorderError& e) {
    EXPECT_NE(std::string(e.what()).find("/contacts/sliding row 0 holds 7 (0 or 1)"), std::string::npos)
        << e.what();
  }
}

// `pressrig inspect` on a DEM run file: its scene, end, time step, tables and first and last thermo rows,
// read from the file (the same numbers as the file's own datasets), as text and as JSON.
TEST(DemCli, InspectSummarisesADemRunFile) {
  ScratchDir dir;
  const std::string out = dir.file("gas.h5");
  ASSERT_EQ(run_dem({dir.write("gas.json", small_gas), "--out", out}).code, cli::exit_ok);
  std::size_t contact_steps = 0;
  std::vector<double> pressures;
  {
    RunFileReader file(out);
    auto steps = file.uint64s("/contacts/step");
    contact_steps = static_cast<std::size_t>(std::unique(steps.begin(), steps.end()) - steps.begin());
    pressures = file.doubles("/thermo/pressure");
  }
  std::ostringstream text, err;
  ASSERT_EQ(cli::inspect_command({out}, text, err), cli::exit_ok) << err.str();
  for (const std::string& line : std::vector<std::string>{
           "DEM scene       small_gas", "end status      completed", "grains          60 on 1 thread(s)",
           "steps           60 of 60", "thermo          7 rows", "trajectories    8 rows of 2 grain(s)",
           "0.1 Rayleigh times", "rows at " + std::to_string(contact_steps) + " step(s)"})
    EXPECT_NE(text.str().find(line), std::string::npos) << line << " in:\n" << text.str();

  std::ostringstream json;
  ASSERT_EQ(cli::inspect_command({out, "--json"}, json, err), cli::exit_ok) << err.str();
  const auto report = nlohmann::json::parse(json.str());
  EXPECT_EQ(report.at("format"), "pressrig-dem-run");
  EXPECT_EQ(report.at("format_version"), 2);
  EXPECT_EQ(report.at("end_status"), "completed");
  EXPECT_FALSE(report.at("interrupted").get<bool>());
  EXPECT_EQ(report.at("grains"), 60);
  EXPECT_EQ(report.at("steps_done"), 60);
  EXPECT_EQ(report.at("thermo").at("rows"), 7);
  EXPECT_EQ(report.at("thermo").at("first").at("step"), 0);
  EXPECT_EQ(report.at("thermo").at("last").at("step"), 60);
  EXPECT_EQ(report.at("thermo").at("first").at("pressure").get<double>(), pressures.front());
  EXPECT_EQ(report.at("thermo").at("last").at("pressure").get<double>(), pressures.back());
  EXPECT_EQ(report.at("trajectories").at("grains"), 2);
  EXPECT_EQ(report.at("contacts").at("steps"), contact_steps);
  EXPECT_EQ(report.at("units").at("pressure"), "Pa");
}

TEST(DemCli, BlowUpExitsFourWithTheMessageInTheFile) {
  ScratchDir dir;
  const std::string scene = dir.write("pair.json", testing::colliding_pair_scene);
  const std::string out = dir.file("pair.h5");
  const auto result = run_dem({scene, "--out", out});
  EXPECT_EQ(result.code, cli::exit_press_failure) << result.err;
  EXPECT_NE(result.err.find("blew up"), std::string::npos) << result.err;
  RunFileReader file(out);
  ASSERT_TRUE(file.valid());
  const auto root = file.root_attributes();
  EXPECT_EQ(root.at("end_status"), "blown_up");
  EXPECT_NE(root.at("blowup_message").find("overlap"), std::string::npos) << root.at("blowup_message");
  EXPECT_NE(result.err.find(root.at("blowup_message")), std::string::npos);
  EXPECT_LT(std::stoull(root.at("steps_done")), 10u);
  EXPECT_TRUE(file.exists("/thermo/step"));
}

// The probe's impact with one grain at 1e5 m/s: it passed through the other and the run said completed.
// A contact damping that blows a gas up between two checks is named as the cause (it had been put down to
// the time step's being too large for the stiffness: without the damping the same scene runs), with the step
// its thermo rows went non-finite; a blow-up without damping keeps its own cause.
TEST(DemCli, ABlowUpBetweenChecksNamesADampingTooStrongForTheTimeStep) {
  ScratchDir dir;
  nlohmann::json scene = {{"name", "damped_gas"},
                          {"particles",
                           {{"source", "random_gas"},
                            {"count", 200},
                            {"volume_fraction", 0.35},
                            {"radius", 1e-4},
                            {"polydispersity", 0.05},
                            {"speed", 5.0},
                            {"seed", 7}}},
                          {"contact", {{"friction", 0.3}, {"gamma_n", 2000}, {"gamma_t", 0}}},
                          {"time_step_rayleigh", 1.0},
                          {"steps", 100},
                          {"record", {{"thermo_every", 10}}}};
  const auto blown = run_dem({dir.write("damped.json", scene.dump()), "--out", dir.file("damped.h5")});
  EXPECT_EQ(blown.code, cli::exit_press_failure) << blown.err;
  EXPECT_NE(blown.err.find("DEM blow-up at step 100"), std::string::npos) << blown.err;
  EXPECT_NE(blown.err.find("Likely cause: contact damping or drag too strong for this time step"),
            std::string::npos)
      << blown.err;
  EXPECT_EQ(blown.err.find("contact stiffness"), std::string::npos) << blown.err;
  const auto steps = RunFileReader(dir.file("damped.h5")).uint64s("/thermo/step");
  const auto energy = RunFileReader(dir.file("damped.h5")).doubles("/thermo/kinetic_energy");
  ASSERT_EQ(steps.size(), energy.size());
  // The message names the first thermo row that is not finite, when there is one, and claims none otherwise.
  // (Here the grains fly apart with energies near 1e22 J, all finite, since a grain blown far out of the box
  // is no longer wrapped into it: the overflow of its image count, undefined behaviour, had made NaNs.)
  const auto first = std::find_if(energy.begin(), energy.end(), [](double e) { return !std::isfinite(e); });
  if (first != energy.end())
    EXPECT_NE(blown.err.find("The thermo rows are not finite from step " +
                             std::to_string(steps[first - energy.begin()]) + " on (checked every 100 steps)"),
              std::string::npos)
        << blown.err;
  else
    EXPECT_EQ(blown.err.find("The thermo rows are not finite"), std::string::npos) << blown.err;

  // The final line says a state that is not finite is not, and never prints "nan" for it.
  if (!energy.empty() && !std::isfinite(energy.back()))
    EXPECT_NE(blown.out.find("final: the state is not finite"), std::string::npos) << blown.out;
  else
    EXPECT_NE(blown.out.find("final: pressure "), std::string::npos) << blown.out;
  EXPECT_EQ(blown.out.find("nan"), std::string::npos) << blown.out;

  scene["contact"]["gamma_n"] = 0;
  const auto undamped = run_dem({dir.write("undamped.json", scene.dump()), "--out", dir.file("undamped.h5")});
  EXPECT_EQ(undamped.code, cli::exit_ok) << undamped.err;

  // A box squeezed too fast for the time step blows the same gas up with a little damping as without it
  // (more damping prevents it): the damping is not named (it was, from 12 contacts at the overlap limit).
  scene["contact"]["gamma_n"] = 30;
  scene["steps"] = 3000;
  const nlohmann::json squeeze = {{"mode", "strain_rate"}, {"strain_rate", "-3e4 1/s"}};
  scene["box_control"] = {{"every", 1}, {"axes", {squeeze, squeeze, squeeze}}};
  const auto squeezed = run_dem({dir.write("squeezed.json", scene.dump()), "--out", dir.file("squeezed.h5")});
  EXPECT_EQ(squeezed.code, cli::exit_press_failure) << squeezed.err;
  EXPECT_NE(squeezed.err.find("Likely cause: time step too large: contacts are crossed in too few steps"),
            std::string::npos)
      << squeezed.err;
  EXPECT_EQ(squeezed.err.find("damping"), std::string::npos) << squeezed.err;

  const auto pair =
      run_dem({dir.write("pair.json", testing::colliding_pair_scene), "--out", dir.file("p.h5")});
  EXPECT_EQ(pair.code, cli::exit_press_failure);
  EXPECT_EQ(pair.err.find("damping"), std::string::npos) << pair.err;
}

TEST(DemCli, AGrainTooFastForTheTimeStepExitsTwoBeforeAnyOutput) {
  ScratchDir dir;
  std::ifstream shipped(scene_path("impact_glass_spheres.json"));
  std::string text((std::istreambuf_iterator<char>(shipped)), std::istreambuf_iterator<char>());
  const auto at = text.find(R"("10 m/s")");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 8, R"("1e5 m/s")");
  const std::string scene = dir.write("fast.json", text);
  const auto result = run_dem({scene, "--out", dir.file("fast.h5")});
  EXPECT_EQ(result.code, cli::exit_invalid_input) << result.err;
  EXPECT_NE(result.err.find("fast.json:8:83: /particles/grains/0/velocity: grain 1 starts at 1e+05 m/s"),
            std::string::npos)
      << result.err;
  EXPECT_FALSE(std::filesystem::exists(dir.file("fast.h5")));
}

// Grains that start beyond the overlap limit are a scene error, not a blow-up at step 0 "loading too fast".
// What is known before the run to end it at its first step is refused before --out is touched (it was
// replaced, and the run ended blown up at step 0): a drag whose rate is past the time step's limit, and a
// strain rate whose first change takes the box below what its neighbour list needs. Just inside each, the
// scene runs.
TEST(DemCli, ADragOrAStrainRateTooFastForTheTimeStepExitsTwoBeforeAnyOutput) {
  ScratchDir dir;
  const std::string out = dir.write("old.h5", "an earlier run's file");
  auto expect_refused = [&](const nlohmann::json& scene, const std::string& where) {
    const auto result = run_dem({dir.write("scene.json", scene.dump(2)), "--out", out, "--overwrite"});
    EXPECT_EQ(result.code, cli::exit_invalid_input) << result.err;
    EXPECT_NE(result.err.find(where), std::string::npos) << result.err;
    std::ostringstream kept;
    kept << std::ifstream(out).rdbuf();
    EXPECT_TRUE(kept.str() == "an earlier run's file") << out << " was replaced";
  };
  auto runs = [&](const nlohmann::json& scene) {
    const auto result =
        run_dem({dir.write("fine.json", scene.dump(2)), "--out", dir.file("fine.h5"), "--overwrite"});
    EXPECT_EQ(result.code, cli::exit_ok) << result.err;
  };

  // one grain, dt 1e-8 s: Stokes drag on its spin, 20 pi eta r / m, at 2 / dt for eta = 2 / (dt 20 pi r / m)
  nlohmann::json grain = nlohmann::json::parse(R"({
    "name": "dragged",
    "particles": { "source": "list", "box": { "lo": ["-1 mm", "-1 mm", "-1 mm"], "hi": ["1 mm", "1 mm", "1 mm"] },
                   "grains": [ { "position": [0, 0, 0], "radius": "0.1 mm", "velocity": ["0.1 m/s", 0, 0] } ] },
    "periodic": [false, false, false],
    "time_step": "10 ns",
    "steps": 10
  })");
  const double m = 2500.0 * 4.0 / 3.0 * std::numbers::pi * 1e-12;  // the default density, 2500 kg/m^3
  const double limit = 2.0 / (1e-8 * 20.0 * std::numbers::pi * 1e-4 / m);
  grain["drag"] = {{"viscosity", 1e12}};
  expect_refused(grain, "/drag/viscosity: the drag damps grain 1 (r = 0.0001 m) at");
  grain["drag"] = {{"viscosity", 1.001 * limit}};
  expect_refused(grain, "(8 pi eta r^3 / I on its spin): rate x dt = 2.002");
  grain["drag"] = {{"viscosity", 0.999 * limit}};
  runs(grain);
  grain["drag"] = {{"fixed_coefficient", "1 kg/s"}};  // 1 / m = 9.5e7 1/s: rate x dt 0.95
  runs(grain);
  grain["drag"] = {{"fixed_coefficient", "3 kg/s"}};
  expect_refused(grain, "/drag/fixed_coefficient: the drag damps grain 1");

  nlohmann::json gas = nlohmann::json::parse(long_gas("10", R"({ "thermo_every": 10 })"));
  gas["box_control"] = {
      {"every", 1},
      {"axes",
       {{{"mode", "strain_rate"}, {"strain_rate", "-1e9 1/s"}}, {{"mode", "fixed"}}, {{"mode", "fixed"}}}}};
  expect_refused(gas,
                 "/box_control/axes/0/strain_rate: a strain rate of -1e+09 1/s over the box control's 1 "
                 "step(s)");
  gas["box_control"]["axes"][0]["strain_rate"] = "-1e3 1/s";
  runs(gas);
}

TEST(DemCli, GrainsOverlappingAtTheStartExitTwo) {
  ScratchDir dir;
  dir.write("pair.xyzr", "0 0 0 1e-4\n1.8e-4 0 0 1e-4\n");  // 20 % of the radius
  const std::string scene = dir.write("pair.json", R"({
  "name": "overlapping_pair",
  "particles": { "source": "xyzr", "path": "pair.xyzr" },
  "steps": 10
})");
  const auto result = run_dem({scene, "--out", dir.file("pair.h5")});
  EXPECT_EQ(result.code, cli::exit_invalid_input) << result.err;
  EXPECT_NE(result.err.find(scene + ":3:"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("/particles: grains 1 and 2 overlap by 20 % of the smaller "
                            "radius at the start, beyond the stability limit of 5 %"),
            std::string::npos)
      << result.err;
  EXPECT_FALSE(std::filesystem::exists(dir.file("pair.h5")));
}

// The LAMMPS comparison through the scene file and the CLI: the thermo row at step 1000 must equal the
// DemSystem bench's trace (docs/dem.md, LAMMPS mindlin/force: 930761.64 Pa), so every law parameter reached
// the core. The drag is set to LAMMPS's 6 pi eta_f R explicitly (the shipped scene's value is reported to the
// lead).
TEST(DemCli, LammpsBenchSceneReproducesTheBenchTrace) {
  ScratchDir dir;
  std::ifstream in(scene_path("lammps_bench.json"));
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json scene = nlohmann::json::parse(text.str());
  scene["particles"]["path"] = load_scene_file(scene_path("lammps_bench.json")).scene.particles.path;
  scene["drag"]["fixed_coefficient"] = 6.0 * std::numbers::pi * 0.1 * 1.0e-4;
  scene["steps"] = 1000;
  const std::string path = dir.write("bench.json", scene.dump(2));
  const std::string out = dir.file("bench.h5");
  const auto result = run_dem({path, "--out", out, "--threads", "1"});
  ASSERT_EQ(result.code, cli::exit_ok) << result.err;
  RunFileReader file(out);
  EXPECT_EQ(file.uint64s("/thermo/step"), (std::vector<std::uint64_t>{0, 1000}));
  const auto pressure = file.doubles("/thermo/contact_pressure");
  ASSERT_EQ(pressure.size(), 2u);
  EXPECT_NEAR(pressure[0], 988282.52, 0.01);
  EXPECT_NEAR(pressure[1], 930761.64, 0.01);
}

// The comparison packing with the paper's contact damping, strong (gamma_n in kg/(s m^(1/2))), at
// `dt_rayleigh`.
std::string damped_packing_scene(double gamma_n, double dt_rayleigh) {
  nlohmann::json scene = {
      {"name", "damped_packing"},
      {"particles",
       {{"source", "lammps_data"},
        {"path", load_scene_file(scene_path("lammps_bench.json")).scene.particles.path}}},
      {"material", {{"shear_modulus", 29.0e9}, {"poisson_ratio", 0.2}, {"density", 2500.0}}},
      {"contact", {{"friction", 0.3}, {"gamma_n", gamma_n}, {"gamma_t", 0.0}}},
      {"periodic", {true, true, true}},
      {"time_step_rayleigh", dt_rayleigh},
      {"steps", 200},
      {"record", {{"thermo_every", 100}}},
      {"threads", 1}};
  return scene.dump(2);
}

// A damping near the time step's limit makes every check iterate for the fastest rate, and the run says so
// with what to do; a run whose damping the quick bound proves stable does not mention it.
TEST(DemCli, ChecksThatIterateAreReportedWithTheirCost) {
  ScratchDir dir;
  const auto near =
      run_dem({dir.write("near.json", damped_packing_scene(2000.0, 0.05)), "--out", dir.file("near.h5")});
  ASSERT_EQ(near.code, cli::exit_ok) << near.err;
  EXPECT_NE(near.out.find("checks: 3 stability checks, every 100 steps, took "), std::string::npos)
      << near.out;
  EXPECT_NE(near.out.find("at 3 of them the damping's fastest rate had to be iterated for"),
            std::string::npos)
      << near.out;
  EXPECT_NE(near.out.find("stability.check_every"), std::string::npos) << near.out;
  // a run no longer than check_every is checked at its first and last steps whatever the interval: a larger
  // one is not the advice
  const auto short_run = run_dem({dir.write("short.json", damped_packing_scene(2000.0, 0.05)), "--out",
                                  dir.file("short.h5"), "--steps", "50"});
  ASSERT_EQ(short_run.code, cli::exit_ok) << short_run.err;
  EXPECT_NE(short_run.out.find("checks: 2 stability checks, every 100 steps"), std::string::npos)
      << short_run.out;
  EXPECT_EQ(short_run.out.find("check_every"), std::string::npos) << short_run.out;
  EXPECT_NE(short_run.out.find("To check less: stability.check_damping false once the scene is known to run"),
            std::string::npos)
      << short_run.out;
  const auto far =
      run_dem({dir.write("far.json", damped_packing_scene(2.0e-3, 0.05)), "--out", dir.file("far.h5")});
  ASSERT_EQ(far.code, cli::exit_ok) << far.err;
  EXPECT_EQ(far.out.find("had to be iterated"), std::string::npos) << far.out;
  // so damped that one grain's own rate is past the limit: that decides without a Lanczos pass, and the line
  // had said "(Lanczos, 0 passes each)"
  const auto past =
      run_dem({dir.write("past.json", damped_packing_scene(2.0e7, 0.05)), "--out", dir.file("past.h5")});
  ASSERT_EQ(past.code, cli::exit_press_failure) << past.err;
  EXPECT_NE(
      past.out.find("at 1 of them the quick bound could not prove the damping stable, and a grain's own "
                    "damping rate, past the time step's limit, decided it without iterating"),
      std::string::npos)
      << past.out;
  EXPECT_EQ(past.out.find("passes each"), std::string::npos) << past.out;
}

// One grain at rest in an open box: the smallest scene that runs.
const char* const one_grain_scene = R"({
  "name": "one",
  "particles": { "source": "list", "box": { "lo": [-0.01, -0.01, -0.01], "hi": [0.01, 0.01, 0.01] },
                 "grains": [ { "position": [0, 0, 0], "radius": 0.001 } ] },
  "periodic": [false, false, false],
  "steps": 2
})";

// "1 grains" in the summary line.
TEST(DemCli, OneGrainIsOneGrain) {
  ScratchDir dir;
  const auto result = run_dem({dir.write("one.json", one_grain_scene), "--out", dir.file("one.h5")});
  ASSERT_EQ(result.code, cli::exit_ok) << result.err;
  EXPECT_NE(result.out.find("scene one: 1 grain, dt "), std::string::npos) << result.out;
  EXPECT_EQ(result.err.find("threads on"), std::string::npos) << result.err;  // 1 thread: no warning
}

// Far more threads than processors are warned of (999 threads on 2 cores took seconds for what one thread
// did in milliseconds), and still run.
TEST(DemCli, MoreThreadsThanProcessorsAreWarnedOf) {
  ScratchDir dir;
  const auto result =
      run_dem({dir.write("one.json", one_grain_scene), "--out", dir.file("one.h5"), "--threads", "1024"});
  ASSERT_EQ(result.code, cli::exit_ok) << result.err;
  EXPECT_NE(result.err.find("warning: 1024 threads on "), std::string::npos) << result.err;
}

}  // namespace
}  // namespace pressrig::dem_scene
