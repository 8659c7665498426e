// `pressrig inspect` on the file of a `pressrig dem` run: its scene, how it ended, its tables' sizes and the
// first and last thermo rows, as text or JSON. Called by inspect_command on the command's thread.
#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace pressrig::cli {

// Returns the exit code; reports an unreadable file on `err`.
int inspect_dem_run(const std::string& path, bool json, std::ostream& out, std::ostream& err);

// Runs `report` (reads the file at `path` and prints its summary) and returns the exit code: exit_ok, or for
// a file that cannot be read (damaged, foreign) exit_io_error with the reader's message on `err`, for
// anything else exit_internal_error. The DEM run and state files' inspections share it.
int inspect_exit_code(const std::string& path, std::ostream& err, const std::function<void()>& report);

}  // namespace pressrig::cli
