// Damage to a run file's /events that tests make with HDF5 itself: the zeros a file cut short and extended
// again by `truncate -s` reads where its events had been.
#pragma once

#include <gtest/gtest.h>
#include <hdf5.h>

#include <string>
#include <vector>

namespace pressrig::test {

// Overwrites the rows of /events from `from` on with zero bytes.
inline void zero_event_rows(const std::string& path, hsize_t from = 0) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t events = H5Dopen2(file, "/events", H5P_DEFAULT);
  ASSERT_GE(events, 0);
  const hid_t space = H5Dget_space(events);
  hsize_t rows = 0;
  H5Sget_simple_extent_dims(space, &rows, nullptr);
  ASSERT_GT(rows, from);
  const hsize_t count = rows - from;
  H5Sselect_hyperslab(space, H5S_SELECT_SET, &from, nullptr, &count, nullptr);
  const hid_t memory = H5Screate_simple(1, &count, nullptr);
  const hid_t type = H5Dget_type(events);
  const std::vector<unsigned char> zeros(count * H5Tget_size(type), 0);
  EXPECT_GE(H5Dwrite(events, type, memory, space, H5P_DEFAULT, zeros.data()), 0);
  H5Tclose(type);
  H5Sclose(memory);
  H5Sclose(space);
  H5Dclose(events);
  H5Fclose(file);
}

}  // namespace pressrig::test
