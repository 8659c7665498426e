// Readers for initial packings: LAMMPS data files with `Atoms # sphere` (id type diameter density x y z
// [ix iy iz], SI units) and plain whitespace tables "x y z r" (one grain a line, '#' comments).
// Configuration-time helpers: they throw std::runtime_error naming the file and line on malformed input.
// No state: safe from any thread, each reading its own stream.
#pragma once

#include <istream>
#include <memory>
#include <string>

#include "sim/dem/domain.hpp"
#include "sim/dem/particles.hpp"

namespace pressrig::dem {

struct DemState;  // dem_state.hpp

struct Packing {
  ParticleSystem particles;
  Box box;  // from xlo xhi / ylo yhi / zlo zhi (LAMMPS); a bounding box for plain tables
  // A continued run's (source "state"): the rest of the saved system (walls, contact state, the neighbour
  // list as it stood), its grains and box being the two above. Null for every other source.
  std::shared_ptr<DemState> continued;
};

Packing read_lammps_data(std::istream& in, const std::string& source_name);
Packing read_lammps_data_file(const std::string& path);

// Plain "x y z r" table; all grains get `density`. The box is the grains' bounding box, non-periodic.
Packing read_xyzr(std::istream& in, const std::string& source_name, double density);
Packing read_xyzr_file(const std::string& path, double density);

}  // namespace pressrig::dem
