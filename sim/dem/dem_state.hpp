// Everything a DemSystem carries from one step to the next, as plain data: what a state file holds, so that a
// run continued from it gives the same bits as one that never stopped (grains with the forces of the last
// evaluation, the box, the walls where they are, every contact's history and sliding flag, and the neighbour
// list as it stands, whose grains are wrapped into the box only at rebuilds).
//
// Lifecycle: DemSystem::state() copies it out between steps, on the driving thread; the restoring
// constructor DemSystem(DemState, ...) checks it (std::invalid_argument naming the part that is inconsistent:
// a file can be damaged) and takes it over without evaluating any force. Plain values, no threads.
#pragma once

#include <cstdint>
#include <vector>

#include "sim/dem/dem_system.hpp"

namespace pressrig::dem {

struct DemState {
  ParticleSystem particles;  // every array, the forces and torques of the last evaluation included
  Box box;
  std::vector<Wall> walls;  // where they are now, with their velocities
  std::vector<WallContacts> wall_contacts;
  std::vector<WallTrack> wall_tracks;  // how each wall's position is reckoned (empty: from where it is)
  NeighbourList::State neighbours;
  double time = 0.0;        // [s] since the system was built
  TimeTrack clock;          // how `time` is reckoned
  std::uint64_t steps = 0;  // steps since the system was built
};

}  // namespace pressrig::dem
