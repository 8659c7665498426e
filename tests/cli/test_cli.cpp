// End-to-end: the pressrig executable as an operator runs it, including interrupts and kill -9.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>
#include <tuple>

#include "cli_fixture.hpp"
#include "record/run_file.hpp"
#include "subprocess.hpp"

namespace pressrig {
namespace {

namespace fs = std::filesystem;
using test::run_process;

const std::string& exe = test::pressrig_exe;
const std::string& source_dir = test::pressrig_source_dir;
const std::string test_protocols = source_dir + "/tests/cli/protocols/";

using CliTest = test::CliDirectoryTest;

TEST_F(CliTest, TopLevelHelpVersionAndUnknownCommand) {
  EXPECT_EQ(run_process(exe, {"--help"}).exit_code, 0);
  const auto version = run_process(exe, {"--version"});
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_NE(version.out.find("pressrig "), std::string::npos);
  const auto unknown = run_process(exe, {"frobnicate"});
  EXPECT_EQ(unknown.exit_code, 64);
  EXPECT_NE(unknown.err.find("unknown command \"frobnicate\""), std::string::npos) << unknown.err;
  EXPECT_EQ(run_process(exe, {}).exit_code, 64);
}

TEST_F(CliTest, EverySubcommandHasHelp) {
  for (const std::string command : {"run", "validate", "inspect", "analyze"}) {
    const auto help = run_process(exe, {command, "--help"});
    EXPECT_EQ(help.exit_code, 0) << command;
    EXPECT_NE(help.out.find("usage: pressrig " + command), std::string::npos) << command << ": " << help.out;
  }
}

TEST_F(CliTest, RunRejectsBadFlagsNamingThem) {
  const std::string smoke = source_dir + "/protocols/smoke.json";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"run"}, "no protocol file"},
      {{"run", smoke, "--speed", "fast"}, "--speed \"fast\""},
      {{"run", smoke, "--speed", "-3x"}, "--speed \"-3x\""},
      {{"run", smoke, "--press", "tcp://127.0.0.1:9", "--seed", "9"},
       "--seed applies to the embedded simulated press"},
      {{"run", smoke, "--speed", "0x1x"}, "--speed \"0x1x\""},  // hexadecimal, which stod takes
      {{"run", smoke, "--speed", " 10x"}, "--speed \" 10x\""},
      {{"run", smoke, "--speed", "1e-300x"}, "the slowest pace offered is 0.5x"},
      {{"run", smoke, "--seed", "-1"}, "--seed \"-1\""},
      {{"run", smoke, "--seed", "12abc"}, "--seed \"12abc\""},
      {{"run", smoke, "--seed", " -1"}, "--seed \" -1\""},  // stoull skips the blank and wraps -1
      {{"run", smoke, "--bogus"}, "unknown option \"--bogus\""},
      {{"run", smoke, "--set", "confining"}, "--set \"confining\""},
      {{"run", smoke, "--specimen-param", "tau1=soon"}, "--specimen-param tau1"},
      {{"run", smoke, "--out"}, "--out needs a value"},
      // the value forgotten: a file named --overwrite was made until 2026-12-25, and the flag lost
      {{"run", smoke, "--out", "--overwrite"}, "--out needs a value, and \"--overwrite\" is an option"},
      {{"run", smoke, smoke}, "more than one protocol"},
  };
  for (const auto& [args, message] : cases) {
    const auto result = run_process(exe, args);
    EXPECT_EQ(result.exit_code, 64) << message;
    EXPECT_NE(result.err.find(message), std::string::npos)
        << "expected \"" << message << "\" in: " << result.err;
  }
}

// A message quotes what was typed, and what was typed may hold an escape sequence: `--set` names and flags
// reached the terminal raw, where "\x1b[2J" cleared the screen the message was on.
TEST_F(CliTest, WhatWasTypedIsQuotedWithItsControlCharactersWrittenOut) {
  const std::string smoke = source_dir + "/protocols/smoke.json";
  const std::vector<std::tuple<std::vector<std::string>, int, std::string>> cases = {
      {{"run", smoke, "--bogus\x1b[2J"}, 64, "unknown option \"--bogus\\x1B[2J\""},
      {{"run", smoke, "--speed", "\x1b[2Jx"}, 64, "--speed \"\\x1B[2Jx\""},
      {{"validate", smoke, "--set", "na\x1b[31mme=3"}, 2, "--set na\\x1B[31mme: no such parameter"},
      {{"validate", smoke, "--bogus\x07"}, 64, "unknown option \"--bogus\\x07\""},
      {{"inspect", "--bogus\x1b"}, 64, "--bogus\\x1B"},
      {{"analyze", "--bogus\x1b"}, 64, "--bogus\\x1B"},
      {{"dem", "--bogus\x1b"}, 64, "--bogus\\x1B"},
      {{"sim", "--listen", "tcp://\x1b[2J:1"}, 64, "--listen \"tcp://\\x1B[2J:1\""},
      {{"frob\x1b[2J"}, 64, "unknown command \"frob\\x1B[2J\""},
  };
  for (const auto& [args, code, message] : cases) {
    const auto result = run_process(exe, args);
    EXPECT_EQ(result.exit_code, code) << message << ": " << result.err;
    EXPECT_NE(result.err.find(message), std::string::npos)
        << "expected \"" << message << "\" in: " << result.err;
    EXPECT_EQ(result.err.find_first_of("\x1b\x07"), std::string::npos) << message << ": " << result.err;
  }
}

// --verbose promised the engine's decisions and logged nothing but a warning a trip repeated: it logs what
// the engine tells the press, with each answer, and what the press reports back.
TEST_F(CliTest, VerboseLogsEveryCommandToThePressAndEveryEventItReports) {
  const std::string file = out("verbose.h5");
  const auto run =
      run_process(exe, {"run", source_dir + "/protocols/smoke.json", "--verbose", "--quiet", "--out", file});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  for (const std::string expected :
       {"press: configure: ok", "press: activate with detector 1: load outside [-21000, 21000] N: unload",
        "press: activate (2 limit detectors): ok",
        "press: queue ramp position at 0.0005 m/s for 5 s until load >= 200 N, streamed at 100 Hz (tag 0): "
        "ok",
        "press: queue sine load 400 +- 200 N at 2 Hz for 10 cycles", "press: start: ok",
        "press: event segment_done at frame time 7.04 s, tag 2, cycles", "press: deactivate: ok"})
    EXPECT_NE(run.err.find(expected), std::string::npos) << expected << " not in:\n" << run.err;
  // the same run as without it
  const auto plain =
      run_process(exe, {"run", source_dir + "/protocols/smoke.json", "--quiet", "--out", out("plain.h5")});
  ASSERT_EQ(plain.exit_code, 0);
  EXPECT_EQ(plain.err, "");
  EXPECT_EQ(record::RunFile::open(file).samples().load,
            record::RunFile::open(out("plain.h5")).samples().load);
}

