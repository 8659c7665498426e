// `pressrig recover FILE.h5`: makes the file of a run that was killed or crashed readable by every HDF5
// reader.
#include <filesystem>
#include <ostream>

#include "cli/commands.hpp"
#include "cli/exit_codes.hpp"
#include "protocol/json_text.hpp"
#include "record/open_for_write_flag.hpp"
#include "record/writer_lock.hpp"

namespace pressrig::cli {

namespace {

constexpr const char* usage_text =
    "usage: pressrig recover FILE.h5\n"
    "Clears the open-for-write flag that a run (`run` or `dem`) leaves in its file when it is killed or\n"
    "crashes, so that HDF5 readers that do not open files with SWMR (HDFView, MATLAB's h5read, h5py's\n"
    "default) can read it; pressrig inspect and analyze read such a file as it is. Nothing else in the file\n"
    "changes: its end_status still says 'running' (pressrig inspect: INTERRUPTED), and it holds the samples\n"
    "that reached the disk. (HDF5's `h5clear -s` alone would cut such a file to where its writing began.)\n"
    "  --help   print this help\n"
    "exit codes: 0 cleared, or no flag to clear; 5 a file that cannot be read or changed (missing, not an\n"
    "HDF5 file, still being recorded, open in another program); 64 bad arguments\n";

}  // namespace

int recover_command(const Args& args, std::ostream& out, std::ostream& err) {
  std::string path;
  for (const auto& arg : args) {
    if (arg == "--help" || arg == "-h") {
      out << usage_text;
      return exit_ok;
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
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    err << "pressrig recover: " << shown << ": "
        << (std::filesystem::exists(path, error) ? "not a regular file" : "no such file") << '\n';
    return exit_io_error;
  }
  // Under a live writer the flag is its own, and rewriting the superblock would corrupt what it writes.
  if (record::WriterLock::held_on(path)) {
    err << "pressrig recover: " << shown << " is still being recorded ("
        << record::WriterLock::another_writer_text << "); its flag clears when that run ends\n";
    return exit_io_error;
  }
  const std::optional<bool> marked = record::marked_open_for_write(path);
  if (!marked) {
    err << "pressrig recover: " << shown
        << ": not an HDF5 file pressrig wrote (no version 2 or 3 superblock at its start)\n";
    return exit_io_error;
  }
  if (!*marked) {
    out << shown << ": no open-for-write flag to clear; every HDF5 reader opens it as it is\n";
    return exit_ok;
  }
  try {
    record::clear_open_for_write(path, shown);
  } catch (const record::RecorderError& refused) {
    err << "pressrig recover: " << refused.what() << '\n';
    return exit_io_error;
  }
  out << shown
      << ": cleared the open-for-write flag its writer left; HDF5 readers open it without SWMR now. It still "
         "says end_status 'running': the run was interrupted (pressrig inspect "
      << shown << ")\n";
  return exit_ok;
}

}  // namespace pressrig::cli
