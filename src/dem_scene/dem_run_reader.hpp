// Reads a `pressrig dem` run file (dem_run_file.hpp), finished or not, for `pressrig inspect`: the root
// attributes, how many rows each table holds, and the first and last thermo rows.
//
// Lifecycle: read_dem_run() opens the file (as a SWMR reader when its writer was killed or still runs), reads
// and closes it. Stateless; any thread. Errors: record::RecorderError naming the file and the object.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace pressrig::dem_scene {

struct DemThermoPoint {
  std::uint64_t step = 0;
  double time = 0.0;            // [s]
  double pressure = 0.0;        // [Pa]
  double kinetic_energy = 0.0;  // [J]
  double coordination = 0.0;
  double coordination_without_rattlers = 0.0;
  double sliding_fraction = 0.0;
  std::array<double, 3> box_length{};  // [m]
};

struct DemRunSummary {
  std::string path;
  std::map<std::string, std::string> attributes;  // root attributes as text
  std::uint64_t thermo_rows = 0;
  std::uint64_t trajectory_rows = 0;
  std::uint64_t tracked_grains = 0;  // distinct ids in /trajectories
  std::uint64_t contact_rows = 0;
  std::uint64_t contact_steps = 0;  // distinct steps in /contacts (a snapshot without contacts has no rows)
  std::optional<DemThermoPoint> first, last;  // thermo rows; none when the table is empty

  std::string attribute(const std::string& name) const;  // "" when absent
  // The run never finished its file: it was killed, crashed, or is still running.
  bool interrupted() const { return attribute("end_status") == "running"; }
};

DemRunSummary read_dem_run(const std::string& path);

// The columns of /contacts that the sliding correlation needs, every row (all snapshots; 33 bytes a contact
// per snapshot in memory), cut to the rows every column has (a file still being written, or killed, may have
// extended some columns of its last block and not the others).
struct DemContactTable {
  std::vector<std::uint64_t> step;
  std::vector<double> time;        // s
  std::vector<std::int64_t> i, j;  // grain ids; j < 0: wall -(index + 1)
  std::vector<std::uint8_t> sliding;

  void truncate(std::size_t rows);  // keeps the first `rows` rows of every column
};
DemContactTable read_dem_contacts(const std::string& path);

}  // namespace pressrig::dem_scene