TEST_F(CliTest, SmokeRunCompletesAndTheFileSaysSo) {
  const std::string file = out("smoke.h5");
  const auto run =
      run_process(exe, {"run", source_dir + "/protocols/smoke.json", "--out", file, "--seed", "3"});
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  EXPECT_NE(run.out.find("completed"), std::string::npos);

  const auto runfile = record::RunFile::open(file);
  EXPECT_EQ(runfile.attribute("end_status"), "completed");
  EXPECT_EQ(runfile.attribute("seed"), "3");
  EXPECT_EQ(runfile.attribute("specimen_model"), "granular");
  EXPECT_GT(runfile.samples().size(), 500u);
  EXPECT_EQ(runfile.plan().size(), 7u);

  EXPECT_EQ(run_process(exe, {"inspect", file}).exit_code, 0);
  EXPECT_EQ(run_process(exe, {"analyze", file}).exit_code, 0);

  // The same file again without --overwrite is refused, with it replaced.
  const auto again = run_process(exe, {"run", source_dir + "/protocols/smoke.json", "--out", file});
  EXPECT_EQ(again.exit_code, 5);
  EXPECT_NE(again.err.find("--overwrite"), std::string::npos) << again.err;
  EXPECT_EQ(
      run_process(exe, {"run", source_dir + "/protocols/smoke.json", "--out", file, "--overwrite", "--quiet"})
          .exit_code,
      0);
}

TEST_F(CliTest, TheFileRecordsEverythingThePlanWasCompiledFrom) {
  const std::string file = out("fast.h5");
  const auto run =
      run_process(exe, {"run", source_dir + "/protocols/relaxation-fast.json", "--set", "confining=1 MPa",
                        "--set", "settle_time=1 s", "--set", "relax_time=10 s", "--quiet", "--out", file});
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  const auto runfile = record::RunFile::open(file);
  EXPECT_NE(runfile.attribute("protocol_text").find("\"extends\": \"step-relaxation.json\""),
            std::string::npos);
  EXPECT_EQ(runfile.attribute("protocol_extends"), "1");
  EXPECT_NE(runfile.attribute("protocol_base1_path").find("step-relaxation.json"), std::string::npos);
  EXPECT_NE(runfile.attribute("protocol_base1_text").find("\"name\": \"step-relaxation\""),
            std::string::npos);
  EXPECT_EQ(runfile.attribute("protocol_base1_sha256").size(), 64u);
  EXPECT_EQ(runfile.attribute("protocol_overrides"), "confining=1 MPa\nrelax_time=10 s\nsettle_time=1 s\n");
}

// The paper's stress relaxations span confining pressures of 0.1 to 5 MPa and step strains of 1e-3 to 3e-3:
// its corner (5 MPa, 3e-3) peaks at about 13.1 MPa on the simulated specimen jammed as the protocol jams it,
// and must run within the shipped limits (it tripped the 10 MPa limit until 2026-12-24, and 12 MPa once the
// protocol jammed the packing), which a run may still tighten or widen.
TEST_F(CliTest, ThePapersHardestRelaxationRunsWithinTheShippedLimits) {
  const std::string file = out("corner.h5");
  const auto run =
      run_process(exe, {"run", source_dir + "/protocols/relaxation-fast.json", "--set", "confining=5 MPa",
                        "--set", "step_strain=3e-3", "--set", "settle_time=10 s", "--set", "relax_time=10 s",
                        "--quiet", "--out", file});
  EXPECT_EQ(run.exit_code, 0) << run.out << run.err;
  const auto tighter =
      run_process(exe, {"run", source_dir + "/protocols/relaxation-fast.json", "--set", "confining=5 MPa",
                        "--set", "step_strain=3e-3", "--set", "settle_time=10 s", "--set", "relax_time=10 s",
                        "--set", "max_stress=10 MPa", "--quiet", "--out", out("corner-tight.h5")});
  EXPECT_EQ(tighter.exit_code, 3) << "the stress limit trips in the step: " << tighter.out << tighter.err;
}

// Two runs of one protocol on differently parametrised specimens are told apart by their files, not only by
// their data: every parameter in effect, and the --specimen-param overrides among them.
TEST_F(CliTest, TheFileRecordsTheSimulatedSpecimensParameters) {
  const std::string file = out("params.h5");
  const auto run =
      run_process(exe, {"run", source_dir + "/protocols/smoke.json", "--specimen-param", "compaction_rate=0",
                        "--specimen-param", "tau1=2.5", "--quiet", "--out", file});
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  const auto runfile = record::RunFile::open(file);
  EXPECT_EQ(runfile.attribute("specimen_overrides"), "compaction_rate=0\ntau1=2.5\n");
  const std::string all = runfile.attribute("specimen_parameters");
  EXPECT_NE(all.find("\ntau1=2.5 s\n"), std::string::npos) << all;
  EXPECT_NE(all.find("\ncompaction_rate=0 1/Pa\n"), std::string::npos) << all;
  EXPECT_NE(all.find("\nA=0.9 1\n"), std::string::npos) << "a default, named too: " << all;
  const auto shown = run_process(exe, {"inspect", file});
  EXPECT_NE(shown.out.find("specimen params compaction_rate=0, tau1=2.5"), std::string::npos) << shown.out;

  const std::string plain = out("defaults.h5");
  ASSERT_EQ(
      run_process(exe, {"run", source_dir + "/protocols/smoke.json", "--quiet", "--out", plain}).exit_code,
      0);
  const auto defaults = record::RunFile::open(plain);
  EXPECT_EQ(defaults.attribute("specimen_overrides"), "");
  EXPECT_NE(defaults.attribute("specimen_parameters").find("\ntau1=1.4 s\n"), std::string::npos);
  EXPECT_NE(run_process(exe, {"inspect", plain}).out.find("specimen params the model's defaults"),
            std::string::npos);
}

// The whole pipeline on a specimen that cannot relax: the paper's fast step, recorded by the engine and
// fitted by `analyze`, must come out as the step the protocol asked for and a ratio Ds(t)/Ds(0) of exactly 1.
TEST_F(CliTest, AnElasticSpecimenRelaxesNotAtAll) {
  const std::string file = out("elastic.h5");
  const auto run =
      run_process(exe, {"run", source_dir + "/protocols/relaxation-fast.json", "--specimen", "elastic",
                        "--set", "settle_time=1 s", "--set", "relax_time=100 s", "--quiet", "--out", file});
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  const auto analyzed = run_process(exe, {"analyze", file, "--json"});
  ASSERT_EQ(analyzed.exit_code, 0) << analyzed.err;
  const nlohmann::json json = nlohmann::json::parse(analyzed.out);
  ASSERT_EQ(json["relaxations"].size(), 1u) << analyzed.out;
  const auto& relax = json["relaxations"][0];
  EXPECT_NEAR(relax["step_strain"].get<double>(), 1.76e-3, 1e-6);
  EXPECT_NEAR(relax["step_duration_s"].get<double>(), 0.18, 2e-3);
  EXPECT_NEAR(relax["fit"]["A"]["value"].get<double>(), 1.0, 2e-4) << relax.dump();
}

