#include "record/superblock.hpp"

#include <cstring>
#include <fstream>

namespace pressrig::record {

// Our files have a version 3 superblock at offset 0 (HDF5 file format specification, "Superblock Format
// Version 2 and 3"): signature (8 bytes), version, size of offsets, size of lengths, flags (1 byte each), base address,
// superblock extension address, end of file address (8 bytes each, little-endian). 0 when unreadable.
namespace {

// The first `N` bytes of a version 2 or 3 superblock at offset 0, or false.
template <std::size_t N>
bool read_superblock_header(const std::string& path, unsigned char (&header)[N]) {
  std::ifstream file(path, std::ios::binary);
  if (!file.read(reinterpret_cast<char*>(header), N)) return false;
  static const unsigned char signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  return std::memcmp(header, signature, sizeof signature) == 0 && header[8] >= 2;
}

}  // namespace

unsigned superblock_size_of_lengths(const std::string& path) {
  unsigned char header[11] = {};
  return read_superblock_header(path, header) ? header[10] : 0;
}

int superblock_status_flags(const std::string& path) {
  unsigned char header[12] = {};
  return read_superblock_header(path, header) ? header[11] : -1;
}

std::uint64_t superblock_end_of_file(const std::string& path) {
  unsigned char header[36] = {};
  if (!read_superblock_header(path, header) || header[9] != 8) return 0;
  std::uint64_t address = 0;
  for (int i = 7; i >= 0; --i) address = (address << 8) | header[28 + i];
  return address;
}

}  // namespace pressrig::record
