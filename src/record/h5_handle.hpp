// RAII ownership of HDF5 identifiers and conversion of HDF5's error stack into messages, for pressrig_record and the
// DEM run file (src/dem_scene).
//
// Lifecycle: a Handle owns one hid_t from the moment an H5*create/open call returns it until it is destroyed or
// close() is called. Threading: a Handle is used by one thread at a time (the library is built thread-safe, but
// HDF5's error stack and its automatic printing are per thread, hence silence_error_printing() is called by every
// thread that enters HDF5).
#pragma once

#include <hdf5.h>

#include <string>

#include "record/writer_lock.hpp"

namespace pressrig::record::h5 {

class Handle {
 public:
  using Closer = herr_t (*)(hid_t);

  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& other) noexcept : id_(other.id_), closer_(other.closer_) { other.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& other) noexcept;
  ~Handle() { close(); }

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  // Returns the closer's status; closing an empty handle succeeds.
  herr_t close();

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// Turns off HDF5's printing of error stacks to stderr for the calling thread: errors become messages instead.
void silence_error_printing();
// For executables, before their first HDF5 call. At exit HDF5 closes what is still open, and a file whose
// H5Fclose failed (its metadata could not be written to a full disk) makes that shutdown crash (HDF5 1.10.8:
// SIGSEGV in H5F__close_cb). pressrig closes every file itself, so it has nothing to lose by skipping it.
void skip_library_shutdown_at_exit();

// The HDF5 error stack of the calling thread as one line (the innermost cause first), then clears it.
std::string take_error_stack();

// Throws RecorderError "<context>: <call> failed: <HDF5 error stack>" when `id` (or `status`) is negative.
hid_t check(hid_t id, const std::string& context, const char* call);
void check_status(herr_t status, const std::string& context, const char* call);

// Creates (truncating) a file in the latest format, which SWMR writing needs: both run files are read while
// written. When the system refused the file (no such directory, permission, read-only or full file system, a
// directory in the way), throws RecorderError "<context>: cannot create the file: <the system's reason>"
// instead of HDF5's stack of the same. `lock` is taken on the path first (see writer_lock.hpp): the caller
// keeps it for as long as it writes the file.
Handle create_file(const std::string& path, const std::string& context, WriterLock& lock,
                   ExistingFile existing = ExistingFile::replace);

// Owning wrappers that throw RecorderError with `context` when the call failed.
Handle checked_file(hid_t id, const std::string& context, const char* call);
Handle checked_group(hid_t id, const std::string& context, const char* call);
Handle checked_dataset(hid_t id, const std::string& context, const char* call);
Handle checked_dataspace(hid_t id, const std::string& context, const char* call);
Handle checked_type(hid_t id, const std::string& context, const char* call);
Handle checked_attribute(hid_t id, const std::string& context, const char* call);
Handle checked_plist(hid_t id, const std::string& context, const char* call);

}  // namespace pressrig::record::h5