TEST_F(CliTest, InvalidProtocolGivesItsPlaceAndExitTwo) {
  const auto result = run_process(exe, {"run", test_protocols + "bad-rate.json", "--out", out("x.h5")});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_NE(result.err.find("bad-rate.json:7:"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("/stages/0/rate"), std::string::npos) << result.err;
  EXPECT_FALSE(fs::exists(out("x.h5")));  // nothing ran, no file
}

// What only the press can refuse (a sine faster than its servo loop runs) is refused before any motion and
// before the run's file exists, and the message names the stage's place in the file as validate's
// diagnostics do. With --overwrite, the run the file holds is kept: a failed run of no samples replaced it
// (until 2026-12-25).
TEST_F(CliTest, AStageThePressRefusesIsNamedWithItsPlaceAndTouchesNoFile) {
  const std::string file = out("refused.h5");
  const auto run = run_process(exe, {"run", test_protocols + "too-fast-cycle.json", "--out", file});
  EXPECT_EQ(run.exit_code, 4) << run.out << run.err;
  EXPECT_NE(run.err.find("stage buzz (" + test_protocols +
                         "too-fast-cycle.json:9:5: /stages/1) was refused by the press"),
            std::string::npos)
      << run.err;
  EXPECT_NE(run.err.find("frequency 200 Hz"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("at most 100 Hz"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("nothing moved and no file was written"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(file));

  const std::string earlier = out("earlier.h5");
  ASSERT_EQ(
      run_process(exe, {"run", source_dir + "/protocols/smoke.json", "--quiet", "--out", earlier}).exit_code,
      0);
  const auto samples_before = record::RunFile::open(earlier).samples().size();
  const auto again =
      run_process(exe, {"run", test_protocols + "too-fast-cycle.json", "--out", earlier, "--overwrite"});
  EXPECT_EQ(again.exit_code, 4) << again.out << again.err;
  const auto kept = record::RunFile::open(earlier);
  EXPECT_EQ(kept.attribute("end_status"), "completed");
  EXPECT_EQ(kept.samples().size(), samples_before);
}

// Two runs started within one second had one default name: the second was refused with "exists (use
// --overwrite to replace it)", advice that would have destroyed the first. A default name is never taken,
// and the next one lists after it (until 2026-12-25 the first had no suffix and the next "-2", which listed
// before it, and "-10" before "-2").
TEST_F(CliTest, TheDefaultOutputNameIsNeverOneThatExists) {
  std::vector<std::string> taken;
  const auto now = std::chrono::system_clock::now();
  for (int s = 0; s <= 10; ++s) {  // this second and the next ten, whichever the run starts in
    const std::time_t t = std::chrono::system_clock::to_time_t(now + std::chrono::seconds(s));
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", std::gmtime(&t));
    taken.push_back(out(std::string("smoke-") + stamp + "_001.h5"));
    std::ofstream(taken.back()) << "an earlier run";
  }
  const auto run =
      run_process("/bin/sh", {"-c", "cd '" + dir.string() + "' && exec '" + exe + "' run '" + source_dir +
                                        "/protocols/smoke.json' --speed max --quiet"});
  EXPECT_EQ(run.exit_code, 0) << run.out << run.err;
  for (const auto& path : taken) EXPECT_EQ(test::read_text(path), "an earlier run") << path;
  std::size_t second_names = 0;
  for (const auto& entry : fs::directory_iterator(dir))
    if (const std::string name = entry.path().filename().string(); name.ends_with("_002.h5")) {
      ++second_names;
      EXPECT_EQ(record::RunFile::open(entry.path().string()).attribute("end_status"), "completed");
      const std::string first_name = name.substr(0, name.size() - std::string("_002.h5").size()) + "_001.h5";
      EXPECT_LT(first_name, name);  // in a listing, after the name it moved on from
    }
  EXPECT_EQ(second_names, 1u) << run.out;
}

// With every default name of the second taken, the run is refused without the advice to use --overwrite,
// which would replace one of them.
TEST_F(CliTest, ARunWhoseDefaultNamesAreAllTakenSaysToNameOne) {
  const auto now = std::chrono::system_clock::now();
  for (int s = 0; s <= 10; ++s) {
    const std::time_t t = std::chrono::system_clock::to_time_t(now + std::chrono::seconds(s));
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", std::gmtime(&t));
    for (int k = 1; k <= 999; ++k) {
      char name[64];
      std::snprintf(name, sizeof name, "smoke-%s_%03d.h5", stamp, k);
      std::ofstream(out(name)) << "an earlier run";
    }
  }
  const auto run =
      run_process("/bin/sh", {"-c", "cd '" + dir.string() + "' && exec '" + exe + "' run '" + source_dir +
                                        "/protocols/smoke.json' --speed max --quiet"});
  EXPECT_EQ(run.exit_code, 5) << run.out << run.err;
  EXPECT_NE(run.err.find("every default name of this second is taken"), std::string::npos) << run.err;
  EXPECT_EQ(run.err.find("--overwrite"), std::string::npos) << run.err;
}

// A reader of stdout that goes away (`| head`) and a launcher that closed stdout: until 2026-12-25 the first
// killed the run with SIGPIPE (exit 141, the file unfinished, the specimen loaded over a wire), and the
// second opened the run file on descriptor 1 and wrote the progress text into it.
TEST_F(CliTest, ARunOutlivesAClosedOrBrokenStdout) {
  const std::string smoke = source_dir + "/protocols/smoke.json";
  const auto piped =
      run_process("/bin/bash", {"-c", "set -o pipefail; '" + exe + "' run '" + smoke +
                                          "' --speed 10x --out '" + out("piped.h5") +
                                          "' | head -c 1 >/dev/null; echo \"run exit ${PIPESTATUS[0]}\""});
  EXPECT_NE(piped.out.find("run exit 0"), std::string::npos) << piped.out << piped.err;
  EXPECT_EQ(record::RunFile::open(out("piped.h5")).attribute("end_status"), "completed");

  const auto closed = run_process(
      "/bin/bash",
      {"-c", "exec '" + exe + "' run '" + smoke + "' --speed max --out '" + out("closed.h5") + "' >&-"});
  EXPECT_EQ(closed.exit_code, 0) << closed.err;
  EXPECT_EQ(record::RunFile::open(out("closed.h5")).attribute("end_status"), "completed");
}

// A path the system cannot look at is a file error (5), not an internal one (1, "filesystem error" until
// 2026-12-25), and a directory as --out is a file that cannot be written, as for `dem`.
TEST_F(CliTest, AnOutputPathTheSystemRefusesIsAFileError) {
  const std::string smoke = source_dir + "/protocols/smoke.json";
  const auto too_long =
      run_process(exe, {"run", smoke, "--speed", "max", "--out", out(std::string(300, 'a') + ".h5")});
  EXPECT_EQ(too_long.exit_code, 5) << too_long.err;
  EXPECT_NE(too_long.err.find("File name too long"), std::string::npos) << too_long.err;
  const auto directory = run_process(exe, {"run", smoke, "--speed", "max", "--out", dir.string()});
  EXPECT_EQ(directory.exit_code, 5) << directory.err;
  EXPECT_NE(directory.err.find("is a directory"), std::string::npos) << directory.err;
}

// A file a live run writes says `running` as an interrupted one does; its writer lock tells them apart (until
// 2026-12-25 inspect called a run still recording "an interrupted run").
TEST_F(CliTest, InspectTellsARunStillRecordingFromAnInterruptedOne) {
  const std::string file = out("live.h5");
  const auto live = run_process(
      "/bin/bash",
      {"-c", "'" + exe + "' run '" + source_dir + "/protocols/smoke.json' --speed realtime --quiet --out '" +
                 file + "' & sleep 1.5; '" + exe + "' inspect '" + file + "'; kill -INT $!; wait $!"});
  EXPECT_NE(live.out.find("RECORDING: end_status is 'running' and a process holds the file's writer lock"),
            std::string::npos)
      << live.out << live.err;
  EXPECT_NE(live.err.find("is still being recorded"), std::string::npos) << live.err;
  EXPECT_EQ(record::RunFile::open(file).attribute("end_status"), "aborted");
}

// An --out that names a device, a pipe or a socket is refused before anything is opened, and the node stays:
// a run that failed on a device (H5Fstart_swmr_write: Invalid argument) removed the node it had opened, and
// as root `--out /dev/null --overwrite` removed /dev/null. (The device node needs the right to make one.)
TEST_F(CliTest, AnOutputThatIsNoRegularFileIsRefusedAndLeftWhereItIs) {
  const std::string smoke = source_dir + "/protocols/smoke.json";
  const std::string scene = source_dir + "/sim/dem/scenes/impact_glass_spheres.json";
  std::vector<std::string> nodes = {out("pipe.h5")};
  ASSERT_EQ(::mkfifo(nodes[0].c_str(), 0600), 0);
  // root may still be refused one (in a user namespace): then the pipe alone is tried
  if (::mknod(out("null.h5").c_str(), S_IFCHR | 0666, ::makedev(1, 3)) == 0)
    nodes.push_back(out("null.h5"));
  else
    ASSERT_TRUE(errno == EPERM || errno == EACCES) << std::strerror(errno);
  for (const std::string& node : nodes) {
    for (const std::vector<std::string>& command :
         {std::vector<std::string>{"run", smoke, "--speed", "max", "--out", node, "--overwrite"},
          std::vector<std::string>{"dem", scene, "--out", node, "--overwrite", "--steps", "5"}}) {
      const auto refused = run_process(exe, command);
      EXPECT_EQ(refused.exit_code, 5) << command[0] << " onto " << node << ": " << refused.err;
      EXPECT_NE(refused.err.find(node + " is not a regular file (a device, a pipe or a socket)"),
                std::string::npos)
          << refused.err;
      const auto kind = fs::status(node).type();
      EXPECT_TRUE(kind == fs::file_type::fifo || kind == fs::file_type::character)
          << command[0] << " removed or replaced " << node;
    }
  }
}

TEST_F(CliTest, MissingProtocolAndUnwritableOutputAreFileErrors) {
  EXPECT_EQ(run_process(exe, {"run", out("nope.json")}).exit_code, 5);
  const auto unwritable =
      run_process(exe, {"run", source_dir + "/protocols/smoke.json", "--out", out("no/such/dir/x.h5")});
  EXPECT_EQ(unwritable.exit_code, 5);
  EXPECT_NE(unwritable.err.find("no/such/dir/x.h5"), std::string::npos) << unwritable.err;
  EXPECT_NE(unwritable.err.find("is in " + out("no/such/dir") + ", a directory that does not exist"),
            std::string::npos)
      << unwritable.err;
  const auto onto_a_directory = run_process(
      exe, {"dem", source_dir + "/sim/dem/scenes/impact_glass_spheres.json", "--out", dir.string()});
  EXPECT_EQ(onto_a_directory.exit_code, 5);
  EXPECT_NE(onto_a_directory.err.find(dir.string() + " is a directory; name a FILE.h5"), std::string::npos)
      << onto_a_directory.err;
}

// The specimen and the press are command-line choices: a mistake in them is a bad option (64), found before
// the protocol is read or a link is opened.
TEST_F(CliTest, AnUnknownSpecimenOrAMalformedPressUriIsABadOption) {
  const std::string smoke = source_dir + "/protocols/smoke.json";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--specimen", "jelly"}, "--specimen \"jelly\": no such model (known: elastic, granular)"},
      {{"--specimen-param", "no_such=1"}, "--specimen-param: granular: unknown parameter 'no_such'"},
      {{"--specimen", "elastic", "--specimen-param", "tau1=1"}, "elastic: unknown parameter 'tau1'"},
      {{"--specimen-param", "A=0.95"}, "A + B must be < 1"},  // checked across the parameters
      {{"--press", "foo://bar"}, "--press \"foo://bar\": expected sim, tcp://HOST:PORT"},
      {{"--press", "tcp://127.0.0.1:99999"}, "--press: "},
      {{"--press", "tcp://:5025"}, "--press: "},
      {{"--out", ""}, "--out \"\": expected a file name"},
  };
  for (const auto& [flags, message] : cases) {
    std::vector<std::string> args = {"run", smoke, "--out", out("x.h5")};
    args.insert(args.end(), flags.begin(), flags.end());
    const auto result = run_process(exe, args);
    EXPECT_EQ(result.exit_code, 64) << message << ": " << result.err;
    EXPECT_NE(result.err.find(message), std::string::npos) << result.err;
  }
  EXPECT_FALSE(fs::exists(out("x.h5")));
}

TEST_F(CliTest, LimitTripEndsSafelyWithExitThree) {
  const std::string file = out("trip.h5");
  const auto run =
      run_process(exe, {"run", test_protocols + "limit-trip.json", "--specimen", "elastic", "--out", file});
  EXPECT_EQ(run.exit_code, 3) << run.out << run.err;
  const auto runfile = record::RunFile::open(file);
  EXPECT_EQ(runfile.attribute("end_status"), "limit_tripped");
  const auto& events = runfile.events();
  EXPECT_TRUE(
      std::any_of(events.begin(), events.end(), [](const auto& e) { return e.kind == "limit_trip"; }));
  EXPECT_LT(runfile.samples().load.back(), 10.0);  // unloaded
}

// A load step whose load stays within every limit drives the crosshead at hundreds of mm/min: the crosshead
// speed limit, which no load-time check can bound in load control, trips it, and the run ends unloaded.
TEST_F(CliTest, ACrossheadRunawayTripsTheSpeedLimit) {
  const std::string file = out("runaway.h5");
  const auto run = run_process(
      exe, {"run", test_protocols + "runaway-speed.json", "--specimen", "elastic", "--out", file, "--quiet"});
  EXPECT_EQ(run.exit_code, 3) << run.out << run.err;
  EXPECT_NE(run.out.find("crosshead speed"), std::string::npos) << run.out;
  const auto runfile = record::RunFile::open(file);
  EXPECT_EQ(runfile.attribute("end_status"), "limit_tripped");
  EXPECT_LT(runfile.samples().load.back(), 10.0);  // unloaded
}

TEST_F(CliTest, InterruptEndsSafelyAndKeepsACompleteFile) {
  const std::string file = out("interrupted.h5");
  const auto run = run_process(
      exe, {"run", test_protocols + "long-hold.json", "--speed", "20x", "--out", file, "--seed", "2"}, SIGINT,
      "stage 2/2", std::chrono::milliseconds(300));
  EXPECT_EQ(run.exit_code, 130) << run.out << run.err;
  EXPECT_NE(run.err.find("ending the run safely"), std::string::npos) << run.err;
  const auto runfile = record::RunFile::open(file);
  EXPECT_EQ(runfile.attribute("end_status"), "aborted");
  const auto& events = runfile.events();
  EXPECT_TRUE(std::any_of(events.begin(), events.end(), [](const auto& e) { return e.kind == "abort"; }));
  EXPECT_EQ(events.back().kind, "run_end");
  const auto& samples = runfile.samples();
  ASSERT_GT(samples.size(), 10u);
  EXPECT_LT(samples.load.back(), 10.0);  // the safe ending unloaded the specimen
  EXPECT_EQ(samples.stage.back(), 2u);   // and its samples carry the safe-ending tag
}

// Ctrl-Z suspended the process, and a frame on its own clock ran its segment with nobody supervising it. It
// pauses the run instead (the press holds), and a second one lets it go on; both are in the file.
TEST_F(CliTest, CtrlZPausesTheRunAndASecondLetsItGoOn) {
  const std::string file = out("paused.h5");
  const std::string run_out = test::scratch_path(".out"), run_err = test::scratch_path(".err");
  const pid_t run = test::spawn(
      exe, {"run", test_protocols + "long-hold.json", "--speed", "20x", "--out", file}, run_out, run_err);
  const auto wait_for = [&](const std::string& text) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (test::read_text(run_out).find(text) == std::string::npos &&
           std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    return test::read_text(run_out).find(text) != std::string::npos;
  };
  EXPECT_TRUE(wait_for("stage 2/2"));
  ::kill(run, SIGTSTP);
  EXPECT_TRUE(wait_for("pause: operator pause: the press holds stage 2/2 hold"));
  ::kill(run, SIGTSTP);
  EXPECT_TRUE(wait_for("resume: operator resume: stage 2/2 hold goes on"));
  ::kill(run, SIGINT);
  EXPECT_EQ(test::wait_bounded(run, std::chrono::milliseconds(60000)), 130) << test::read_text(run_err);
  EXPECT_NE(test::read_text(run_err).find("pressrig: pause requested: the press holds the running stage"),
            std::string::npos)
      << test::read_text(run_err);
  ::unlink(run_out.c_str());
  ::unlink(run_err.c_str());
  const auto runfile = record::RunFile::open(file);
  std::vector<std::string> kinds;
  for (const auto& event : runfile.events()) kinds.push_back(event.kind);
  const auto pause = std::find(kinds.begin(), kinds.end(), "pause");
  ASSERT_NE(pause, kinds.end());
  EXPECT_NE(std::find(pause, kinds.end(), "resume"), kinds.end());
  EXPECT_EQ(runfile.attribute("end_status"), "aborted");
  // analyze says so before its figures: the press held the stage
  const auto analysed = run_process(exe, {"analyze", file});
  EXPECT_NE(analysed.out.find("stage 1 (hold) was paused by the operator at frame time "), std::string::npos)
      << analysed.out;
  EXPECT_NE(analysed.out.find(": the press held it, and its figures include that time"), std::string::npos)
      << analysed.out;
}

// A SIGTERM in the first tens of milliseconds of `pressrig dem` (a scheduler's timeout) killed the process
// while it created the run file, until the handlers came before the outputs: 14 of 50 such runs left an
// unreadable file where a readable one had been. Sent at 24 points over the first 70 ms, it leaves the old
// file as it was (a kill while the scene loads, before anything is touched, or an interrupt before the
// run), or a readable aborted one.
TEST_F(CliTest, DemInterruptedAsItStartsLeavesTheOldFileOrAReadableOne) {
  const std::string scene = out("gas.json");
  std::ofstream(scene) << R"({"name": "gas", "particles": {"source": "random_gas", "count": 500,
    "volume_fraction": 0.3, "radius": 1e-4, "speed": 1.0, "seed": 3}, "time_step_rayleigh": 0.1,
    "steps": 100000000, "record": {"thermo_every": 1000}})";
  const std::string file = out("gas.h5");
  ASSERT_EQ(test::run_to_end(exe, {"dem", scene, "--out", file, "--steps", "10"}).exit_code, 0);
  const std::string earlier = test::read_text(file);
  const std::string run_out = out("dem.out"), run_err = out("dem.err");
  for (int i = 0; i < 24; ++i) {
    std::ofstream(file, std::ios::binary | std::ios::trunc) << earlier;
    const pid_t run = test::spawn(exe, {"dem", scene, "--out", file, "--overwrite"}, run_out, run_err);
    std::this_thread::sleep_for(std::chrono::milliseconds(3 * i));
    ::kill(run, SIGTERM);
    const int code = test::wait_bounded(run, std::chrono::milliseconds(60000));
    if (test::read_text(file) == earlier) continue;  // untouched
    EXPECT_EQ(code, 130) << "SIGTERM at " << 3 * i << " ms: " << test::read_text(run_err);
    const auto inspected = test::run_to_end(exe, {"inspect", file});
    EXPECT_EQ(inspected.exit_code, 0) << "SIGTERM at " << 3 * i << " ms: " << inspected.err;
  }
}

