// Command-line option values shared by the subcommands (`run`, `sim`, `dem`): one spelling, one message each.
// Pure functions called while parsing arguments, before anything runs; a bad value throws UsageError, whose
// message names the flag and what was expected, and the command turns it into exit code 64.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "cli/commands.hpp"

namespace pressrig::cli {

// The message is made displayable (protocol::displayable): it quotes what was typed, and a flag or value may
// hold an escape sequence that would act on the terminal the message is printed on.
struct UsageError {
  explicit UsageError(std::string_view text);
  std::string message;
};

// The value after the flag at args[i]; advances i past it. A value that is itself an option ("--...") is a
// UsageError: the flag's value was forgotten.
const std::string& option_value(const Args& args, std::size_t& i);

// "NAME=VALUE" split at the first '='; false when there is no '=' or no name.
bool split_assignment(const std::string& text, std::string& name, std::string& value);

// --specimen-param NAME=VALUE (an SI number) into `into`.
void add_specimen_parameter(const std::string& assignment, std::map<std::string, double>& into);

// True when `text` is a non-empty run of decimal digits: stoull alone would skip leading blanks and wrap "
// -1" to 2^64 - 1.
bool is_digits(const std::string& text);
std::uint64_t parse_seed(const std::string& text);  // --seed: a non-negative integer

// --specimen and --specimen-param: throws UsageError naming an unknown model, or a parameter the model does
// not have or a value it cannot take.
void check_specimen_options(const std::string& model, const std::map<std::string, double>& parameters);

// One of a run's input files, and what it is to the run ("the protocol file").
struct InputFile {
  std::string path;
  std::string role;
};
// The role of the input that `out` names (the same file, through any path), or "" when it names none: the run
// file would replace it.
std::string input_named_by(const std::string& out, const std::vector<InputFile>& inputs);

// Why `out` cannot name a new HDF5 file, in words that end "...; name a FILE.h5" well, or "" when it can be
// tried: "-" (a run file cannot go to standard output), a directory or a name ending in "/", a symbolic link
// to nothing, a file in a directory that does not exist. (What only the attempt shows, permissions, a full
// disk, is left to it.) May throw std::filesystem::filesystem_error for a path the system cannot look at.
std::string output_path_problem(const std::string& out);

// --speed: "max" -> 0 (as fast as it computes), "realtime" -> 1, "Fx" -> F >= slowest_speed.
inline constexpr double slowest_speed = 0.5;
double parse_speed(const std::string& text);

// A finite number >= 0 (> 0 when !allow_zero) for `flag`.
double parse_non_negative(const std::string& flag, const std::string& text, bool allow_zero = true);

}  // namespace pressrig::cli
