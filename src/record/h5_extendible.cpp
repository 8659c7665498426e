#include "record/h5_extendible.hpp"

#include <filesystem>

#include "record/superblock.hpp"

namespace pressrig::record::h5 {

Handle create_extendible(hid_t location, const char* name, hid_t type, hsize_t chunk_rows, const void* fill,
                         const std::string& where, hsize_t columns) {
  const int rank = columns == 1 ? 1 : 2;
  const hsize_t initial[2] = {0, columns};
  const hsize_t maximum[2] = {H5S_UNLIMITED, columns};
  const hsize_t chunk[2] = {chunk_rows, columns};
  Handle space = checked_dataspace(H5Screate_simple(rank, initial, maximum), where, "H5Screate_simple");
  Handle properties = checked_plist(H5Pcreate(H5P_DATASET_CREATE), where, "H5Pcreate");
  check_status(H5Pset_chunk(properties.get(), rank, chunk), where, "H5Pset_chunk");
  if (fill != nullptr)
    check_status(H5Pset_fill_value(properties.get(), type, fill), where, "H5Pset_fill_value");
  return checked_dataset(
      H5Dcreate2(location, name, type, space.get(), H5P_DEFAULT, properties.get(), H5P_DEFAULT), where,
      "H5Dcreate2");
}

void extend_and_write(hid_t dataset, hid_t memory_type, std::uint64_t first_row, std::size_t count,
                      const void* data, const std::string& where, hsize_t columns) {
  const int rank = columns == 1 ? 1 : 2;
  const hsize_t new_size[2] = {first_row + count, columns};
  check_status(H5Dset_extent(dataset, new_size), where, "H5Dset_extent");
  Handle file_space = checked_dataspace(H5Dget_space(dataset), where, "H5Dget_space");
  const hsize_t start[2] = {first_row, 0};
  const hsize_t rows[2] = {count, columns};
  check_status(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, rows, nullptr), where,
               "H5Sselect_hyperslab");
  Handle memory_space = checked_dataspace(H5Screate_simple(rank, rows, nullptr), where, "H5Screate_simple");
  check_status(H5Dwrite(dataset, memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, data), where,
               "H5Dwrite");
}

void extend_to_allocation(const std::string& path, std::string& error) {
  std::error_code failure;
  const auto size = std::filesystem::file_size(path, failure);
  const std::uint64_t allocated = superblock_end_of_file(path);
  if (failure || size >= allocated) return;
  std::filesystem::resize_file(path, allocated, failure);
  if (failure) {
    if (!error.empty()) error += "; ";
    error += "run file '" + path + "' is " + std::to_string(size) + " bytes but HDF5 allocated " +
             std::to_string(allocated) + " (" + failure.message() + "); once there is room, `truncate -s " +
             std::to_string(allocated) + "` on it makes it readable";
  }
}

}  // namespace pressrig::record::h5