TEST_F(CliTest, OverwritingAFileAnotherRunIsWritingIsRefusedAndLeavesItsSamples) {
  const std::string file = out("shared.h5");
  const std::string first_out = test::scratch_path(".out"), first_err = test::scratch_path(".err");
  const pid_t first = test::spawn(
      exe, {"run", test_protocols + "long-hold.json", "--speed", "20x", "--out", file}, first_out, first_err);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (test::read_text(first_out).find("stage 2/2") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const test::Finished second = test::run_to_end(
      exe, {"run", test_protocols + "long-hold.json", "--speed", "20x", "--out", file, "--overwrite"});
  ::kill(first, SIGINT);
  const int first_exit = test::wait_bounded(first, std::chrono::milliseconds(60000));
  EXPECT_EQ(second.exit_code, 5) << second.out << second.err;
  EXPECT_NE(second.err.find("another pressrig run is writing it"), std::string::npos) << second.err;
  EXPECT_EQ(first_exit, 130) << test::read_text(first_err);
  const auto runfile = record::RunFile::open(file);  // the first run's file, whole
  EXPECT_EQ(runfile.attribute("end_status"), "aborted");
  EXPECT_GT(runfile.samples().size(), 10u);
  EXPECT_EQ(runfile.samples().sequence.front(), 0u);
  ::unlink(first_out.c_str());
  ::unlink(first_err.c_str());
  // Once that run has ended, the file is anyone's to overwrite.
  EXPECT_EQ(test::run_to_end(exe, {"run", source_dir + "/protocols/smoke.json", "--out", file, "--overwrite"})
                .exit_code,
            0);
}

// A viewer (h5py, HDFView) holds HDF5's lock on last run's file. `run --overwrite` must refuse before it
// reaches for the press: until 2026-12-25 the frame was configured and armed for a run that then did not
// start. The press here is a port nobody listens on, so reaching for it would end the run with exit 4 first.
// `dem` refuses before it builds its grains.
TEST_F(CliTest, AFileAViewerHasOpenIsRefusedBeforeThePressOrTheGrainsAreReached) {
  const std::string file = out("viewed.h5");
  const std::string smoke = source_dir + "/protocols/smoke.json";
  ASSERT_EQ(run_process(exe, {"run", smoke, "--speed", "max", "--out", file}).exit_code, 0);
  const std::string before = test::read_text(file);
  const int viewer = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  ASSERT_GE(viewer, 0);
  ASSERT_EQ(::flock(viewer, LOCK_SH | LOCK_NB), 0);
  const auto run =
      run_process(exe, {"run", smoke, "--press", "tcp://127.0.0.1:9", "--out", file, "--overwrite"});
  EXPECT_EQ(run.exit_code, 5) << run.out << run.err;
  EXPECT_NE(run.err.find("run file '" + file + "': cannot create the file: another program has it open"),
            std::string::npos)
      << run.err;
  EXPECT_EQ(run.out.find("recording to"), std::string::npos) << run.out;
  // A scene whose two grains overlap by their whole radius, which building them would refuse with exit 2.
  std::string scene = test::read_text(source_dir + "/sim/dem/scenes/impact_glass_spheres.json");
  for (const std::string x : {"\"-10.01 mm\"", "\"10.01 mm\""}) {
    const auto at = scene.find(x);
    ASSERT_NE(at, std::string::npos) << x;
    scene.replace(at, x.size(), x[1] == '-' ? "\"-5 mm\"" : "\"5 mm\"");
  }
  std::ofstream(out("overlapping.json")) << scene;
  const auto dem = run_process(exe, {"dem", out("overlapping.json"), "--out", file, "--overwrite"});
  EXPECT_EQ(dem.exit_code, 5) << dem.out << dem.err;
  EXPECT_NE(dem.err.find("pressrig dem: cannot write " + file + ": another program has it open"),
            std::string::npos)
      << dem.err;
  EXPECT_EQ(test::read_text(file), before);
  ::close(viewer);
  EXPECT_EQ(run_process(exe, {"run", smoke, "--speed", "max", "--out", file, "--overwrite"}).exit_code, 0);
}

// A disk slower than the run (here every pwrite delayed 40 ms by strace's fault injection) holds the run's
// end while the queue drains, 34 s at 200 ms a write in the soak probe: the operator is told, where until
// 2026-12-25 the program sat silent after the run (or the Ctrl-C) ended. A run the disk keeps up with says
// nothing of it.
TEST_F(CliTest, ARunThatOutpacesItsDiskSaysItIsStillWriting) {
  const std::string strace = "/usr/bin/strace";
  ASSERT_TRUE(fs::exists(strace)) << strace << " is missing: .ci/install-deps installs it";
  ASSERT_EQ(run_process(strace, {"-qq", "-o", "/dev/null", "/bin/true"}).exit_code, 0)
      << "strace cannot trace here (ptrace refused): this test needs it to slow the disk";
  const std::string hold = test_protocols + "long-hold.json";
  const std::string file = out("slow-disk.h5");
  // LeakSanitizer cannot run under ptrace, and fails the sanitizer build's traced run at its exit: the
  // other runs of `run` have their leaks checked.
  const char* const sanitizer_options = std::getenv("ASAN_OPTIONS");
  const std::string without_leak_check =
      "ASAN_OPTIONS=" + std::string(sanitizer_options ? sanitizer_options : "") +
      (sanitizer_options && *sanitizer_options ? ":" : "") + "detect_leaks=0";
  const auto slow = run_process(strace, {"-f", "-qq", "--seccomp-bpf", "-e", "trace=pwrite64", "-e",
                                         "inject=pwrite64:delay_enter=40000", "-E", without_leak_check, "-o",
                                         "/dev/null", exe, "run", hold, "--speed", "max", "--out", file});
  EXPECT_EQ(slow.exit_code, 0) << slow.out << slow.err;
  EXPECT_NE(slow.err.find("pressrig run: the disk is behind the run: "), std::string::npos) << slow.err;
  EXPECT_NE(slow.err.find(" samples are not yet flushed to " + file), std::string::npos) << slow.err;
  const auto recorded = record::RunFile::open(file);
  EXPECT_EQ(recorded.attribute("end_status"), "completed");
  EXPECT_NE(slow.out.find(std::to_string(recorded.samples().size()) + " samples recorded"), std::string::npos)
      << slow.out;
  const auto fast = run_process(exe, {"run", hold, "--speed", "max", "--out", out("fast-disk.h5")});
  EXPECT_EQ(fast.exit_code, 0) << fast.err;
  EXPECT_EQ(fast.err.find("the disk is behind"), std::string::npos) << fast.err;
}

// A closed terminal (SIGHUP) and a service manager's stop (SIGTERM) end the run as Ctrl-C does: unloaded, the
// file finished. SIGHUP was the default kill: exit 129, the frame left loaded, the file still "running".
TEST_F(CliTest, HangupAndTerminateEndSafelyAsAnInterruptDoes) {
  for (const int signal : {SIGHUP, SIGTERM}) {
    const std::string file = out("signal-" + std::to_string(signal) + ".h5");
    const auto run =
        run_process(exe, {"run", test_protocols + "long-hold.json", "--speed", "20x", "--out", file}, signal,
                    "stage 2/2", std::chrono::milliseconds(300));
    EXPECT_EQ(run.exit_code, 130) << "signal " << signal << ": " << run.out << run.err;
    const auto runfile = record::RunFile::open(file);
    EXPECT_EQ(runfile.attribute("end_status"), "aborted") << "signal " << signal;
    ASSERT_GT(runfile.samples().size(), 10u) << "signal " << signal;
    EXPECT_LT(runfile.samples().load.back(), 10.0) << "signal " << signal;  // unloaded
  }
}

TEST_F(CliTest, KillNineLeavesAReadableFile) {
  const std::string file = out("killed.h5");
  const auto run =
      run_process(exe, {"run", test_protocols + "long-hold.json", "--speed", "20x", "--out", file}, SIGKILL,
                  "stage 2/2", std::chrono::milliseconds(2500));
  EXPECT_EQ(run.signal, SIGKILL);
  const auto runfile = record::RunFile::open(file);
  EXPECT_EQ(runfile.attribute("end_status"), "running");  // the writer never finished: an interrupted run
  const auto& samples = runfile.samples();
  // 2.5 s of host time at 20x is 50 s of protocol time; the recorder flushes every 0.25 s, so all but the
  // last few seconds of it are in the file.
  ASSERT_GT(samples.size(), 1000u);
  EXPECT_GT(samples.time.back(), 30.0);
  EXPECT_TRUE(std::is_sorted(samples.time.begin(), samples.time.end()));
  const auto inspect = run_process(exe, {"inspect", file});
  EXPECT_EQ(inspect.exit_code, 0);
  std::string said = inspect.out + inspect.err;
  std::transform(said.begin(), said.end(), said.begin(), [](unsigned char c) { return std::tolower(c); });
  EXPECT_NE(said.find("interrupted"), std::string::npos) << said;
}

// Runs pressrig with its files capped at `cap` bytes (RLIMIT_FSIZE, SIGXFSZ ignored, so that writes fail with
// EFBIG as on a full disk; or left at its default, as a shell's ulimit -f leaves it, for pressrig to ignore).
// Its wait status, or nothing when it ran on for a minute (it is killed then).
template <rlim_t cap, bool ignore_the_signal = true>
std::optional<int> run_onto_a_full_disk(const std::vector<std::string>& args, const std::string& out_path,
                                        const std::string& err_path) {
  const pid_t child = test::spawn(exe, args, out_path, err_path, [] {
    if (ignore_the_signal) ::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{cap, RLIM_INFINITY};
    ::setrlimit(RLIMIT_FSIZE, &limit);
  });
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (::waitpid(child, &status, WNOHANG) == 0)
    if (std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    } else {
      ::kill(child, SIGKILL);
      ::waitpid(child, &status, 0);
      return std::nullopt;
    }
  return status;
}

// A DEM scene that records every step for ever: it fills any file cap within a second.
const char* const endless_gas = R"({
  "name": "endless_gas",
  "particles": { "source": "random_gas", "count": 60, "volume_fraction": 0.3, "radius": "0.1 mm", "speed": 2.0 },
  "steps": 2000000000,
  "record": { "thermo_every": 1 }
})";

