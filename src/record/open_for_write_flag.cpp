#include "record/open_for_write_flag.hpp"

#include <cerrno>
#include <cstring>

#include "record/h5_handle.hpp"
#include "record/superblock.hpp"

namespace pressrig::record {

namespace {

// The file access property that HDF5's own h5clear sets to open a file whose marks are set (registered by the
// library since 1.10.0, though no public header names it).
constexpr const char* clear_status_flags_property = "clear_status_flags";

}  // namespace

std::optional<WriteMark> write_mark(const std::string& path) {
  const int flags = superblock_status_flags(path);
  if (flags < 0) return std::nullopt;
  constexpr int open_for_write = 0x01, open_for_swmr_write = 0x04;
  if (flags & open_for_swmr_write) return WriteMark::open_for_swmr_write;
  return flags & open_for_write ? WriteMark::open_for_write : WriteMark::none;
}

void clear_open_for_write(const std::string& path, const std::string& context) {
  h5::silence_error_printing();
  const std::string cannot = context + ": cannot clear the open-for-write flag: ";
  const h5::Handle access = h5::checked_plist(H5Pcreate(H5P_FILE_ACCESS), context, "H5Pcreate");
  if (H5Pexist(access.get(), clear_status_flags_property) <= 0) {
    h5::take_error_stack();
    throw RecorderError(cannot +
                        "this HDF5 library cannot clear it; HDF5's `h5clear -s --increment=0` can "
                        "(not -s alone, which cuts the file)");
  }
  hbool_t clear = 1;
  h5::check_status(H5Pset(access.get(), clear_status_flags_property, &clear), context, "H5Pset");
  errno = 0;
  const hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDWR, access.get());
  const int reason = errno;  // set by the open() inside HDF5's file driver, or by its file lock
  if (id < 0) {
    const std::string stack = h5::take_error_stack();
    if (reason == EAGAIN)  // == EWOULDBLOCK: HDF5's lock, held by a viewer
      throw RecorderError(cannot +
                          "another program has it open (HDF5 locks a file while it is open); close it first");
    if (reason == EACCES || reason == EPERM || reason == EROFS)
      throw RecorderError(cannot + std::strerror(reason));
    throw RecorderError(cannot + stack);
  }
  h5::Handle file(id, H5Fclose);
  // A SWMR writer does not keep the superblock's end of allocation up to date: a killed run's says where the
  // file ended when writing began (20 kB of a 1 MB file, measured). Closed with it, HDF5 cuts the file there,
  // and every sample is gone. So the end of allocation goes to the file's length first (h5clear's
  // --increment 0).
  h5::check_status(H5Fincrement_filesize(file.get(), 0), context, "H5Fincrement_filesize");
  h5::check_status(file.close(), context, "H5Fclose");
}

}  // namespace pressrig::record
