#include "record/h5_read.hpp"

#include <cerrno>
#include <cstdlib>
#include <filesystem>

#include "record/global_heap_check.hpp"
#include "record/h5_attributes.hpp"
#include "record/run_recorder.hpp"
#include "record/superblock.hpp"

namespace pressrig::record::h5 {

namespace {
constexpr unsigned swmr_metadata_read_attempts = 20;
}  // namespace

// SWMR read first: it is the only mode that opens a file whose writer is still running or was killed (the
// superblock still says "open for writing"); plain read-only covers files written without SWMR.
Handle open_for_reading(const std::string& path, const std::string& context, bool heaps_checked) {
  std::error_code ignored;
  if (!std::filesystem::exists(path, ignored)) throw RecorderError(context + ": no such file");
  if (std::filesystem::is_directory(path, ignored)) throw RecorderError(context + ": is a directory");
  // Before HDF5 reads a string attribute from a damaged collection, which would crash it.
  if (const std::string problem = heaps_checked ? "" : global_heap_problem(path); !problem.empty())
    throw RecorderError(context + ": damaged file: " + problem);
  // A SWMR reader retries a metadata block whose checksum fails, in case it caught the writer mid-update,
  // sleeping twice as long before each retry: with HDF5's default of 100 attempts a corrupt block kept
  // inspect waiting for good (killed after 20 s). With 20, such a file is refused at once (inspect exits 5 in
  // 0.03 s), and the live-reading tests, which follow a writer through its updates, still pass.
  const Handle access(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  check_status(H5Pset_metadata_read_attempts(access.get(), swmr_metadata_read_attempts), context,
               "H5Pset_metadata_read_attempts");
  hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, access.get());
  if (id < 0) {
    const std::string swmr_error = take_error_stack();
    id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (id < 0) {
      take_error_stack();
      const auto size = std::filesystem::file_size(path, ignored);
      const std::uint64_t allocated = superblock_end_of_file(path);
      if (!ignored && size < allocated)
        throw RecorderError(
            context + ": truncated: the file is " + std::to_string(size) + " bytes but HDF5 allocated " +
            std::to_string(allocated) +
            " (a write failed, e.g. on a full disk, or the file was cut); `truncate -s " +
            std::to_string(allocated) +
            "` on it makes it readable when it lost only its last writes (a full disk, a file "
            "size limit); a file cut short elsewhere has lost part of what HDF5 needs");
      throw RecorderError(context + ": not a readable HDF5 file (H5Fopen failed: " + swmr_error + ")");
    }
  }
  return Handle(id, H5Fclose);
}

std::string read_format(const std::string& path, const std::string& context) {
  const Handle file = open_for_reading(path, context);
  const auto attributes = read_attributes(file.get(), context);
  const auto format = attributes.find("format");
  return format == attributes.end() ? std::string() : format->second;
}

hsize_t extent_of(hid_t dataset, const std::string& where) {
  Handle space = checked_dataspace(H5Dget_space(dataset), where, "H5Dget_space");
  hsize_t size = 0;
  if (H5Sget_simple_extent_ndims(space.get()) != 1)
    throw RecorderError(where + ": not a one-dimensional dataset");
  check_status(H5Sget_simple_extent_dims(space.get(), &size, nullptr), where, "H5Sget_simple_extent_dims");
  return size;
}

// The datasets are not compressed, so a column cannot hold more rows than the file has bytes, beyond the few
// a writer killed between extending and filling it leaves (one flush, at most a few MB). A damaged extent of
// 2^40 rows would otherwise be allocated before the read fails.
void check_rows_fit_the_file(hid_t dataset, hsize_t first, hsize_t count, std::size_t row_bytes,
                             const std::string& where) {
  constexpr hsize_t unfilled_slack = 64ull << 20;
  const Handle file(H5Iget_file_id(dataset), H5Fclose);
  hsize_t file_bytes = 0;
  check_status(H5Fget_filesize(file.get(), &file_bytes), where, "H5Fget_filesize");
  const hsize_t limit = (file_bytes + unfilled_slack) / row_bytes;
  if (first > limit || count > limit - first)
    throw RecorderError(where + ": declares " + std::to_string(first + count) +
                        " rows, more than the file's " + std::to_string(file_bytes) +
                        " bytes can hold (a damaged file)");
}

void check_format_version(const std::map<std::string, std::string>& attributes, std::int64_t supported,
                          const std::string& context) {
  const auto found = attributes.find("format_version");
  if (found == attributes.end())
    throw RecorderError(context + ": damaged file: no root attribute 'format_version'");
  const std::string& text = found->second;
  char* end = nullptr;
  errno = 0;
  const long long version = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno != 0 || version < 1)
    throw RecorderError(context + ": damaged file: format_version '" + text + "' is not a version number");
  if (version > supported)
    throw RecorderError(context + ": format_version " + text + " is newer than this pressrig reads (" +
                        std::to_string(supported) +
                        "): read it with the pressrig that wrote it, or a later one");
}

}  // namespace pressrig::record::h5
