// Subcommands of the `pressrig` executable. Each takes its arguments (without the program and subcommand
// names), writes its report to `out` and its diagnostics to `err`, and returns an ExitCode. None throws.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace pressrig::cli {

using Args = std::vector<std::string>;

int run_command(const Args& args, std::ostream& out, std::ostream& err);
int validate_command(const Args& args, std::ostream& out, std::ostream& err);
int inspect_command(const Args& args, std::ostream& out, std::ostream& err);
int analyze_command(const Args& args, std::ostream& out, std::ostream& err);
int sim_command(const Args& args, std::ostream& out, std::ostream& err);
int dem_command(const Args& args, std::ostream& out, std::ostream& err);

}  // namespace pressrig::cli
