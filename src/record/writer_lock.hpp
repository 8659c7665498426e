// One writer per run file. HDF5 locks a file while it is open, but a SWMR writer drops that lock (so readers
// can follow the run), and a second `--overwrite` run onto the same path would then truncate the first run's
// file under it. A WriterLock is an open-file-description lock (fcntl F_OFD_SETLK) on the whole file, which
// HDF5's own flock() neither takes nor releases, and which readers never ask for. Not on NFS or SMB, where
// the kernel emulates flock() with byte-range locks that would collide with it: there HDF5's lock is all.
// acquire() also refuses a file already there that a viewer holds HDF5's flock() on (on every file system),
// asking for that lock and letting it go at once, before H5Fcreate's open(O_TRUNC) could empty the file.
//
// Lifecycle: acquire() opens (creating if needed) and locks the path, before the file is created; the lock is
// held until the WriterLock is destroyed, so a writer declares it before its HDF5 file handle. Threading:
// owned by the thread that creates the file; it does nothing after acquire().
#pragma once

#include <string>

#include "record/run_recorder.hpp"

namespace pressrig::record {

class WriterLock {
 public:
  WriterLock() = default;
  WriterLock(const WriterLock&) = delete;
  WriterLock& operator=(const WriterLock&) = delete;
  WriterLock(WriterLock&& other) noexcept;
  WriterLock& operator=(WriterLock&& other) noexcept;
  ~WriterLock();

  // Throws RecorderError "<context>: cannot create the file: <reason>" when the path cannot be opened for
  // writing (the system's reason), is no regular file (a writer that failed on it would remove the node),
  // another writer holds it, or a file already there is open in another program with HDF5's lock (so that
  // replacing it cannot empty it first). File systems without such locks (ENOLCK, EINVAL) are written
  // unlocked, as before. With ExistingFile::refuse, a file already at `path` throws FileExistsError instead.
  static WriterLock acquire(const std::string& path, const std::string& context,
                            ExistingFile existing = ExistingFile::replace);

  // Whether acquire() created the file (an empty one): a writer whose creation then fails removes it, so that
  // a failed attempt does not leave a file a later run would refuse to overwrite.
  bool created_file() const { return created_; }

  // Whether `path` still names the file acquire() opened. One removed or replaced while it was written (rm,
  // mv) took the run's samples with it, and the run must not say they were recorded there. True when unknown.
  bool names_the_file_at(const std::string& path) const;

  // Whether the file acquire() opened still has a name somewhere (false once it was removed). True when
  // unknown.
  bool file_still_linked() const;

  // The words for a path that is a device, a pipe or a socket, which acquire() refuses.
  static constexpr const char* not_regular_text = "it is not a regular file (a device, a pipe or a socket)";
  // The words for a path held_on() finds held, as acquire() refuses it.
  static constexpr const char* another_writer_text =
      "another pressrig run is writing it (write to a new file, or wait until that run has ended)";
  // The words for a file that another program has open with HDF5's lock (a viewer), which acquire() refuses
  // to replace, as H5Fcreate would.
  static constexpr const char* open_elsewhere_text =
      "another program has it open (HDF5 locks a file while it is open; close the viewer, or write to a new "
      "file)";

  // Why acquire() would now refuse to replace the file at `path` (not_regular_text, another_writer_text,
  // open_elsewhere_text, or the system's reason it cannot be opened for writing), or empty (no file there,
  // or nothing holds it). Asked before a run reaches for its press or builds its
  // scene, so that the operator hears of a viewer before the frame is configured and armed. It changes
  // nothing, and acquire() asks again: either may start or end in between.
  static std::string replace_refusal(const std::string& path);

  // Whether a writer (this lock, in another process or open) holds `path` now: a file that says `running`
  // is then still being recorded, not interrupted. False when unknown (no such locks, unreadable).
  static bool held_on(const std::string& path);
  // Whether held_on() can tell at `path`: not on NFS or SMB, where acquire() takes no lock, nor on a file
  // system without such locks. False when the file cannot be opened.
  static bool can_tell_writers_at(const std::string& path);

  // "<context>: the file was removed or replaced while it was written; ..." when it was, else empty.
  std::string replaced_file_message(const std::string& path, const std::string& context) const;

 private:
  int fd_ = -1;
  bool created_ = false;
};

}  // namespace pressrig::record