// A disk that fills up during `pressrig dem` (the child's file size capped with RLIMIT_FSIZE, SIGXFSZ ignored
// so that writes fail with EFBIG as on a full disk): exit 5 with the reason. HDF5's own shutdown at exit
// used to fault on the file whose close had failed (SIGSEGV in H5F__close_cb).
TEST_F(CliTest, DemOntoAFullDiskExitsFiveWithoutCrashing) {
  const std::string scene = out("endless.json");
  std::ofstream(scene) << endless_gas;
  const std::string file = out("full.h5");
  const std::string out_path = out("dem.out"), err_path = out("dem.err");
  const auto ended = run_onto_a_full_disk<1 << 20>({"dem", scene, "--out", file}, out_path, err_path);
  ASSERT_TRUE(ended) << "pressrig dem ran on for a minute onto a full disk";
  const int status = *ended;
  const std::string err = test::read_text(err_path);
  ASSERT_TRUE(WIFEXITED(status)) << "ended by signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0) << "\n"
                                 << err;
  EXPECT_EQ(WEXITSTATUS(status), 5) << err;
  EXPECT_NE(err.find("pressrig dem: cannot write " + file), std::string::npos) << err;
  EXPECT_LT(err.size(), 4000u) << "the reason, not HDF5's whole error stack";
}

