// Numbers in the reports of `pressrig inspect`, for press runs and DEM runs alike: six significant digits
// with the unit written out, and integer attributes read back from the decimal text the run-file readers
// give. Stateless; any thread.
#pragma once

#include <charconv>
#include <cstdio>
#include <string>

namespace pressrig::cli {

inline std::string plain_number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

inline std::string number(double value, const char* unit) { return plain_number(value) + " " + unit; }

// The end status `inspect` shows for a file that still says `running`: one a live run writes (its writer lock
// held, record::WriterLock::held_on) or one whose writer died. `held` names what the file holds: "samples",
// "rows".
inline std::string running_file_status(bool being_recorded, const std::string& held) {
  if (being_recorded)
    return "RECORDING: end_status is 'running' and a process holds the file's writer lock - the run is still "
           "being recorded; the " +
           held + " below are what it has flushed so far";
  return "INTERRUPTED: end_status is still 'running' - the run never finished this file (the process crashed "
         "or was killed); the " +
         held + " below are what reached the disk";
}

// `path` as a shell takes it back: as it is when plain, else in single quotes, a quote in it as '\''.
inline std::string shell_argument(const std::string& path) {
  constexpr const char* plain_characters =
      "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_./+-=:@%,";
  if (!path.empty() && path.find_first_not_of(plain_characters) == std::string::npos) return path;
  std::string quoted = "'";
  for (const char c : path) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// What stderr says of an interrupted run's file, `marked` when its superblock still says its SWMR writer has
// it open (record::write_mark), which HDF5 readers other than pressrig's refuse and `pressrig recover`
// clears.
inline std::string interrupted_run_note(const std::string& path, bool marked) {
  std::string note = "pressrig inspect: '" + path + "' is an interrupted run";
  if (marked)
    note +=
        "; HDF5 readers that open files without SWMR (HDFView, MATLAB's h5read, h5py's default) refuse it "
        "until `pressrig recover " +
        shell_argument(path) + "` clears the flag its writer left";
  return note + "\n";
}

// 0 when `text` is empty or not a number.
template <typename Integer>
Integer integer_from_text(const std::string& text) {
  Integer value = 0;
  std::from_chars(text.data(), text.data() + text.size(), value);
  return value;
}

}  // namespace pressrig::cli
