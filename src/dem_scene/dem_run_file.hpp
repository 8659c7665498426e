// The HDF5 file of one `pressrig dem` run (layout in docs/dem.md, "Output file"): root attributes describing
// the scene and how the run ended, /thermo (one dataset per column, each with a `units` attribute),
// /trajectories and /contacts (flat row tables).
//
// Written as the run goes, in SWMR mode, like the press's run files: a reader may follow a running file
// (h5py: File(path, "r", swmr=True)), and a run that is killed or crashes keeps every row up to the last
// flush (the same step in every table), with `end_status` still "running".
//
// Lifecycle: construct before the run (creates the file with every table empty, so an unwritable path fails
// before any step is run); hand callbacks() to dem::run_scene, which appends rows on the running thread; rows
// are gathered in memory and written and flushed in blocks: after a step's records once a second has passed
// since the last flush (a table's 4 MB at once), and at finish(); then finish() once, which writes the end
// attributes and closes the file. One thread. Errors: the constructor and finish() throw
// record::RecorderError naming the file. The callbacks do not throw into the run: a write that fails ends the
// recording, failed() becomes true (the caller should stop the run), and finish() cuts the tables back to the
// last flush, stamps the run "failed" and throws the failure.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "record/h5_handle.hpp"
#include "record/run_recorder.hpp"
#include "sim/dem/scene.hpp"

namespace pressrig::dem_scene {

inline constexpr const char* dem_run_format = "pressrig-dem-run";
// 2 (2026-12-21): written as the run goes (chunked tables, SWMR); `end_time` and `blowup_message` are
// fixed-length strings (40 and 1024 bytes), created at the start as SWMR requires.
inline constexpr std::int64_t dem_run_format_version = 2;

struct DemRunInfo {
  std::string scene_name;
  std::string scene_file;
  std::string scene_text;
  std::string scene_sha256;
  std::string software_version;
  std::string start_time;  // ISO 8601 UTC
  std::uint64_t grains = 0;
  double time_step = 0.0;      // [s]
  double rayleigh_time = 0.0;  // [s], the grains' shortest (each grain's own density)
  std::uint64_t steps_requested = 0;
  int threads = 1;
  std::string continued_from;  // the state file a continued scene starts from (absolute); "" otherwise
  // of that state, as the run that saved it recorded: its scene's SHA-256, when it was written, its step
  std::string continued_from_scene_sha256;
  std::string continued_from_written_time;
  std::uint64_t continued_from_step = 0;
};

// How a run ended, as written to the root attribute `end_status`.
inline constexpr const char* end_completed = "completed";
inline constexpr const char* end_blown_up = "blown_up";
inline constexpr const char* end_failed = "failed";
inline constexpr const char* end_aborted =
    "aborted";  // the operator interrupted it (Ctrl-C, SIGTERM, SIGHUP)

class DemRunFile {
 public:
  // `existing`: what to do with a file already at `path` (record::ExistingFile); refusing it throws
  // record::FileExistsError and leaves it as it was.
  DemRunFile(std::string path, const DemRunInfo& info,
             record::ExistingFile existing = record::ExistingFile::replace);
  DemRunFile(const DemRunFile&) = delete;
  DemRunFile& operator=(const DemRunFile&) = delete;

  // Callbacks that append rows to this file's tables; valid while the DemRunFile lives.
  dem::SceneCallbacks callbacks();
  // True once a write has failed; failure() says what failed.
  bool failed() const { return !failure_.empty(); }
  const std::string& failure() const { return failure_; }
  // Flushes, writes the end status, blow-up step and message (empty when none), steps done and end time, and
  // closes the file. After a failed write the status is "failed", the message the failure, and it throws.
  void finish(const dem::SceneResult& result, const std::string& end_status, const std::string& end_time);

  const std::string& path() const { return path_; }
  // Whether the file this writes is still the one at path() (not removed, renamed or replaced): only then do
  // its flushed rows stay there after a failure.
  bool still_at_path() const { return lock_.names_the_file_at(path_); }

 private:
  // One growing dataset of a table: `width` values of `memory_type` (`value_bytes` each) per row, and the
  // rows recorded since the last write, which go to the file in one block.
  struct Column {
    record::h5::Handle dataset;
    hid_t memory_type;
    hsize_t width;
    std::size_t value_bytes;
    std::vector<unsigned char> pending;
  };
  struct Table {
    std::vector<Column> columns;
    std::uint64_t rows = 0;          // in the file
    std::uint64_t pending_rows = 0;  // in the columns' `pending`
    std::uint64_t durable_rows = 0;  // rows at the last successful flush
  };

  template <class Write>
  void record(Write&& write);  // runs a table append unless recording has failed; keeps its failure
  // Everything the new file holds before its first row, ending in SWMR mode.
  void write_layout(const DemRunInfo& info, const std::string& context);
  void append(Table& table, std::size_t rows, const std::vector<const void*>& column_data);
  void write_rows(Table& table, std::size_t rows, const std::vector<const void*>& column_data);
  void write_pending(Table& table);
  void flush_if_due();
  void flush();

  std::string path_;
  record::WriterLock lock_;  // before file_: released after the file is closed
  record::h5::Handle file_;
  Table thermo_, trajectories_, contacts_;
  std::chrono::steady_clock::time_point last_flush_;
  bool unflushed_ = false;  // rows appended since the last flush
  std::string failure_;
};

// Current UTC time as "2026-12-15T00:42:22Z".
std::string utc_now_iso8601();

}  // namespace pressrig::dem_scene
