#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "cli/commands.hpp"
#include "cli/exit_codes.hpp"
#include "protocol/json_text.hpp"

namespace {

using pressrig::cli::validate_command;
namespace cli = pressrig::cli;

std::string shipped(const std::string& name) {
  return std::string(PRESSRIG_SOURCE_DIR) + "/protocols/" + name;
}

struct Result {
  int code;
  std::string out;
  std::string err;
};

Result run(const cli::Args& args) {
  std::ostringstream out, err;
  const int code = validate_command(args, out, err);
  return {code, out.str(), err.str()};
}

// Writes `text` as a protocol file in the temp directory and returns its path (the caller removes it).
std::string scratch_protocol(const std::string& name, const std::string& text) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("pressrig_validate_" + name + "_" + std::to_string(::getpid()) + ".json"))
                               .string();
  std::ofstream(path) << text;
  return path;
}

// A protocol that ramps to 1 MPa and then runs `stage` (a JSON object).
std::string approach_then(const std::string& stage) {
  return R"({
  "format": "pressrig-protocol/1", "name": "scratch",
  "sample": {"cup_diameter": "5.08 cm", "height": "7.62 cm", "mass": "0.232 kg",
             "material": {"name": "glass", "density": "2500 kg/m3"}},
  "limits": {"max_load": "300 kN", "max_stress": "10 MPa", "max_stroke": "20 mm", "max_rate": "60 mm/min"},
  "stages": [
    {"name": "approach", "kind": "ramp", "control": "position", "rate": "0.1 mm/min", "until": "stress >= 1 MPa"},
    )" + stage +
         R"(
  ]
})";
}

