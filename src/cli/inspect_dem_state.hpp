// `pressrig inspect` on a DEM state file (`pressrig dem ... --state-out`): where the state came from, its
// time, grains, contacts, box and walls, as text or JSON. Called by inspect_command on the command's thread.
#pragma once

#include <ostream>
#include <string>

namespace pressrig::cli {

// Returns the exit code; reports an unreadable or damaged file on `err`.
int inspect_dem_state(const std::string& path, bool json, std::ostream& out, std::ostream& err);

}  // namespace pressrig::cli
