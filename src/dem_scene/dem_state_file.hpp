// The state file of a DEM run (`pressrig dem SCENE.json --out RUN.h5 --state-out STATE.h5`): everything the
// system carries between steps (dem::DemState: grains with their last forces, box, walls where they are,
// every contact's history and sliding flag, the neighbour list as it stands), so that a scene whose
// particles are `{"source": "state", "path": "STATE.h5"}` continues the run with the bits it would have had
// had it never stopped. Layout in docs/dem.md, "State files".
//
// Lifecycle: stateless functions, called by the thread that runs the scene. write_dem_state_file writes
// the whole file under a temporary name beside it and renames it into place, so a reader (or a crash) never
// sees half a state. Errors: record::RecorderError naming the file (and the dataset), for a file that cannot
// be written or read, is not a state file, or holds arrays of the wrong shape; the consistency of what was
// read is then checked by DemSystem's restoring constructor.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim/dem/dem_state.hpp"

namespace pressrig::dem_scene {

inline constexpr const char* dem_state_format = "pressrig-dem-state";
inline constexpr std::int64_t dem_state_format_version = 1;

// Where a state came from, as the file's root attributes say.
struct DemStateInfo {
  std::string scene_name;
  std::string scene_sha256;  // of the scene file whose run saved it
  std::string software_version;
  std::string written_time;  // ISO 8601 UTC
  double time_step = 0.0;    // [s], the saving run's
  std::uint64_t steps_done =
      0;  // the saving run's steps (the state's own `steps` count from its first build)
};

// A symbolic link at `path` is followed: the state replaces the file it names, and the link stays.
void write_dem_state_file(const std::string& path, const dem::DemState& state, const DemStateInfo& info);
// Why a state could not be written at `path` (its partial file cannot be created beside it, `path` is a
// directory, or another pressrig run is writing a file there), "" when it can: checked before a run, whose
// state is written only as it ends. Leaves nothing. write_dem_state_file checks the writer again before it
// renames its partial file into place.
std::string dem_state_file_problem(const std::string& path);

struct LoadedDemState {
  dem::DemState state;
  DemStateInfo info;
};
LoadedDemState read_dem_state_file(const std::string& path);

// The walls alone (small): a continued scene's walls are the state's, which the scene may only re-speed.
std::vector<dem::Wall> read_dem_state_walls(const std::string& path);

}  // namespace pressrig::dem_scene
