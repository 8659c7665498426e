// `pressrig inspect` on the file of a `pressrig dem` run: its scene, how it ended, its tables' sizes and the
// first and last thermo rows, as text or JSON. Called by inspect_command on the command's thread.
#pragma once

#include <ostream>
#include <string>

namespace pressrig::cli {

// Returns the exit code; reports an unreadable file on `err`.
int inspect_dem_run(const std::string& path, bool json, std::ostream& out, std::ostream& err);

}  // namespace pressrig::cli
