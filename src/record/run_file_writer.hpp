// Private to pressrig_record: the HDF5 side of RunRecorder, with no threads of its own.
//
// Lifecycle: create() makes the file and every object of the layout, writes the run attributes, /sample and
// /plan, and switches the file to SWMR write mode; append() and flush() then extend /data and /events; finish()
// stamps the end attributes and closes the file. Threading: create() runs on the producer's thread, then the
// recorder's writer thread alone calls append()/flush(), then (after joining it) finish() runs on the producer's
// thread again. Only create() throws (RecorderError naming the path and the HDF5 call); the others return false
// with the reason in `error`, since they run inside the writer loop.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "protocol/stage_plan.hpp"
#include "record/file_layout.hpp"
#include "record/h5_handle.hpp"
#include "record/run_recorder.hpp"
#include "record/sample_handoff.hpp"

namespace pressrig::record {

class RunFileWriter {
 public:
  static std::unique_ptr<RunFileWriter> create(const std::string& path, const protocol::StagePlan& plan,
                                               const RunMetadata& meta, ExistingFile existing);

  // Appends rows [first, first + count) of `block`.
  bool append(const SampleBlock& block, std::size_t first, std::size_t count, std::string& error);
  bool append(const std::vector<RunEvent>& events, std::string& error);
  // Makes everything appended so far visible to SWMR readers and durable against a crash of this process.
  bool flush(std::string& error);
  // After a failed append or flush (`recording_failed`), cuts the datasets back to the rows the last successful
  // flush made durable, and makes sure the file is as long as HDF5's allocation so it can be opened again.
  bool finish(const std::string& end_status, const std::string& end_message, const std::string& end_time_utc,
              bool recording_failed, std::string& error);

  std::uint64_t rows() const { return rows_; }
  std::uint64_t durable_rows() const { return durable_rows_; }  // at the last successful flush
  // After close(): the file was renamed, or moved aside, while it was written; its rows are in it, elsewhere.
  bool moved() const { return moved_; }
  // After close(): the file was removed while it was written, and its rows with it.
  bool removed() const { return removed_; }

 private:
  explicit RunFileWriter(std::string path) : path_(std::move(path)) {}
  // Everything a new file holds before its first sample, ending in SWMR mode.
  void write_layout(const protocol::StagePlan& plan, const RunMetadata& meta, const std::string& context);
  // After write_layout threw: closes the file and removes it, when the path still names it.
  void discard_new_file();
  void append_columns(const SampleBlock& block, std::size_t first, std::size_t count);
  void append_event_rows(const std::vector<RunEvent>& events);
  void cut_to_durable_rows(std::string& error);
  void write_end_attributes(const std::string& end_status, const std::string& end_message,
                            const std::string& end_time_utc);

  std::string path_;
  WriterLock lock_;  // before file_: released after the file is closed
  h5::Handle file_;
  std::array<h5::Handle, layout::column_count> columns_;
  h5::Handle events_;
  std::uint64_t rows_ = 0;
  std::uint64_t event_rows_ = 0;
  std::uint64_t durable_rows_ = 0;  // rows_ and event_rows_ at the last successful flush
  bool moved_ = false;
  bool removed_ = false;
  std::uint64_t durable_event_rows_ = 0;
};

}  // namespace pressrig::record