TEST(ValidateCommand, PrintsTheDryRunSummary) {
  const auto r = run({shipped("relaxation-fast.json")});
  EXPECT_EQ(r.code, cli::exit_ok) << r.err;
  EXPECT_NE(r.out.find("  4  step  step strain  by 0.00176, at 0.0098 1/s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("log-spaced sampling"), std::string::npos);
  EXPECT_NE(r.out.find("duration  1:46:40"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("peak      load 16.21 kN (stress 8 MPa) of limit 32.43 kN (16 MPa)"),
            std::string::npos)
      << r.out;
}

// A position ramp's load is the specimen's: the summary had said "peak load 0 N (stress 0 MPa)".
TEST(ValidateCommand, APlanThatCommandsNoLoadSaysSoRatherThanAPeakOfZero) {
  const auto r = run({std::string(PRESSRIG_SOURCE_DIR) + "/tests/cli/protocols/limit-trip.json"});
  EXPECT_EQ(r.code, cli::exit_ok) << r.err;
  EXPECT_NE(r.out.find("peak      no load commanded (the specimen decides it) within the limit 3 kN"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("peak      load 0 N"), std::string::npos) << r.out;
}

TEST(ValidateCommand, AHoldOfAstronomicalLengthIsShownInHours) {
  // 1e300 s is beyond llround and the h:mm:ss columns, which printed -2562047788015215:-30:-8
  const std::string path = scratch_protocol(
      "long_hold",
      approach_then(R"({"name": "settle", "kind": "hold", "control": "stress", "duration": "1e300 s"})"));
  const auto r = run({path});
  std::filesystem::remove(path);
  EXPECT_EQ(r.code, cli::exit_ok) << r.err;
  EXPECT_NE(r.out.find("for 2.78e+296 h"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find(":-"), std::string::npos) << r.out;
}

TEST(ValidateCommand, ASlowSamplingRateIsShownAsAPeriodAndItsStream) {
  const std::string path = scratch_protocol(
      "creep", approach_then(R"({"name": "creep", "kind": "hold", "control": "stress", "duration": "1 h",
                                 "acquisition": {"rate": "2 1/min"}})"));
  const auto r = run({path});
  std::filesystem::remove(path);
  EXPECT_EQ(r.code, cli::exit_ok) << r.err;
  EXPECT_NE(r.out.find("sampling 0.03333 Hz (every 30 s), streamed at 10 Hz"), std::string::npos) << r.out;
}

// A hold that only its `until` ends: at --speed max on the embedded press one ran 33 h of frame time into
// a 713 MB file in 20 s. Valid, with a warning; with a duration as its bound, no warning.
TEST(ValidateCommand, AHoldThatOnlyItsUntilEndsIsWarnedOf) {
  const std::string path = scratch_protocol(
      "open_hold",
      approach_then(R"({"name": "wait", "kind": "hold", "control": "stress", "until": "position >= 5 mm"})"));
  const auto r = run({path});
  EXPECT_EQ(r.code, cli::exit_ok) << r.err;
  EXPECT_NE(r.out.find("warning   stage 1 (wait) holds until its `until` is met, with no duration"),
            std::string::npos)
      << r.out;
  const auto json = run({path, "--json"});
  std::filesystem::remove(path);
  EXPECT_NE(json.out.find("\"open_ended_stages\""), std::string::npos) << json.out;
  EXPECT_NE(json.out.find("\"index\": 1"), std::string::npos) << json.out;

  const std::string bounded = scratch_protocol(
      "bounded_hold",
      approach_then(R"({"name": "wait", "kind": "hold", "control": "stress", "duration": "1 h",
                                        "until": "position >= 5 mm"})"));
  const auto b = run({bounded});
  std::filesystem::remove(bounded);
  EXPECT_EQ(b.out.find("warning"), std::string::npos) << b.out;
}

// The ladder's cycles at 100 Hz, sampled at its 20 Hz: each "cycle average" would be a fifth of a sample.
TEST(ValidateCommand, CyclesSampledTooSparselyToAverageAreWarnedOf) {
  const auto r = run({shipped("compaction-ladder.json"), "--set", "frequency=100 Hz"});
  EXPECT_EQ(r.code, cli::exit_ok) << r.err;
  EXPECT_NE(
      r.out.find("warning   stage 1 (ladder[0]/oscillate) cycles at 100 Hz but is sampled at 20 Hz, 0.2 "
                 "samples per cycle: its cycle averages would alias the oscillation (sample it at 400 Hz "
                 "or more)"),
      std::string::npos)
      << r.out;
  const auto json = run({shipped("compaction-ladder.json"), "--set", "frequency=100 Hz", "--json"});
  EXPECT_NE(json.out.find("\"sparsely_sampled_stages\": [\n    {\n      \"index\": 1"), std::string::npos)
      << json.out;
  EXPECT_EQ(run({shipped("compaction-ladder.json"), "--set", "frequency=5 Hz"}).out.find("warning"),
            std::string::npos)
      << "4 samples per cycle are enough";
}

// 15 Hz validated with no word, and the run on the embedded press then stopped before it started: its 1 kHz
// servo clock streams only at 1000/n Hz.
TEST(ValidateCommand, AStreamRateOffTheMillisecondGridIsWarnedOf) {
  const std::string path = scratch_protocol(
      "fifteen_hz", approach_then(R"({"name": "wait", "kind": "hold", "control": "stress", "duration": "10 s",
                                     "acquisition": {"rate": "15 Hz"}})"));
  const auto r = run({path});
  const auto json = run({path, "--json"});
  std::filesystem::remove(path);
  EXPECT_EQ(r.code, cli::exit_ok) << r.err;
  EXPECT_NE(r.out.find("warning   stage 1 (wait) is streamed at 15 Hz, whose period is no whole number of "
                       "milliseconds: a frame on a 1 kHz servo clock"),
            std::string::npos)
      << r.out;
  EXPECT_NE(json.out.find("\"off_millisecond_grid_stages\": [\n    {\n      \"index\": 1"), std::string::npos)
      << json.out;
  const std::string on_grid = scratch_protocol(
      "forty_hz", approach_then(R"({"name": "wait", "kind": "hold", "control": "stress", "duration": "10 s",
                                   "acquisition": {"rate": "40 Hz"}})"));
  const auto forty = run({on_grid});
  std::filesystem::remove(on_grid);
  EXPECT_EQ(forty.out.find("warning"), std::string::npos) << forty.out;
}

TEST(ValidateCommand, SetOverridesAParameter) {
  const auto r = run({shipped("relaxation-fast.json"), "--set", "confining=1 MPa"});
  EXPECT_EQ(r.code, cli::exit_ok) << r.err;
  EXPECT_NE(r.out.find("to 1 MPa (2.027 kN)"), std::string::npos) << r.out;
  const auto joined = run({"--set=confining=0.1 MPa", shipped("relaxation-fast.json")});
  EXPECT_EQ(joined.code, cli::exit_ok) << joined.err;
  EXPECT_NE(joined.out.find("to 0.1 MPa (202.7 N)"), std::string::npos) << joined.out;
}

TEST(ValidateCommand, UnknownParameterIsInvalidInput) {
  const auto r = run({shipped("relaxation-fast.json"), "--set", "confinement=1 MPa"});
  EXPECT_EQ(r.code, cli::exit_invalid_input);
  EXPECT_NE(r.err.find("--set confinement: no such parameter"), std::string::npos) << r.err;
}

TEST(ValidateCommand, HugeWrongValuesAreQuotedShortInTheirMessages) {
  // a 20 kB value was repeated whole in its diagnostic: a string where a count belongs, and a number of
  // 20 000 digits, beyond a double
  const std::string protocol = approach_then(
      R"({"name": "oscillate", "kind": "cycle", "control": "stress", "mean": "1 MPa", "amplitude": "0.5 MPa",
          "frequency": "1 Hz", "count": COUNT})");
  for (const std::string& count : {"[\"" + std::string(20000, 'x') + "\"]", std::string(20000, '7')}) {
    std::string text = protocol;
    text.replace(text.find("COUNT"), 5, count);
    const std::string path = scratch_protocol("huge_value", text);
    const auto r = run({path});
    std::filesystem::remove(path);
    EXPECT_EQ(r.code, cli::exit_invalid_input) << r.err.substr(0, 300);
    EXPECT_NE(r.err.find("..."), std::string::npos) << r.err.substr(0, 300);
    EXPECT_LT(r.err.size(), 1000u) << r.err.substr(0, 300);
  }
}

TEST(ValidateCommand, BadFlagsAreUsageErrors) {
  EXPECT_EQ(run({}).code, cli::exit_usage);
  EXPECT_EQ(run({"--frobnicate", shipped("smoke.json")}).code, cli::exit_usage);
  EXPECT_EQ(run({shipped("smoke.json"), "--set"}).code, cli::exit_usage);
  EXPECT_EQ(run({shipped("smoke.json"), "--set", "novalue"}).code, cli::exit_usage);
  EXPECT_EQ(run({shipped("smoke.json"), shipped("smoke.json")}).code, cli::exit_usage);
  const auto r = run({"--bogus"});
  EXPECT_NE(r.err.find("unknown option \"--bogus\""), std::string::npos);
  EXPECT_NE(r.err.find("usage: pressrig validate"), std::string::npos);
}

TEST(ValidateCommand, HelpPrintsUsage) {
  const auto r = run({"--help"});
  EXPECT_EQ(r.code, cli::exit_ok);
  EXPECT_NE(r.out.find("usage: pressrig validate FILE"), std::string::npos);
}

TEST(ValidateCommand, UnreadableFileIsAnIoError) {
  const auto r = run({"/nonexistent/dir/protocol.json"});
  EXPECT_EQ(r.code, cli::exit_io_error);
  EXPECT_NE(r.err.find("cannot read protocol file"), std::string::npos);
}

// With --json a script reads a result on stdout for every file, an unreadable one too (until 2026-12-25 it
// got none, and its parse failed on the empty text).
TEST(ValidateCommand, AnUnreadableFileHasAJsonResultToo) {
  const auto r = run({"/nonexistent/dir/protocol.json", "--json"});
  EXPECT_EQ(r.code, cli::exit_io_error);
  const auto report = nlohmann::json::parse(r.out);
  EXPECT_FALSE(report.at("valid").get<bool>());
  EXPECT_TRUE(report.at("unreadable").get<bool>());
  EXPECT_NE(report.at("error").get<std::string>().find("cannot read protocol file"), std::string::npos)
      << r.out;
}

TEST(ValidateCommand, ADeviceThatNeverEndsIsRefusedNotReadForever) {
  const auto r = run({"/dev/zero"});
  EXPECT_EQ(r.code, cli::exit_io_error);
  EXPECT_NE(r.err.find("cannot read protocol file \"/dev/zero\": more than 16 MiB"), std::string::npos)
      << r.err;
}

TEST(ValidateCommand, JsonOutputForValidAndInvalidFiles) {
  const auto valid = run({shipped("smoke.json"), "--json"});
  EXPECT_EQ(valid.code, cli::exit_ok);
  const auto report = nlohmann::json::parse(valid.out);
  EXPECT_TRUE(report.at("valid").get<bool>());
  EXPECT_EQ(report.at("stages").size(), 7u);
  EXPECT_EQ(report.at("sha256").get<std::string>().size(), 64u);

  const auto invalid = run(
      {std::string(PRESSRIG_SOURCE_DIR) + "/tests/protocol/malformed/rate-wrong-dimension.json", "--json"});
  EXPECT_EQ(invalid.code, cli::exit_invalid_input);
  const auto problems = nlohmann::json::parse(invalid.out);
  EXPECT_FALSE(problems.at("valid").get<bool>());
  ASSERT_EQ(problems.at("diagnostics").size(), 1u);
  EXPECT_EQ(problems.at("diagnostics")[0].at("pointer"), "/stages/3/rate");
}

// A damaged file's bytes reached the syntax error's message raw: `--json` then failed in nlohmann's dump()
// ("invalid UTF-8 byte", an internal error), and an escape sequence reached the terminal.
TEST(ValidateCommand, ADamagedByteIsShownEscapedInTheSyntaxError) {
  std::string text =
      approach_then(R"({"name": "settle", "kind": "hold", "control": "stress", "duration": "1 s"})");
  text.replace(text.find("\"scratch\""), 9, "\"scr\xFF\x1B[31mtch\"");
  const std::string path = scratch_protocol("damaged_byte", text);
  const auto as_json = run({path, "--json"});
  const auto as_text = run({path});
  std::filesystem::remove(path);
  EXPECT_EQ(as_json.code, cli::exit_invalid_input) << as_json.err;
  const auto report = nlohmann::json::parse(as_json.out);
  ASSERT_EQ(report.at("diagnostics").size(), 1u);
  const auto message = report.at("diagnostics")[0].at("message").get<std::string>();
  EXPECT_NE(message.find("JSON syntax error"), std::string::npos) << message;
  EXPECT_NE(message.find("\\xFF"), std::string::npos) << message;
  EXPECT_EQ(as_text.code, cli::exit_invalid_input);
  EXPECT_EQ(as_text.err.find('\xFF'), std::string::npos) << as_text.err;
  EXPECT_EQ(as_text.err.find('\x1B'), std::string::npos) << as_text.err;
}

// A non-ASCII character after a unit's exponent made the message invalid UTF-8, and `--json` an internal
// error (exit 1); so did a --set value that is not UTF-8, quoted in its message.
TEST(ValidateCommand, NonAsciiInAValueGivesAJsonReport) {
  std::string text = approach_then(R"({"name": "settle", "kind": "hold", "control": "stress",
                                       "duration": "1 s2\u20ac", "until": "load >= $at"})");
  text.replace(text.find("\"scratch\","), 10, R"("scratch", "parameters": {"at": "1 kN"},)");
  const std::string path = scratch_protocol("non_ascii_unit", text);
  const auto r = run({path, "--json", "--set", "at=2 k\xFFN"});
  std::filesystem::remove(path);
  EXPECT_EQ(r.code, cli::exit_invalid_input) << r.err;
  const auto report = nlohmann::json::parse(r.out);
  ASSERT_EQ(report.at("diagnostics").size(), 2u) << r.out;
  const std::string messages = report.at("diagnostics")[0].at("message").get<std::string>() + "\n" +
                               report.at("diagnostics")[1].at("message").get<std::string>();
  EXPECT_NE(messages.find("unexpected '\xE2\x82\xAC' (U+20AC)"), std::string::npos) << messages;
  EXPECT_NE(messages.find("\"2 k\xEF\xBF\xBDN\""), std::string::npos) << messages;  // U+FFFD for the byte
}

// A run file named where the protocol belongs had been "JSON nested deeper than 64 levels" at some line.
TEST(ValidateCommand, AnHdf5FileIsSaidToBeOne) {
  const std::string path = scratch_protocol("hdf5", std::string("\x89HDF\r\n\x1a\n\0\0\0\0[[[[[[", 18));
  const auto r = run({path});
  std::filesystem::remove(path);
  EXPECT_EQ(r.code, cli::exit_invalid_input);
  EXPECT_NE(r.err.find(path + ":1:1: an HDF5 file, not JSON text"), std::string::npos) << r.err;
}

TEST(Displayable, KeepsValidCharactersAndEscapesEveryOtherByte) {
  using pressrig::protocol::displayable;
  EXPECT_EQ(displayable("355 \xC2\xB5m, 20 \xE2\x84\x83, \xF0\x9F\x94\xA9"),
            "355 \xC2\xB5m, 20 \xE2\x84\x83, \xF0\x9F\x94\xA9");  // µ, a 3-byte and a 4-byte character
  EXPECT_EQ(displayable("a\xFF"
                        "b"),
            "a\\xFFb");                                                // never in UTF-8
  EXPECT_EQ(displayable("\xC0\xAF"), "\\xC0\\xAF");                    // an overlong '/'
  EXPECT_EQ(displayable("\xED\xA0\x80"), "\\xED\\xA0\\x80");           // a surrogate
  EXPECT_EQ(displayable("\xF4\x90\x80\x80"), "\\xF4\\x90\\x80\\x80");  // above U+10FFFF
  EXPECT_EQ(displayable("end \xE2\x82"), "end \\xE2\\x82");            // cut short
  EXPECT_EQ(displayable("\x1B[31m\x7F"), "\\x1B[31m\\x7F");            // C0 and DEL
  EXPECT_EQ(displayable("\xC2\x9B"
                        "1m"),
            "\\xC2\\x9B1m");  // C1 CSI, both bytes
  EXPECT_EQ(displayable(std::string("a\0b", 3)), "a\\x00b");
}

}  // namespace