// A re-run onto a finished run's file had replaced it silently: a scientist lost a 20 000-step run to a
// repeated command line. Refused as `run` refuses it, before the grains are built: the scene here has two
// grains overlapping by their whole radius, which building them refuses with exit 2.
TEST_F(CliTest, DemOntoAnExistingFileIsRefusedBeforeTheGrainsAreBuilt) {
  const std::string file = out("finished.h5");
  const std::string impact = source_dir + "/sim/dem/scenes/impact_glass_spheres.json";
  ASSERT_EQ(run_process(exe, {"dem", impact, "--out", file, "--steps", "10"}).exit_code, 0);
  const std::string before = test::read_text(file);
  std::string scene = test::read_text(impact);
  for (const std::string x : {"\"-10.01 mm\"", "\"10.01 mm\""}) {
    const auto at = scene.find(x);
    ASSERT_NE(at, std::string::npos) << x;
    scene.replace(at, x.size(), x[1] == '-' ? "\"-5 mm\"" : "\"5 mm\"");
  }
  std::ofstream(out("overlapping.json")) << scene;
  const std::string refusal = "pressrig dem: " + file + " exists (use --overwrite to replace it)\n";
  for (const std::string& again : {out("overlapping.json"), impact}) {
    const auto refused = run_process(exe, {"dem", again, "--out", file, "--steps", "10"});
    EXPECT_EQ(refused.exit_code, 5) << again << ": " << refused.out << refused.err;
    EXPECT_EQ(refused.err, refusal) << again;
    EXPECT_EQ(refused.out, "") << again;
    EXPECT_EQ(test::read_text(file), before) << again;
  }
  // what building these grains gives, the file still untouched (they are checked before it is created)
  const auto built = run_process(exe, {"dem", out("overlapping.json"), "--out", file, "--overwrite"});
  EXPECT_EQ(built.exit_code, 2) << built.out << built.err;
  EXPECT_EQ(test::read_text(file), before);
}

