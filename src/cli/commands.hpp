// Subcommands of the `pressrig` executable. Each takes its arguments (without the program and subcommand
// names), writes its report to `out` and its diagnostics to `err`, and returns an ExitCode. None throws.
// Called on the main thread, one at a time: `run`, `dem` and `sim` block until they end and, while they
// run, hold the process's SIGINT/SIGTERM/SIGHUP handlers (AbortSignals), which they restore on return.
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
int recover_command(const Args& args, std::ostream& out, std::ostream& err);

}  // namespace pressrig::cli
