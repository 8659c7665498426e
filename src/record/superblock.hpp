// Private to pressrig_record: reads superblock fields HDF5's API cannot give (for a file it refuses to open,
// or before it reads one). Stateless; any thread.
#pragma once

#include <cstdint>
#include <string>

namespace pressrig::record {

// The end-of-file address stored in the superblock of a run file (the space HDF5 allocated in it, in bytes);
// 0 when the file is unreadable or not a version 2/3 superblock with 8-byte offsets.
std::uint64_t superblock_end_of_file(const std::string& path);

// The superblock's size of lengths in bytes (the width of every stored size, global heap objects' included);
// 0 when the file is unreadable or not a version 2/3 superblock.
unsigned superblock_size_of_lengths(const std::string& path);

// The superblock's file consistency flags (bit 0: open for writing, bit 2: open for SWMR writing); -1 when
// the file is unreadable or not a version 2/3 superblock.
int superblock_status_flags(const std::string& path);

}  // namespace pressrig::record