TEST_F(CliTest, DemOverwriteReplacesAnExistingFile) {
  const std::string file = out("replaced.h5");
  const std::string impact = source_dir + "/sim/dem/scenes/impact_glass_spheres.json";
  ASSERT_EQ(run_process(exe, {"dem", impact, "--out", file, "--steps", "10"}).exit_code, 0);
  const auto replaced = run_process(exe, {"dem", impact, "--out", file, "--steps", "20", "--overwrite"});
  EXPECT_EQ(replaced.exit_code, 0) << replaced.out << replaced.err;
  EXPECT_NE(replaced.out.find("wrote " + file), std::string::npos) << replaced.out;
  const auto inspected = run_process(exe, {"inspect", file, "--json"});
  ASSERT_EQ(inspected.exit_code, 0) << inspected.err;
  const auto report = nlohmann::json::parse(inspected.out);
  EXPECT_EQ(report.at("steps_done"), 20);
  EXPECT_EQ(report.at("end_status"), "completed");
}

// Under a shell's file-size limit (ulimit -f: SIGXFSZ at its default, which ends a process that writes past
// it) pressrig dem ends as on a full disk, exit 5 with the reason: it used to die by the signal with its file
// unfinished and nothing said.
TEST_F(CliTest, DemUnderAFileSizeLimitEndsAsOnAFullDisk) {
  const std::string scene = out("endless.json");
  std::ofstream(scene) << endless_gas;
  const std::string file = out("capped.h5");
  const std::string out_path = out("dem.out"), err_path = out("dem.err");
  const auto ended = run_onto_a_full_disk<1 << 20, false>({"dem", scene, "--out", file}, out_path, err_path);
  ASSERT_TRUE(ended) << "pressrig dem ran on for a minute past its file-size limit";
  const std::string err = test::read_text(err_path);
  ASSERT_TRUE(WIFEXITED(*ended)) << "ended by signal " << (WIFSIGNALED(*ended) ? WTERMSIG(*ended) : 0) << "\n"
                                 << err;
  EXPECT_EQ(WEXITSTATUS(*ended), 5) << err;
  EXPECT_NE(err.find("pressrig dem: cannot write " + file), std::string::npos) << err;
  // readable, or (when the failed write had HDF5 allocate past the cap) refused with the way to make it so
  const auto inspect = run_process(exe, {"inspect", file});
  if (inspect.exit_code != 0) {
    EXPECT_EQ(inspect.exit_code, 5) << inspect.out << inspect.err;
    EXPECT_NE(inspect.err.find("makes it readable"), std::string::npos) << inspect.err;
  }
}

