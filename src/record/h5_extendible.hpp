// Datasets that grow while a run goes on: created empty with an unlimited first dimension, then extended and
// written a block of rows at a time. Used by the press run files and the DEM run files, both written in SWMR
// mode so that a reader can follow a running file and a crash keeps what was flushed.
//
// Stateless helpers; whichever thread writes the file calls them. Errors: RecorderError naming `where` and
// the HDF5 call that failed.
#pragma once

#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "record/h5_handle.hpp"

namespace pressrig::record::h5 {

// An empty dataset of rows x `columns` (one-dimensional when columns is 1), chunked by `chunk_rows` rows,
// filled with `fill` where unwritten (nullptr: HDF5's default).
Handle create_extendible(hid_t location, const char* name, hid_t type, hsize_t chunk_rows, const void* fill,
                         const std::string& where, hsize_t columns = 1);

// Extends `dataset` to first_row + count rows and writes `count` rows of `data` (count x columns values of
// `memory_type`, row-major) from `first_row` on.
void extend_and_write(hid_t dataset, hid_t memory_type, std::uint64_t first_row, std::size_t count,
                      const void* data, const std::string& where, hsize_t columns = 1);

// A write that failed for lack of space leaves the file shorter than the space HDF5 allocated in it, and HDF5
// refuses to open such a file ("truncated file"). Extends it (sparsely: no disk blocks needed) to that size,
// once it is closed; the caller has cut its datasets back to the rows of the last flush, so the zeros there
// are never read. On failure adds to `error` what to run once there is room.
void extend_to_allocation(const std::string& path, std::string& error);

}  // namespace pressrig::record::h5
