// `pressrig recover FILE.h5`: makes the file of a run that was killed or crashed readable by every HDF5
// reader.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ostream>

#include "cli/commands.hpp"
#include "cli/exit_codes.hpp"
#include "cli/report_text.hpp"
#include "dem_scene/dem_run_file.hpp"
#include "protocol/json_text.hpp"
#include "record/file_layout.hpp"
#include "record/h5_read.hpp"
#include "record/open_for_write_flag.hpp"
#include "record/writer_lock.hpp"

namespace pressrig::cli {

namespace {

constexpr const char* usage_text =
    "usage: pressrig recover FILE.h5 [--force]\n"
    "Clears the open-for-write flag that a run (`run` or `dem`) leaves in its file when it is killed or\n"
    "crashes, so that HDF5 readers that do not open files with SWMR (HDFView, MATLAB's h5read, h5py's\n"
    "default) can read it; pressrig inspect and analyze read such a file as it is. Nothing else in the file\n"
    "changes: its end_status still says 'running' (pressrig inspect: INTERRUPTED), and it holds the samples\n"
    "that reached the disk. (HDF5's `h5clear -s` alone would cut such a file to where its writing began.)\n"
    "A run writing the file is refused. Its lock shows only where it was taken: not for a run writing over\n"
    "NFS or SMB, nor from another machine; make sure no such run is writing the file.\n"
    "  --force  where no lock can be seen at all (NFS, SMB, no file locks): recover all the same\n"
    "  --help   print this help\n"
    "exit codes: 0 cleared, or no flag to clear; 5 a file that cannot be read or changed (missing, not a\n"
    "pressrig run file, still being recorded, open in another program); 64 bad arguments\n";

// Why `path` cannot be read as a file, or "".
std::string unreadable_file(const std::string& path) {
  struct stat status {};
  if (::stat(path.c_str(), &status) != 0) return errno == ENOENT ? "no such file" : std::strerror(errno);
  if (!S_ISREG(status.st_mode)) return "not a regular file";
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::strerror(errno);
  ::close(fd);
  return "";
}

}  // namespace

int recover_command(const Args& args, std::ostream& out, std::ostream& err) {
  std::string path;
  bool force = false;
  for (const auto& arg : args) {
    if (arg == "--help" || arg == "-h") {
      out << usage_text;
      return exit_ok;
    }
    if (arg == "--force") {
      force = true;
      continue;
    }
    if (arg.size() > 1 && arg[0] == '-') {
      err << "pressrig recover: unknown option \"" << protocol::displayable(arg) << "\"\n\n" << usage_text;
      return exit_usage;
    }
    if (!path.empty()) {
      err << "pressrig recover: one file expected, got \"" << protocol::displayable(path) << "\" and \""
          << protocol::displayable(arg) << "\"\n\n"
          << usage_text;
      return exit_usage;
    }
    path = arg;
  }
  if (path.empty()) {
    err << "pressrig recover: missing FILE.h5\n\n" << usage_text;
    return exit_usage;
  }
  const std::string shown = protocol::displayable(path);
  if (const std::string problem = unreadable_file(path); !problem.empty()) {
    err << "pressrig recover: " << shown << ": " << problem << '\n';
    return exit_io_error;
  }
  // Under a live writer the flag is its own, and rewriting the superblock would corrupt what it writes.
  if (record::WriterLock::held_on(path)) {
    err << "pressrig recover: " << shown
        << " is still being recorded: a pressrig run is writing it, and its flag clears when that run ends\n";
    return exit_io_error;
  }
  const std::optional<record::WriteMark> mark = record::write_mark(path);
  if (!mark) {
    err << "pressrig recover: " << shown
        << ": not an HDF5 file pressrig wrote (no version 2 or 3 superblock)\n";
    return exit_io_error;
  }
  if (*mark == record::WriteMark::none) {
    out << shown << ": no open-for-write flag to clear; every HDF5 reader opens it as it is\n";
    return exit_ok;
  }
  // pressrig's runs write in SWMR mode, whose flushes leave the file consistent. A writer that was not in it
  // may have died half way through its metadata: there the flag guards a damaged file, and stays.
  if (*mark == record::WriteMark::open_for_write) {
    err << "pressrig recover: " << shown
        << ": left open by a writer that was not writing in SWMR mode, as pressrig's runs do; what it left "
           "need "
           "not be consistent, and the file is left as it is\n";
    return exit_io_error;
  }
  if (!force && !record::WriterLock::can_tell_writers_at(path)) {
    err << "pressrig recover: " << shown
        << " is on a file system where a running writer's lock cannot be seen (NFS, SMB, or no file locks), "
           "so a run still writing it cannot be told from an interrupted one; once sure that no run writes "
           "it: "
           "pressrig recover --force "
        << shell_argument(path) << '\n';
    return exit_io_error;
  }
  try {
    const std::string format = record::h5::read_format(path, shown);
    if (format != record::layout::format_name && format != dem_scene::dem_run_format) {
      err << "pressrig recover: " << shown << ": not the file of a pressrig run (format '"
          << protocol::displayable(format) << "'); left as it is\n";
      return exit_io_error;
    }
    record::clear_open_for_write(path, shown);
  } catch (const record::RecorderError& refused) {
    err << "pressrig recover: " << refused.what() << '\n';
    return exit_io_error;
  }
  out << shown
      << ": cleared the open-for-write flag its writer left; HDF5 readers open it without SWMR now. It still "
         "says end_status 'running': the run was interrupted (pressrig inspect "
      << shell_argument(path) << ")\n";
  return exit_ok;
}

}  // namespace pressrig::cli