// A press run whose file stops taking writes ends safely at once, rather than run on unrecorded to the end of
// its 10 min hold, says why in one line, and says how many samples the file holds, those of its last flush,
// rather than how many the engine kept.
TEST_F(CliTest, RunOntoAFullDiskEndsSafelyAndSaysHowManySamplesTheFileHolds) {
  const std::string file = out("full.h5");
  const std::string out_path = out("run.out"), err_path = out("run.err");
  const auto ended = run_onto_a_full_disk<2 << 20>(
      {"run", test_protocols + "long-hold.json", "--speed", "200x", "--quiet", "--out", file}, out_path,
      err_path);
  ASSERT_TRUE(ended) << "pressrig run ran on for a minute onto a full disk";
  const int status = *ended;
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 5) << test::read_text(err_path);
  const std::string said = test::read_text(out_path);
  unsigned long in_file = 0, kept = 0;
  const auto at = said.find("protocol time");
  ASSERT_NE(at, std::string::npos) << said;
  ASSERT_EQ(std::sscanf(said.c_str() + said.find(", ", at) + 2, "%lu of %lu samples in", &in_file, &kept), 2)
      << said;
  EXPECT_NE(said.find("(those of its last successful flush)"), std::string::npos) << said;
  EXPECT_GT(in_file, 0u) << said;
  EXPECT_LT(in_file, kept) << said;
  EXPECT_NE(said.find("failed: recording failed: "), std::string::npos) << said;
  EXPECT_NE(said.find("File too large (errno 27); ending safely"), std::string::npos) << said;
  // The whole run is 60 093 samples (100 Hz over its 600 s hold); the 2 MB cap is full after about 30 000,
  // and the run ends soon after, however late the failed flush is noticed on a loaded machine.
  EXPECT_LT(kept, 59'000u) << "ran on unrecorded: " << said;
  const std::string err = test::read_text(err_path);
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << "one line, not HDF5's error stack: " << err;
}

// A disk too full for a run file's layout, for `run` and `dem` (the cap is met by H5Fstart_swmr_write, which
// flushes it all): exit 5 with the reason, and no half-written file left at the path, which no reader could
// open and which a second try, without --overwrite, refused as existing (until 2026-12-25).
TEST_F(CliTest, ARunFileWhoseLayoutDoesNotFitIsNotLeftBehind) {
  const std::string file = out("no-room.h5");
  const std::string out_path = out("run.out"), err_path = out("run.err");
  for (const std::string command : {"run", "dem"}) {
    const std::vector<std::string> args =
        command == "run"
            ? std::vector<std::string>{"run", source_dir + "/protocols/smoke.json", "--quiet", "--out", file}
            : std::vector<std::string>{"dem", source_dir + "/sim/dem/scenes/compress_isotropic_1mpa.json",
                                       "--out", file};
    const auto ended = run_onto_a_full_disk<8192>(args, out_path, err_path);
    ASSERT_TRUE(ended) << command;
    ASSERT_TRUE(WIFEXITED(*ended)) << command;
    const std::string err = test::read_text(err_path);
    EXPECT_EQ(WEXITSTATUS(*ended), 5) << err;
    EXPECT_NE(err.find(file + (command == "run" ? "'" : "") + ": H5Fstart_swmr_write failed: File too large"),
              std::string::npos)
        << err;
    EXPECT_EQ(err.find("o_flags"), std::string::npos)
        << "the system's reason, not HDF5's stack of it: " << err;
    EXPECT_FALSE(fs::exists(file)) << command;
  }
}

// Output paths that cannot name a new file are refused before anything runs, saying why: until 2026-12-25
// "-" made a file named "-", a link to nothing read as existing (and with --overwrite as "No such file or
// directory"), and "newdir/" as "Is a directory".
TEST_F(CliTest, OutputPathsThatCannotNameANewFileAreRefusedSayingWhy) {
  fs::create_symlink(dir / "nowhere.h5", dir / "dangling.h5");
  const bool dash_before = fs::exists("-");  // in the working directory, which the children share
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"-", "- is not a file name: the file is HDF5 and cannot go to standard output; name a FILE.h5"},
      {out("newdir/"), out("newdir/") + " ends in /, which names a directory; name a FILE.h5"},
      {out("nodir/x.h5"), out("nodir/x.h5") + " is in " + out("nodir") + ", a directory that does not exist"},
      {out("dangling.h5"),
       out("dangling.h5") + " is a symbolic link to " + out("nowhere.h5") + ", which does not exist"}};
  const std::string scene = source_dir + "/sim/dem/scenes/compress_isotropic_1mpa.json";
  for (const auto& [path, said] : cases)
    for (const auto& args :
         {std::vector<std::string>{"run", source_dir + "/protocols/smoke.json", "--out", path, "--overwrite"},
          std::vector<std::string>{"dem", scene, "--out", path},
          std::vector<std::string>{"dem", scene, "--out", out("ok.h5"), "--state-out", path}}) {
      const auto result = run_process(exe, args);
      EXPECT_EQ(result.exit_code, path == "-" ? 64 : 5) << args[0] << " " << path << ": " << result.err;
      // a state is not a run file: --state-out asks for a STATE.h5
      std::string expected = said;
      if (args.size() > 4 && args[4] == "--state-out" && expected.ends_with("FILE.h5"))
        expected.replace(expected.size() - 7, 7, "STATE.h5");
      EXPECT_NE(result.err.find(expected), std::string::npos) << result.err;
    }
  EXPECT_FALSE(!dash_before && fs::exists("-")) << "a file named - was made";
  EXPECT_FALSE(fs::exists(dir / "nowhere.h5"));
  EXPECT_FALSE(fs::exists(out("ok.h5")));
}

// `--out` naming one of the run's inputs would replace it with the run file (the particle file is not kept in
// it): refused as a bad flag, the inputs left as they were.
TEST_F(CliTest, DemAndRunRefuseAnOutputThatIsOneOfTheirInputs) {
  const std::string grains = out("pair.xyzr"), scene = out("pair.json");
  const std::string grains_text = "0 0 0 0.0001\n0.00025 0 0 0.0001\n";
  std::ofstream(grains) << grains_text;
  const std::string scene_text =
      R"({ "name": "pair", "particles": { "source": "xyzr", "path": "pair.xyzr" }, "steps": 10 })";
  std::ofstream(scene) << scene_text;
  for (const auto& [target, named] :
       {std::pair{grains, "the scene's particle file"}, {scene, "the scene file"}}) {
    const auto result = run_process(exe, {"dem", scene, "--out", target});
    EXPECT_EQ(result.exit_code, 64) << result.err;
    EXPECT_NE(result.err.find("--out " + target + " is " + named), std::string::npos) << result.err;
  }
  EXPECT_EQ(test::read_text(grains), grains_text);
  EXPECT_EQ(test::read_text(scene), scene_text);
  const auto fine = run_process(exe, {"dem", scene, "--out", out("pair.h5")});
  EXPECT_EQ(fine.exit_code, 0) << fine.err;

  const std::string protocol = out("smoke.json");
  fs::copy_file(source_dir + "/protocols/smoke.json", protocol);
  const auto onto_protocol = run_process(exe, {"run", protocol, "--out", protocol, "--overwrite"});
  EXPECT_EQ(onto_protocol.exit_code, 64) << onto_protocol.err;
  EXPECT_NE(onto_protocol.err.find("is the protocol file"), std::string::npos) << onto_protocol.err;
  EXPECT_EQ(test::read_text(protocol), test::read_text(source_dir + "/protocols/smoke.json"));
  const std::string child = out("child.json");
  std::ofstream(child) << R"({"format": "pressrig-protocol/1", "extends": "smoke.json", "name": "child"})";
  const auto onto_base = run_process(exe, {"run", child, "--out", protocol, "--overwrite"});
  EXPECT_EQ(onto_base.exit_code, 64) << onto_base.err;
  EXPECT_NE(onto_base.err.find("is a file the protocol extends"), std::string::npos) << onto_base.err;
  EXPECT_EQ(test::read_text(protocol), test::read_text(source_dir + "/protocols/smoke.json"));
}

}  // namespace
}  // namespace pressrig
