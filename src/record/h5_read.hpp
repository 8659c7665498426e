// Reading run files that may still be being written, or whose writer was killed: opening them (SWMR read
// first), the extent of a growing dataset, and a block of its rows, refused when a damaged extent claims
// more rows than the file can hold. Used by RunFile (press runs) and by the DEM run reader.
//
// Stateless helpers; whichever thread reads the file calls them. Errors: RecorderError naming `context` or
// `where`.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "record/h5_handle.hpp"

namespace pressrig::record::h5 {

// The file opened read-only: as a SWMR reader when it was written in SWMR mode (the only way to open a file
// whose writer is still running or was killed), else plainly. Says so when it is missing, a directory or
// truncated by a failed write (with the repair). First, unless `heaps_checked` (a file this process opened
// before, whose strings pressrig's writers never add to once they write in SWMR mode), its global heap is
// checked (global_heap_check.hpp): a damaged one is refused.
Handle open_for_reading(const std::string& path, const std::string& context, bool heaps_checked = false);

// The `format` root attribute of a run file ("pressrig-run", "pressrig-dem-run"), "" when it has none: which
// reader the file wants.
std::string read_format(const std::string& path, const std::string& context);

// Throws RecorderError when the root attributes' `format_version` is missing, not a positive integer, or
// newer than `supported`, the version this pressrig writes.
void check_format_version(const std::map<std::string, std::string>& attributes, std::int64_t supported,
                          const std::string& context);

// The number of rows of a one-dimensional dataset.
hsize_t extent_of(hid_t dataset, const std::string& where);

// Throws when rows [first, first + count) of `row_bytes` each could not fit in the file (a damaged extent).
void check_rows_fit_the_file(hid_t dataset, hsize_t first, hsize_t count, std::size_t row_bytes,
                             const std::string& where);

// Reads rows [first, first + count) of a one-dimensional dataset into `out` (resized to `count`).
template <typename T>
void read_rows(hid_t dataset, hid_t memory_type, hsize_t first, hsize_t count, std::vector<T>& out,
               const std::string& where) {
  check_rows_fit_the_file(dataset, first, count, sizeof(T), where);
  out.resize(count);
  if (count == 0) return;
  Handle file_space = checked_dataspace(H5Dget_space(dataset), where, "H5Dget_space");
  check_status(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, &first, nullptr, &count, nullptr), where,
               "H5Sselect_hyperslab");
  Handle memory_space = checked_dataspace(H5Screate_simple(1, &count, nullptr), where, "H5Screate_simple");
  check_status(H5Dread(dataset, memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, out.data()),
               where, "H5Dread");
}

}  // namespace pressrig::record::h5
