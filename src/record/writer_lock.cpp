#include "record/writer_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/vfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "record/run_recorder.hpp"

namespace pressrig::record {

namespace {

bool is_network_file_system(long type) {
  constexpr long nfs = 0x6969, smb = 0x517B, cifs = 0xFF534D42L, smb2 = 0xFE534D42L;
  const long magic = type & 0xFFFFFFFFL;  // f_type is signed on some platforms: compare the 32-bit magic
  return magic == nfs || magic == smb || magic == cifs || magic == smb2;
}

// Whether another open file description holds a writer's lock on `fd`'s file.
bool writer_lock_held(int fd) {
  struct flock probe {};
  probe.l_type = F_RDLCK;  // would a reader's lock conflict with a writer's?
  probe.l_whence = SEEK_SET;
  return ::fcntl(fd, F_OFD_GETLK, &probe) == 0 && probe.l_type != F_UNLCK;
}

// Whether another program holds HDF5's flock() on `fd`'s file (a viewer has it open). Asks for the lock and
// lets it go at once: it must not be held when HDF5 takes its own on another descriptor.
bool hdf5_lock_held(int fd) {
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0)
    return errno == EWOULDBLOCK || errno == EACCES;  // (EACCES: a conflict as CIFS may report it)
  ::flock(fd, LOCK_UN);
  return false;
}

// Opens a file already at `path` for writing. O_NONBLOCK and O_NOCTTY: a FIFO or a serial line there must
// neither hold the open nor become this process's terminal before it is refused. A lease (Samba's oplocks,
// knfsd's delegations) makes a non-blocking open fail with EWOULDBLOCK where a blocking one waits for its
// holder to give it up, as the open without these flags did: that one is tried then (an O_RDWR open of a FIFO
// never fails so).
int open_existing_for_writing(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd >= 0 || errno != EWOULDBLOCK) return fd;
  return ::open(path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
}

bool on_network_file_system(int fd) {
  struct statfs where {};
  return ::fstatfs(fd, &where) == 0 && is_network_file_system(where.f_type);
}

}  // namespace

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

WriterLock WriterLock::acquire(const std::string& path, const std::string& context, ExistingFile existing) {
  WriterLock lock;
  lock.fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  lock.created_ = lock.fd_ >= 0;
  if (lock.fd_ < 0 && errno == EEXIST && existing == ExistingFile::refuse)
    throw FileExistsError(context + ": exists (use --overwrite to replace it)");
  if (lock.fd_ < 0 && errno == EEXIST) lock.fd_ = open_existing_for_writing(path);
  if (lock.fd_ < 0) throw RecorderError(context + ": cannot create the file: " + std::strerror(errno));
  if (struct stat opened{}; ::fstat(lock.fd_, &opened) == 0 && !S_ISREG(opened.st_mode))
    throw RecorderError(context + ": cannot create the file: " + not_regular_text);  // (the fd closes)
  // On NFS and SMB the kernel emulates flock() with byte-range locks, so this lock would refuse HDF5's own
  // flock() on the file: there the file is written as before, with HDF5's lock only. Elsewhere a file system
  // without such locks is written unlocked, as HDF5 itself would write it.
  if (!on_network_file_system(lock.fd_)) {
    struct flock whole_file {};
    whole_file.l_type = F_WRLCK;
    whole_file.l_whence = SEEK_SET;  // l_start 0, l_len 0: every byte, however long the file grows
    if (::fcntl(lock.fd_, F_OFD_SETLK, &whole_file) != 0 && (errno == EAGAIN || errno == EACCES))
      throw RecorderError(context + ": cannot create the file: " + another_writer_text);
  }
  // A viewer that has the file open (h5py, HDFView) holds HDF5's flock() on it, which H5Fcreate meets only
  // after its open(O_TRUNC) has emptied the file: the finished run was lost, and the refusal said it was
  // not. So ask first, and let go at once, since HDF5's own flock() on its descriptor would meet this one.
  // A viewer that opens the file between this and H5Fcreate's flock (microseconds) is not seen; nor is one
  // run with HDF5_USE_FILE_LOCKING=FALSE. On NFS and SMB the kernel's emulated flock() sees other clients'.
  if (!lock.created_ && hdf5_lock_held(lock.fd_))
    throw RecorderError(context + ": cannot create the file: " + open_elsewhere_text);
  return lock;
}

std::string WriterLock::replace_refusal(const std::string& path) {
  // Not held by a FIFO, as held_on() is not. Open for writing, as acquire() will: NFS refuses flock(LOCK_EX)
  // on a read-only descriptor (EBADF), which would pass every viewer. One that cannot be opened so is refused
  // as acquire() would refuse it, unless there is no file yet.
  const int fd = open_existing_for_writing(path);
  if (fd < 0) return errno == ENOENT ? std::string() : std::string(std::strerror(errno));
  std::string refusal;
  if (struct stat opened{}; ::fstat(fd, &opened) == 0 && !S_ISREG(opened.st_mode))
    refusal = not_regular_text;
  else if (!on_network_file_system(fd) && writer_lock_held(fd))
    refusal = another_writer_text;
  else if (hdf5_lock_held(fd))
    refusal = open_elsewhere_text;
  ::close(fd);
  return refusal;
}

bool WriterLock::held_on(const std::string& path) {
  // Not blocking: a FIFO at the path (a --state-out made with mkfifo) held the probe's open for ever, and an
  // interrupt only restarted it.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return false;
  const bool held = writer_lock_held(fd);
  ::close(fd);
  return held;
}

bool WriterLock::can_tell_writers_at(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) return false;
  struct flock probe {};
  probe.l_type = F_RDLCK;
  probe.l_whence = SEEK_SET;
  const bool can = !on_network_file_system(fd) && ::fcntl(fd, F_OFD_GETLK, &probe) == 0;
  ::close(fd);
  return can;
}

bool WriterLock::file_still_linked() const {
  struct stat opened {};
  if (fd_ < 0 || ::fstat(fd_, &opened) != 0) return true;
  return opened.st_nlink > 0;
}

bool WriterLock::names_the_file_at(const std::string& path) const {
  struct stat opened {
  }, named{};
  if (fd_ < 0 || ::fstat(fd_, &opened) != 0) return true;
  return ::stat(path.c_str(), &named) == 0 && named.st_dev == opened.st_dev && named.st_ino == opened.st_ino;
}

std::string WriterLock::replaced_file_message(const std::string& path, const std::string& context) const {
  if (names_the_file_at(path)) return {};
  // Still linked somewhere (renamed, or moved aside for another file at its path): what was recorded is in
  // it, under whatever name it has now. Unlinked: it went with the file.
  struct stat opened {};
  if (fd_ >= 0 && ::fstat(fd_, &opened) == 0 && opened.st_nlink > 0)
    return context +
           ": the file was renamed, or another file put at its path, while it was written; what was recorded "
           "is in the file under its new name (inode " +
           std::to_string(opened.st_ino) + "), not at " + path;
  return context + ": the file was removed or replaced while it was written; what was recorded is not at " +
         path;
}

}  // namespace pressrig::record
