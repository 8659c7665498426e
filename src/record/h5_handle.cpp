#include "record/h5_handle.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "record/h5_attributes.hpp"
#include "record/run_recorder.hpp"

namespace pressrig::record::h5 {

Handle& Handle::operator=(Handle&& other) noexcept {
  if (this != &other) {
    close();
    id_ = other.id_;
    closer_ = other.closer_;
    other.id_ = H5I_INVALID_HID;
  }
  return *this;
}

herr_t Handle::close() {
  herr_t status = 0;
  if (id_ >= 0 && closer_ != nullptr) status = closer_(id_);
  id_ = H5I_INVALID_HID;
  return status;
}

void silence_error_printing() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

void skip_library_shutdown_at_exit() { H5dont_atexit(); }

namespace {

herr_t collect_description(unsigned depth, const H5E_error2_t* entry, void* client) {
  auto& text = *static_cast<std::string*>(client);
  if (depth > 0) text += "; ";
  text += entry->desc != nullptr && entry->desc[0] != '\0' ? entry->desc : "(no description)";
  if (entry->func_name != nullptr) {
    text += " (in ";
    text += entry->func_name;
    text += ")";
  }
  return 0;
}

// A failed system call (a full disk, an I/O error) is described by HDF5's innermost entry as "file write
// failed: time = ..., filename = ..., errno = 28, error message = 'No space left on device', ...", followed
// by a dozen layers that add nothing an operator can act on: the system's reason is what they need.
std::string system_reason(const std::string& chain) {
  const std::string errno_key = "errno = ";
  const std::string message_key = "error message = '";
  const std::size_t at_errno = chain.find(errno_key);
  const std::size_t at_message = chain.find(message_key);
  if (at_errno == std::string::npos || at_message == std::string::npos) return {};
  const std::size_t message_begin = at_message + message_key.size();
  const std::size_t message_end = chain.find('\'', message_begin);
  if (message_end == std::string::npos) return {};
  const std::size_t errno_begin = at_errno + errno_key.size();
  const std::size_t errno_end = chain.find_first_not_of("0123456789", errno_begin);
  return chain.substr(message_begin, message_end - message_begin) + " (errno " +
         chain.substr(errno_begin, errno_end - errno_begin) + ")";
}

[[noreturn]] void fail(const std::string& context, const char* call) {
  throw RecorderError(context + ": " + call + " failed: " + take_error_stack());
}

Handle checked(hid_t id, Handle::Closer closer, const std::string& context, const char* call) {
  if (id < 0) fail(context, call);
  return Handle(id, closer);
}

}  // namespace

std::string take_error_stack() {
  std::string text;
  // Upward starts from the innermost function, which holds the concrete reason (errno text, missing object).
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect_description, &text);
  H5Eclear2(H5E_DEFAULT);
  if (text.empty()) return "no HDF5 error detail";
  if (std::string reason = system_reason(text); !reason.empty()) return reason;
  // A block that fails its checksum is the file's damage, and the kB of stack below it say only where HDF5
  // was when it found it.
  if (text.find("incorrect metadata checksum") != std::string::npos ||
      text.find("checksum verification failed") != std::string::npos)
    return "damaged file: a metadata block fails its checksum (the file was cut short, or overwritten in "
           "part)";
  std::replace(text.begin(), text.end(), '\n', ' ');  // one message, one line
  // A write that fails on a full disk leaves one such chain per chunk it could not flush, several kB of the
  // same reason: the first entries say it.
  constexpr std::size_t max_bytes = 1000;
  return text.size() <= max_bytes ? text : truncate_utf8(text, max_bytes) + " ...";
}

hid_t check(hid_t id, const std::string& context, const char* call) {
  if (id < 0) fail(context, call);
  return id;
}

void check_status(herr_t status, const std::string& context, const char* call) {
  if (status < 0) fail(context, call);
}

Handle create_file(const std::string& path, const std::string& context, WriterLock& lock,
                   ExistingFile existing) {
  const Handle access = checked_plist(H5Pcreate(H5P_FILE_ACCESS), context, "H5Pcreate");
  check_status(H5Pset_libver_bounds(access.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST), context,
               "H5Pset_libver_bounds");
  lock = WriterLock::acquire(path, context, existing);  // before H5F_ACC_TRUNC can empty another run's file
  struct RemoveIfNotCreated {
    const std::string& path;
    const WriterLock& lock;
    bool created = false;
    ~RemoveIfNotCreated() {
      if (!created && lock.created_file()) std::remove(path.c_str());
    }
  } cleanup{path, lock};
  errno = 0;
  const hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access.get());
  const int reason = errno;  // set by the open() inside HDF5's file driver, or by its file lock
  cleanup.created = id >= 0;
  if (id >= 0) return Handle(id, H5Fclose);
  switch (reason) {
    case ENOENT:
    case ENOTDIR:
    case EISDIR:
    case EACCES:
    case EPERM:
    case EROFS:
    case ENOSPC:
    case EDQUOT:
    case ENAMETOOLONG:
    case ELOOP:  // what open() says about the path: the system's words are the reason
      H5Eclear2(H5E_DEFAULT);
      throw RecorderError(context + ": cannot create the file: " + std::strerror(reason));
    case EAGAIN:  // == EWOULDBLOCK on Linux
      H5Eclear2(H5E_DEFAULT);
      throw RecorderError(context + ": cannot create the file: " + WriterLock::open_elsewhere_text);
    default:  // file locking unsupported (ENOSYS on some network file systems) and the rest: HDF5's own
              // account
      return checked_file(id, context, "H5Fcreate");
  }
}

Handle checked_file(hid_t id, const std::string& context, const char* call) {
  return checked(id, H5Fclose, context, call);
}
Handle checked_group(hid_t id, const std::string& context, const char* call) {
  return checked(id, H5Gclose, context, call);
}
Handle checked_dataset(hid_t id, const std::string& context, const char* call) {
  return checked(id, H5Dclose, context, call);
}
Handle checked_dataspace(hid_t id, const std::string& context, const char* call) {
  return checked(id, H5Sclose, context, call);
}
Handle checked_type(hid_t id, const std::string& context, const char* call) {
  return checked(id, H5Tclose, context, call);
}
Handle checked_attribute(hid_t id, const std::string& context, const char* call) {
  return checked(id, H5Aclose, context, call);
}
Handle checked_plist(hid_t id, const std::string& context, const char* call) {
  return checked(id, H5Pclose, context, call);
}

}  // namespace pressrig::record::h5
