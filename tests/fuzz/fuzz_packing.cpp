// Fuzz target: the particle-file readers (LAMMPS data `Atoms # sphere`, and "x y z r" tables; the first
// byte picks which). Malformed input is a std::runtime_error naming the file and line (the readers'
// contract); any other exception, a crash or a sanitizer report is a defect.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

#include "fuzz_support.hpp"
#include "sim/dem/packing_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pressrig;
  if (size == 0) return 0;
  const bool lammps = (data[0] & 1U) == 0;
  std::istringstream in(std::string(reinterpret_cast<const char*>(data) + 1, size - 1));
  try {
    // (A file of 0 atoms reads as a packing of none, which the scene's checks refuse: "no grains".)
    const dem::Packing packing =
        lammps ? dem::read_lammps_data(in, "fuzz.data") : dem::read_xyzr(in, "fuzz.xyzr", 2500.0);
    fuzz::require(packing.particles.size() == packing.particles.position.size(),
                  "every grain has a position");
  } catch (const std::runtime_error& error) {
    fuzz::require(std::string(error.what()).find("fuzz.") != std::string::npos,
                  "a read error names the file");
  }
  return 0;
}
