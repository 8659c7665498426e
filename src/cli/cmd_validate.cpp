// `pressrig validate FILE [--set NAME=VALUE]... [--json]`: loads a protocol, reports every problem or prints
// the dry-run summary. Runs on the main thread; never throws (contract of src/cli/commands.hpp).
#include <nlohmann/json.hpp>
#include <ostream>

#include "cli/commands.hpp"
#include "cli/exit_codes.hpp"
#include "protocol/json_text.hpp"
#include "protocol/load_protocol.hpp"
#include "protocol/plan_summary.hpp"

namespace pressrig::cli {

namespace {

constexpr const char* usage =
    "usage: pressrig validate FILE [--set NAME=VALUE]... [--json]\n"
    "\n"
    "Checks a protocol file and prints a dry-run summary of its stage plan.\n"
    "  --set NAME=VALUE  override a protocol parameter, e.g. --set confining=\"1 MPa\" (repeatable)\n"
    "  --json            print the result as JSON on stdout\n"
    "  --help            print this help\n"
    "exit codes: 0 valid, 2 invalid protocol, 5 unreadable file, 64 bad arguments; 1 is an internal error\n"
    "            (a bug: please report it)\n";

struct ValidateArgs {
  std::string path;
  protocol::LoadOptions options;
  bool json = false;
  bool help = false;
};

// Returns an error message, or "" when the arguments are fine.
std::string parse_args(const Args& args, ValidateArgs& parsed) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--help" || arg == "-h") {
      parsed.help = true;
    } else if (arg == "--json") {
      parsed.json = true;
    } else if (arg == "--set" || arg.starts_with("--set=")) {
      std::string assignment;
      if (arg == "--set") {
        if (i + 1 >= args.size()) return "--set needs NAME=VALUE";
        assignment = args[++i];
      } else {
        assignment = arg.substr(6);
      }
      const auto equals = assignment.find('=');
      if (equals == std::string::npos || equals == 0) return "--set needs NAME=VALUE, got \"" + assignment + "\"";
      parsed.options.parameters[assignment.substr(0, equals)] = assignment.substr(equals + 1);
    } else if (arg.starts_with("-") && arg != "-") {
      return "unknown option \"" + arg + "\"";
    } else if (parsed.path.empty()) {
      parsed.path = arg;
    } else {
      return "only one protocol file can be validated at a time (got \"" + parsed.path + "\" and \"" + arg + "\")";
    }
  }
  if (!parsed.help && parsed.path.empty()) return "missing the protocol FILE";
  return "";
}

nlohmann::json diagnostics_json(const std::vector<protocol::Diagnostic>& diagnostics) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& d : diagnostics) {
    list.push_back({{"file", d.file}, {"line", d.line}, {"column", d.column}, {"pointer", d.pointer},
                    {"message", d.message}});
  }
  return list;
}

// The one place a report becomes text. A message or a path that is not valid UTF-8 (a --set value, a file
// name, a byte a message repeats) is written with U+FFFD: dump() would throw, and an invalid file would be
// reported as an internal error.
std::string json_text(const nlohmann::json& report) {
  return report.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace

int validate_command(const Args& args, std::ostream& out, std::ostream& err) {
  try {
    ValidateArgs parsed;
    if (const auto problem = parse_args(args, parsed); !problem.empty()) {
      err << "pressrig validate: " << protocol::displayable(problem) << "\n" << usage;
      return exit_usage;
    }
    if (parsed.help) {
      out << usage;
      return exit_ok;
    }
    try {
      const protocol::StagePlan plan = protocol::load_protocol(parsed.path, parsed.options);
      if (parsed.json) {
        auto report = protocol::plan_summary_json(plan);
        report["valid"] = true;
        out << json_text(report) << "\n";
      } else {
        protocol::print_plan_summary(plan, out);
        out << parsed.path << ": valid\n";
      }
      return exit_ok;
    } catch (const protocol::ProtocolError& invalid) {
      if (parsed.json) {
        out << json_text({{"valid", false}, {"diagnostics", diagnostics_json(invalid.diagnostics())}})
            << "\n";
      }
      err << protocol::format(invalid.diagnostics());
      err << parsed.path << ": " << invalid.diagnostics().size() << " problem(s)\n";
      return exit_invalid_input;
    } catch (const protocol::ProtocolIoError& unreadable) {
      // --json prints a result for every file, as a script reading stdout expects one
      if (parsed.json)
        out << json_text({{"valid", false}, {"unreadable", true}, {"error", unreadable.what()}}) << "\n";
      err << "pressrig validate: " << unreadable.what() << "\n";
      return exit_io_error;
    }
  } catch (const std::exception& bug) {
    err << "pressrig validate: internal error: " << bug.what() << "\n";
    return exit_internal_error;
  }
}

}  // namespace pressrig::cli
