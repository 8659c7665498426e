// Readers for initial packings: LAMMPS data files with `Atoms # sphere` (id type diameter density x y z
// [ix iy iz], SI units) and plain whitespace tables "x y z r" (one grain a line, '#' comments).
// Configuration-time helpers: they throw std::runtime_error naming the file and line on malformed input.
#pragma once

#include <istream>
#include <string>

#include "sim/dem/domain.hpp"
#include "sim/dem/particles.hpp"

namespace pressrig::dem {

struct Packing {
  ParticleSystem particles;
  Box box;  // from xlo xhi / ylo yhi / zlo zhi (LAMMPS); a bounding box for plain tables
};

Packing read_lammps_data(std::istream& in, const std::string& source_name);
Packing read_lammps_data_file(const std::string& path);

// Plain "x y z r" table; all grains get `density`. The box is the grains' bounding box, non-periodic.
Packing read_xyzr(std::istream& in, const std::string& source_name, double density);
Packing read_xyzr_file(const std::string& path, double density);

}  // namespace pressrig::dem
