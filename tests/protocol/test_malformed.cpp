#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <sstream>
#include <string>

#include "cli/commands.hpp"
#include "cli/exit_codes.hpp"

namespace {

// Each file under malformed/ with the one diagnostic it must produce: where (line, column, JSON pointer) and
// a fragment of what it says. Positions were worked out from the files' text, not from pressrig's output.
struct MalformedCase {
  const char* file;
  int line;
  int column;
  const char* pointer;
  const char* fragment;
};

const MalformedCase malformed_cases[] = {
    {"syntax-trailing-comma", 15, 3, "", "JSON syntax error"},
    {"syntax-missing-colon", 3, 10, "", "JSON syntax error"},
    {"syntax-unterminated-string", 3, 16, "", "JSON syntax error"},
    {"syntax-bare-word", 13, 36, "", "JSON syntax error"},
    {"number-overflow", 13, 36, "", "JSON value out of range: number overflow parsing '1e400'"},
    {"nested-too-deep", 4, 77, "", "JSON nested deeper than 64 levels"},
    {"missing-format", 1, 1, "", "missing required key \"format\""},
    {"wrong-format-version", 2, 13, "/format", "unsupported format"},
    {"unknown-top-level-key", 8, 13, "/stagse", "unknown key \"stagse\""},
    {"unknown-stage-key", 9, 74, "/stages/0/ratee", "unknown key \"ratee\""},
    {"unknown-stage-kind", 11, 32, "/stages/1/kind", "unknown stage kind \"pause\""},
    {"unknown-control", 11, 51, "/stages/1/control", "unknown control \"force\""},
    {"missing-control", 11, 5, "/stages/1", "missing required key \"control\""},
    {"rate-wrong-dimension", 14, 81, "/stages/3/rate", "expected a strain rate (1/s), got \"9.8e-3 mm\""},
    {"unknown-unit", 9, 73, "/stages/0/rate", "unknown unit \"furlong\""},
    {"number-without-unit", 9, 73, "/stages/0/rate", "with a unit"},
    {"missing-number", 11, 73, "/stages/1/duration", "expected a number first"},
    {"not-finite", 12, 73, "/stages/2/mean", "expected a number first"},
    {"trailing-garbage", 11, 73, "/stages/1/duration", "unexpected ' '"},
    {"hold-without-end", 11, 5, "/stages/1", "a hold needs an end"},
    {"ramp-without-end", 9, 5, "/stages/0", "a ramp without \"to\" needs an end"},
    {"step-to-and-by", 14, 5, "/stages/3", "either \"to\" or \"by\", not both"},
    {"step-without-target", 14, 5, "/stages/3", "a step needs \"to\""},
    {"condition-unknown-channel", 10, 15, "/stages/0/until", "unknown channel \"force\""},
    {"condition-bad-comparison", 10, 15, "/stages/0/until", "expected the comparison >= or <="},
    {"condition-wrong-dimension", 10, 15, "/stages/0/until", "expected a stress (Pa), got a length (m)"},
    {"cycle-above-max-load", 12, 95, "/stages/2/amplitude", "stage \"oscillate\": the cycle's peak 12 MPa"},
    {"rate-above-max-rate", 14, 81, "/stages/3/rate",
     "stage \"jump\": rate 0.1 1/s needs 457.2 mm/min, above the limit max rate 60 mm/min"},
    {"position-beyond-stroke", 9, 93, "/stages/0/to",
     "stage \"approach\": target 25 mm is beyond the limit max stroke 20 mm"},
    {"condition-above-max-load", 10, 15, "/stages/0/until",
     "stage \"approach\" waits for 400 kN, above the limit max load"},
    {"tensile-load-target", 15, 63, "/stages/4/to", "a compression press cannot pull"},
    {"unknown-parameter", 10, 15, "/stages/0/until", "unknown parameter $confinig (known: $confining)"},
    {"parameter-wrong-dimension", 12, 73, "/stages/2/mean",
     "got \"1 mm\", which is a length (m) (from $confining"},
    {"sweep-missing-values", 11, 5, "/stages/1", "missing required key \"values\""},
    {"sweep-empty-values", 11, 51, "/stages/1/values", "expected a non-empty array"},
    {"sweep-shadows-parameter", 11, 32, "/stages/1/for", "would hide the parameter"},
    {"sweep-bad-value", 11, 163, "/stages/1/stages/0/until", "expected a stress (Pa), got a length (m)"},
    {"duplicate-key", 11, 93, "/stages/1/duration", "duplicate key"},
    {"negative-duration", 11, 73, "/stages/1/duration", "the duration must be positive"},
    {"count-not-whole", 13, 36, "/stages/2/count", "expected a positive whole number"},
    {"missing-sample", 1, 1, "", "missing required key \"sample\""},
    {"negative-cup-diameter", 5, 30, "/sample/cup_diameter", "the cup diameter must be positive"},
    {"volume-fraction-above-one", 5, 70, "/sample/mass", "volume fraction at the fill height would be"},
    {"extends-missing-file", 3, 29, "/extends", "cannot read"},
    {"acquisition-rate-and-log", 13, 55, "/stages/2/acquisition", "either \"rate\""},
    {"empty-stages", 8, 13, "/stages", "expected at least one stage"},
    {"duplicate-stage-name", 11, 14, "/stages/1/name", "duplicate stage name \"approach\""},
    {"stage-not-object", 11, 5, "/stages/1", "expected an object"},
    {"limits-missing-stroke", 7, 13, "/limits", "missing required key \"max_stroke\""},
    {"missing-kind", 11, 5, "/stages/1", "missing required key \"kind\""},
    {"cycle-missing-frequency", 12, 5, "/stages/2", "missing required key \"frequency\""},
    {"extends-cycle", 3, 29, "/extends", "already in the extends chain"},
    // a load ramp that only its duration ends, from a load the plan knows, ran into tension until 2026-12-25
    {"ramp-duration-into-tension", 12, 91, "/stages/2/duration",
     "the setpoint at the end of the ramp -973.2 N is a tensile load"},
    // the first stage starts at position 0, which the stroke limits measure from: this ramp ran 10 s into the
    // run before the supervisor tripped it, until 2026-12-25
    {"ramp-duration-beyond-stroke", 8, 95, "/stages/0/duration",
     "the setpoint at the end of the ramp -20 mm is beyond the limit max stroke 10 mm"},
    {"condition-tensile-load", 15, 91, "/stages/4/until", "waits for -1 kN, a tensile load"},
    // a name of spaces was taken until 2026-12-25: a stage that reads as nameless in every message
    {"stage-name-blank", 8, 14, "/stages/0/name", "a stage name must be non-blank"},
    {"protocol-name-blank", 3, 11, "/name", "expected a non-blank string, got \"  \""},
    // a misspelt override left the base's step strain in force without a word until 2026-12-25
    {"extends-misspelt-parameter", 4, 59, "/parameters/step_strian",
     "parameter \"step_strian\" is not used: nothing in the protocol refers to $step_strian"},
    {"override-bad-type", 13, 36, "/stages/2/count", "expected a positive whole number, got \"1 MPa\""},
    {"log-sampling-bad-first", 13, 73, "/stages/2/acquisition/log/first",
     "expected the first sample time (s)"},
};

void PrintTo(const MalformedCase& c, std::ostream* os) {
  *os << c.file;
}

std::string path_of(const MalformedCase& c) {
  return std::string(PRESSRIG_MALFORMED_DIR) + "/" + c.file + ".json";
}

class MalformedProtocol : public testing::TestWithParam<MalformedCase> {};

TEST_P(MalformedProtocol, IsRejectedWithItsLocatedMessage) {
  const auto& c = GetParam();
  std::ostringstream out, err;
  const int code = pressrig::cli::validate_command({path_of(c)}, out, err);
  EXPECT_EQ(code, pressrig::cli::exit_invalid_input) << err.str();
  std::string place = path_of(c) + ":" + std::to_string(c.line) + ":" + std::to_string(c.column) + ": ";
  if (*c.pointer != '\0') place += std::string(c.pointer) + ": ";
  bool found = false;
  std::istringstream lines(err.str());
  for (std::string line; std::getline(lines, line);) {
    found = found || (line.starts_with(place) && line.find(c.fragment) != std::string::npos);
  }
  EXPECT_TRUE(found) << "expected a line starting \"" << place << "\" containing \"" << c.fragment
                     << "\"; got:\n"
                     << err.str();
  EXPECT_EQ(out.str().find("valid\n"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Files, MalformedProtocol, testing::ValuesIn(malformed_cases),
                         [](const testing::TestParamInfo<MalformedCase>& info) {
                           std::string name = info.param.file;
                           for (char& ch : name) ch = (ch == '-') ? '_' : ch;
                           return name;
                         });

TEST(MalformedDirectory, EveryFileHasAnExpectation) {
  std::set<std::string> listed;
  for (const auto& c : malformed_cases) listed.insert(std::string(c.file) + ".json");
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(PRESSRIG_MALFORMED_DIR)) {
    ++files;
    EXPECT_TRUE(listed.contains(entry.path().filename().string())) << entry.path() << " has no expectation";
  }
  EXPECT_EQ(files, listed.size());
  EXPECT_GE(files, 30u);
}

}  // namespace
