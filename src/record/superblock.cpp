#include "record/superblock.hpp"

#include <cstring>
#include <fstream>

namespace pressrig::record {

// Our files have a version 3 superblock at offset 0 (HDF5 file format specification, "Superblock Format
// Version 2 and 3"): signature (8 bytes), version, size of offsets, size of lengths, flags (1 byte each), base address,
// superblock extension address, end of file address (8 bytes each, little-endian). 0 when unreadable.
std::uint64_t superblock_end_of_file(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  unsigned char header[36] = {};
  if (!file.read(reinterpret_cast<char*>(header), sizeof header)) return 0;
  static const unsigned char signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  if (std::memcmp(header, signature, sizeof signature) != 0 || header[8] < 2 || header[9] != 8) return 0;
  std::uint64_t address = 0;
  for (int i = 7; i >= 0; --i) address = (address << 8) | header[28 + i];
  return address;
}

}  // namespace pressrig::record
