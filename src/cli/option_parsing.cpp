#include "cli/option_parsing.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "protocol/json_text.hpp"
#include "sim/specimen/specimen_factory.hpp"

namespace pressrig::cli {

UsageError::UsageError(std::string_view text) : message(protocol::displayable(text)) {}

const std::string& option_value(const Args& args, std::size_t& i) {
  if (i + 1 >= args.size()) throw UsageError{args[i] + " needs a value"};
  // `--out --overwrite` had made a file named --overwrite, and the --overwrite the operator meant was lost
  if (args[i + 1].starts_with("--"))
    throw UsageError{args[i] + " needs a value, and \"" + args[i + 1] +
                     "\" is an option (a file of that name: ./" + args[i + 1] + ")"};
  return args[++i];
}

bool split_assignment(const std::string& text, std::string& name, std::string& value) {
  const auto equals = text.find('=');
  if (equals == std::string::npos || equals == 0) return false;
  name = text.substr(0, equals);
  value = text.substr(equals + 1);
  return true;
}

void add_specimen_parameter(const std::string& assignment, std::map<std::string, double>& into) {
  std::string name, value;
  if (!split_assignment(assignment, name, value))
    throw UsageError{"--specimen-param \"" + assignment + "\": expected NAME=VALUE"};
  try {
    std::size_t used = 0;
    const double number = std::stod(value, &used);
    if (used == value.size() && std::isfinite(number)) {
      into[name] = number;
      return;
    }
  } catch (const std::exception&) {
  }
  throw UsageError{"--specimen-param " + name + ": \"" + value + "\" is not a number (SI value expected)"};
}

void check_specimen_options(const std::string& model, const std::map<std::string, double>& parameters) {
  const std::vector<std::string> known = sim::specimen_model_names();
  if (std::find(known.begin(), known.end(), model) == known.end()) {
    std::string names;
    for (const auto& name : known) names += (names.empty() ? "" : ", ") + name;
    throw UsageError{"--specimen \"" + model + "\": no such model (known: " + names + ")"};
  }
  try {
    sim::ParameterValues(model, sim::specimen_parameters(model), parameters);
    // and what the model checks across its parameters (A + B < 1, the relaxation spectrum's span), on the
    // paper's cup: the geometry is the protocol's, but no check of the parameters depends on it
    frame::SpecimenGeometry cup;
    cup.height = 0.0762;
    cup.area = 2.027e-3;
    cup.grain_diameter = 355e-6;
    sim::make_specimen(model, cup, parameters);
  } catch (const std::invalid_argument& refused) {
    throw UsageError{std::string("--specimen-param: ") + refused.what()};
  }
}

std::string input_named_by(const std::string& out, const std::vector<InputFile>& inputs) {
  for (const InputFile& input : inputs)
    if (std::error_code error; std::filesystem::equivalent(out, input.path, error)) return input.role;
  return "";
}

std::string output_path_problem(const std::string& out) {
  namespace fs = std::filesystem;
  // "-" would have made a file named "-", where a user meant standard output, which an HDF5 file cannot be.
  if (out == "-") return "is not a file name: the file is HDF5 and cannot go to standard output";
  const fs::path path(out);
  if (fs::is_directory(path)) return "is a directory";
  // A device, a pipe or a socket (through a link too): an HDF5 file cannot be written there, and a run that
  // failed to had removed the node it opened (/dev/null, as root).
  if (std::error_code unknown; fs::exists(path, unknown) && !fs::is_regular_file(path, unknown))
    return "is not a regular file (a device, a pipe or a socket)";
  if (out.ends_with('/')) return "ends in /, which names a directory";
  // A link to nothing read as existing without --overwrite, and with it as "No such file or directory".
  if (fs::is_symlink(fs::symlink_status(path)) && !fs::exists(path))
    return "is a symbolic link to " + fs::read_symlink(path).string() + ", which does not exist";
  const fs::path directory = path.parent_path();
  if (!directory.empty() && !fs::is_directory(directory))
    return "is in " + directory.string() +
           (fs::exists(directory) ? ", which is not a directory" : ", a directory that does not exist");
  return "";
}

bool is_digits(const std::string& text) {
  return !text.empty() && std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
}

std::uint64_t parse_seed(const std::string& text) {
  try {
    std::size_t used = 0;
    if (is_digits(text)) {
      const std::uint64_t seed = std::stoull(text, &used);
      if (used == text.size()) return seed;
    }
  } catch (const std::exception&) {
  }
  throw UsageError{"--seed \"" + text + "\": expected a non-negative integer"};
}

double parse_non_negative(const std::string& flag, const std::string& text, bool allow_zero) {
  // A plain decimal (1, 0.5, 2e-3): stod alone also takes leading spaces, hexadecimal and "inf".
  const bool plain = !text.empty() && (std::isdigit(static_cast<unsigned char>(text[0])) || text[0] == '.') &&
                     text.find_first_not_of("0123456789.eE+-") == std::string::npos;
  try {
    if (!plain) throw std::invalid_argument("not a plain decimal");
    std::size_t used = 0;
    const double value = std::stod(text, &used);
    if (used == text.size() && std::isfinite(value) && (value > 0.0 || (allow_zero && value == 0.0)))
      return value;
  } catch (const std::exception&) {
  }
  throw UsageError{flag + " \"" + text + "\": expected a " + (allow_zero ? "non-negative" : "positive") + " number"};
}

double parse_speed(const std::string& text) {
  if (text == "max") return 0.0;
  if (text == "realtime") return 1.0;
  double factor = 0.0;
  if (text.size() >= 2 && text.back() == 'x') {
    try {
      factor = parse_non_negative("--speed", text.substr(0, text.size() - 1), false);
    } catch (const UsageError&) {
    }
  }
  if (!(factor > 0.0))
    throw UsageError{"--speed \"" + text + "\": expected max, realtime or a factor such as 10x"};
  // A stage streams at 10 Hz at the least (protocol::slow_stream_rate), log-spaced ones at 1 kHz, and the
  // engine fails a run after 10 s of host time without a sample; at 0.5x a sample still comes every 0.2 s,
  // and the slowest pace offered stays where it was when a stage could stream at 1 Hz.
  if (factor < slowest_speed)
    throw UsageError{"--speed \"" + text +
                     "\": the slowest pace offered is 0.5x (slower, the press could go " +
                     "quiet for longer than the 10 s after which a run fails)"};
  return factor;
}

}  // namespace pressrig::cli
