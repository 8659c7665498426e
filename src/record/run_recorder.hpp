// RunRecorder: writes one run to one HDF5 file (layout in docs/file-format.md).
//
// Lifecycle: create() makes the file, every dataset and the run attributes, then switches the file to SWMR
// write mode, so readers may open it from then on; append() and add_event() queue records; finish() drains the
// queue, closes SWMR mode and stamps the end status. Destroying an unfinished recorder finishes it with
// status "failed" so no sample that reached it is lost.
//
// Threading: one producer thread (the engine's) calls every method. A writer thread owned by the recorder takes
// records from a bounded queue, appends them in blocks and flushes at least once per second. append() blocks
// only when the queue is full (the disk is slower than the run); it never throws. create() throws
// RecorderError naming the file and what failed.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "protocol/stage_plan.hpp"

namespace pressrig::record {

class RecorderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What create() does with a file already at its path: replace it (`--overwrite`), or refuse it. A caller that
// checked the path first must still refuse, since another run may have created the file meanwhile.
enum class ExistingFile { replace, refuse };

// create() found a file at the path and was told to refuse it.
class FileExistsError : public RecorderError {
 public:
  using RecorderError::RecorderError;
};

// One recorded sample, SI. `stress` is load / sample area, computed by the engine.
struct RecordedSample {
  double time = 0.0;      // s, frame clock
  double position = 0.0;  // m
  double load = 0.0;      // N
  double stress = 0.0;    // Pa
  double strain = 0.0;    // 1
  double setpoint = 0.0;  // SI unit of the stage's control mode (see /plan control)
  std::uint32_t stage = 0;
  std::uint64_t sequence = 0;  // the frame's sequence number
};

// Kinds of run event; names as written in the file's events table.
enum class EventKind : std::uint8_t {
  run_start,
  stage_start,
  stage_end,
  limit_trip,   // software limit (engine) or a frame limit detector
  abort,        // operator interrupt
  pause,        // operator pause: the press holds the running stage
  resume,       // the operator's pause withdrawn: the stage goes on
  press_event,  // anything else the frame reported (specimen break, watchdog...)
  error,
  run_end,
};

struct RunEvent {
  double time = 0.0;  // s, frame clock
  EventKind kind = EventKind::error;
  std::int32_t stage = -1;  // -1 when not tied to a stage
  std::string message;      // truncated to 255 bytes in the file
};

// Run attributes written at create().
struct RunMetadata {
  std::string software_version;
  std::string start_time_utc;  // ISO 8601, e.g. 2026-12-14T23:17:57Z
  std::string press;           // Press::description()
  std::string press_uri;       // "sim", "tcp://..."
  std::string specimen_model;  // "elastic", "granular", "" for hardware
  // The embedded simulated press's: a frame on the wire has its own, which this host cannot know (pressrig's
  // simulated frame names its specimen and seed in `press`). Not written when empty.
  std::optional<std::uint64_t> seed;
  std::string speed;  // "max", "realtime", "10x"
  // The embedded simulated specimen's parameters: every one in effect, "NAME=VALUE UNIT" per line (SI), and
  // the --specimen-param overrides among them, "NAME=VALUE" per line. Not written when specimen_model is
  // empty.
  std::string specimen_parameters;
  std::string specimen_overrides;
};

enum class EndStatus : std::uint8_t { completed, aborted, limit_tripped, failed };

std::string to_string(EventKind);
std::string to_string(EndStatus);

class RunRecorder {
 public:
  static std::unique_ptr<RunRecorder> create(const std::string& path, const protocol::StagePlan& plan,
                                             const RunMetadata& meta,
                                             ExistingFile existing = ExistingFile::replace);
  virtual ~RunRecorder() = default;

  virtual void append(const RecordedSample& sample) = 0;
  virtual void add_event(const RunEvent& event) = 0;
  // Returns false (and says why in `error`) if the file could not be completed; samples written so far stay.
  virtual bool finish(EndStatus status, const std::string& message, std::string& error) = 0;

  // Called once from inside finish(), on the run's thread, when the samples still queued then have not all
  // reached the file within `after`: a disk slower than the run may hold the end of a run for many seconds
  // (34 s at 200 ms a write, measured), which the operator should hear of. Its argument is how many samples
  // the file did not yet hold for sure then (those after its last flush). Set before finish(); none by
  // default.
  virtual void on_slow_finish(std::function<void(std::uint64_t samples_left)> notice,
                              std::chrono::milliseconds after) = 0;

  // Empty while the file is being written; once a write has failed (a full disk), what failed. Safe from any
  // thread: the run's thread asks, so that it can end the run instead of running on unrecorded.
  virtual std::string write_failure() const = 0;

  virtual std::uint64_t samples_written() const = 0;
  // After finish(): the samples the file holds, which after a write error are those of its last flush.
  virtual std::uint64_t samples_in_file() const = 0;
  // After finish(): the file was renamed, or moved aside for another at its path, while it was written; it
  // holds samples_in_file() under whatever name it has now, not at the path it was created at.
  virtual bool file_moved() const = 0;
  // After finish(): the file was removed (rm) while it was written; no file holds its samples.
  virtual bool file_removed() const = 0;
};

}  // namespace pressrig::record
