// The "open for writing" flags HDF5 keeps in a file's superblock. A writer sets them when it opens the file
// and clears them when it closes it; one that was killed or crashed leaves them set, and HDF5 readers that
// open files without SWMR (HDFView, MATLAB's h5read, h5py's default) then refuse the file ("file is already
// open for write"). pressrig's own reader opens with SWMR and reads such a file as it is.
//
// Stateless; any thread, but not while another thread of this process has the file open in HDF5.
#pragma once

#include <optional>
#include <string>

namespace pressrig::record {

enum class WriteMark {
  none,
  open_for_write,       // by a writer that was not in SWMR mode: what it left need not be consistent
  open_for_swmr_write,  // by a SWMR writer (pressrig's runs): what it flushed is consistent
};

// How the file's superblock is marked; nullopt when the file cannot be read or does not start with a version
// 2 or 3 superblock (every file pressrig writes does).
std::optional<WriteMark> write_mark(const std::string& path);

// Clears the marks, as HDF5's `h5clear -s --increment=0` does, changing nothing else in the file. The caller
// makes sure that no writer has the file (WriterLock::held_on, where it can tell): under a live writer this
// would corrupt it. Throws RecorderError "<context>: cannot clear the open-for-write flag: <reason>", naming
// another program that has the file open (HDF5's lock) as such.
void clear_open_for_write(const std::string& path, const std::string& context);

}  // namespace pressrig::record
