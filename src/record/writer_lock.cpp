#include "record/writer_lock.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "record/run_recorder.hpp"

namespace pressrig::record {

WriterLock::WriterLock(WriterLock&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), created_(std::exchange(other.created_, false)) {}

WriterLock& WriterLock::operator=(WriterLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    created_ = std::exchange(other.created_, false);
  }
  return *this;
}

WriterLock::~WriterLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock
}

WriterLock WriterLock::acquire(const std::string& path, const std::string& context) {
  WriterLock lock;
  lock.fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  lock.created_ = lock.fd_ >= 0;
  if (lock.fd_ < 0 && errno == EEXIST) lock.fd_ = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (lock.fd_ < 0) throw RecorderError(context + ": cannot create the file: " + std::strerror(errno));
  struct flock whole_file {};
  whole_file.l_type = F_WRLCK;
  whole_file.l_whence = SEEK_SET;  // l_start 0, l_len 0: every byte, however long the file grows
  if (::fcntl(lock.fd_, F_OFD_SETLK, &whole_file) == 0) return lock;
  if (errno == EAGAIN || errno == EACCES)
    throw RecorderError(context +
                        ": cannot create the file: another pressrig run is writing it (write to a new file, "
                        "or wait until that run has ended)");
  return lock;  // no such locks on this file system: unlocked, as HDF5 itself would be
}

}  // namespace pressrig::record
