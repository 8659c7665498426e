// The HDF5 file of one `pressrig dem` run (layout in docs/dem.md, "Output file"): root attributes describing
// the scene and how the run ended, /thermo (one dataset per column, each with a `units` attribute),
// /trajectories and /contacts (flat row tables).
//
// Lifecycle: construct before the run (creates the file, so an unwritable path fails before any step is run
// and a crashed run leaves a file marked "running"); hand callbacks() to dem::run_scene, which calls them on
// the running thread; then finish() once, which writes the tables and the end attributes and closes the file.
// Rows are kept in memory until finish(). One thread. Errors: record::RecorderError naming the file.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "record/h5_handle.hpp"
#include "sim/dem/scene.hpp"

namespace pressrig::dem_scene {

inline constexpr const char* dem_run_format = "pressrig-dem-run";
inline constexpr std::int64_t dem_run_format_version = 1;

struct DemRunInfo {
  std::string scene_name;
  std::string scene_file;
  std::string scene_text;
  std::string scene_sha256;
  std::string software_version;
  std::string start_time;  // ISO 8601 UTC
  std::uint64_t grains = 0;
  double time_step = 0.0;      // [s]
  double rayleigh_time = 0.0;  // [s], smallest grain
  std::uint64_t steps_requested = 0;
  int threads = 1;
};

// How a run ended, as written to the root attribute `end_status`.
inline constexpr const char* end_completed = "completed";
inline constexpr const char* end_blown_up = "blown_up";
inline constexpr const char* end_failed = "failed";
inline constexpr const char* end_aborted = "aborted";  // the operator interrupted it (Ctrl-C, SIGTERM)

class DemRunFile {
 public:
  DemRunFile(std::string path, const DemRunInfo& info);
  DemRunFile(const DemRunFile&) = delete;
  DemRunFile& operator=(const DemRunFile&) = delete;

  // Callbacks that append rows to this file's tables; valid while the DemRunFile lives.
  dem::SceneCallbacks callbacks();
  // Writes the tables, end status, blow-up step and message (empty when none), steps done and end time.
  void finish(const dem::SceneResult& result, const std::string& end_status, const std::string& end_time);

  const std::string& path() const { return path_; }

 private:
  struct ContactTable {
    std::vector<std::uint64_t> step;
    std::vector<double> time;
    std::vector<std::int64_t> i, j;
    std::vector<double> force;         // 3 per row
    std::vector<double> normal;        // 3 per row
    std::vector<double> normal_force;  // force . normal, compression positive
    std::vector<double> overlap;
    std::vector<std::uint8_t> sliding;
  };

  std::string path_;
  record::h5::Handle file_;
  std::vector<dem::ThermoRow> thermo_;
  std::vector<dem::TrajectoryRow> trajectories_;
  ContactTable contacts_;
};

// Current UTC time as "2026-12-15T00:42:22Z".
std::string utc_now_iso8601();

}  // namespace pressrig::dem_scene
