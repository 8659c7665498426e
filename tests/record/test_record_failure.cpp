#include <gtest/gtest.h>
#include <hdf5.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>
#include <tuple>
#include <vector>

#include "record/file_layout.hpp"
#include "record/run_file.hpp"
#include "record/run_file_writer.hpp"
#include "record/sample_handoff.hpp"
#include "record_fixtures.hpp"

namespace pressrig::record {
namespace {

using testing::ScratchDirectory;
using testing::synthetic_sample;

constexpr std::uint64_t samples = 400'000;             // 22 MB of samples against a 4 MB cap
constexpr std::uint64_t flushed_before_full = 20'000;  // 1.1 MB
constexpr int finish_reported_failure = 0;             // exit codes of the child
constexpr int finish_claimed_success = 10;
constexpr int create_failed = 11;

// A disk that fills up mid-run, in a child process: the file size is capped (RLIMIT_FSIZE) right after
// create(), so the writer's HDF5 writes start failing while the run keeps appending. With `room_at_finish`
// the cap is lifted before finish(), as if space had been freed. The child writes finish()'s error message to
// `error_path`.
int record_onto_a_full_disk(const std::string& path, const std::string& error_path, bool room_at_finish) {
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    signal(SIGXFSZ, SIG_IGN);  // writes past the cap fail with EFBIG instead of killing the process
    try {
      auto recorder = RunRecorder::create(path, testing::compaction_plan(), testing::run_metadata());
      const rlimit cap{4'000'000, RLIM_INFINITY};
      setrlimit(RLIMIT_FSIZE, &cap);
      // The first samples fit under the cap and are flushed (the recorder flushes every 0.25 s) before the
      // rest.
      // Waited for by what the writer reports, not by a fixed sleep that a loaded machine can outrun.
      const auto until = [](const auto& done) {
        for (int waited = 0; waited < 3000 && !done(); ++waited)
          std::this_thread::sleep_for(std::chrono::milliseconds(10));
      };
      for (std::uint64_t i = 0; i < flushed_before_full; ++i) recorder->append(synthetic_sample(i));
      until([&] { return recorder->samples_written() >= flushed_before_full; });
      std::this_thread::sleep_for(std::chrono::milliseconds(600));  // two flush intervals past their write
      for (std::uint64_t i = flushed_before_full; i < samples; ++i) recorder->append(synthetic_sample(i));
      // append() returns once the rest is queued, not written: HDF5's chunk caches alone hold about 8 MB.
      // The writer must meet the cap before any lift.
      until([&] { return !recorder->write_failure().empty(); });
      if (room_at_finish) {
        const rlimit lifted{RLIM_INFINITY, RLIM_INFINITY};
        setrlimit(RLIMIT_FSIZE, &lifted);
      }
      std::string error;
      const bool ok = recorder->finish(EndStatus::completed, "all stages done", error);
      const rlimit lifted{RLIM_INFINITY, RLIM_INFINITY};
      setrlimit(RLIMIT_FSIZE, &lifted);
      std::ofstream(error_path) << error;
      _exit(!ok && !error.empty() ? finish_reported_failure : finish_claimed_success);
    } catch (...) {
      _exit(create_failed);
    }
  }
  int status = 0;
  if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

std::string read_text(const std::string& path) {
  std::ostringstream text;
  text << std::ifstream(path).rdbuf();
  return text.str();
}

void expect_failed_run_with_consistent_prefix(const std::string& path) {
  const RunFile run = RunFile::open(path);
  EXPECT_EQ(run.attribute("end_status"), "failed");
  EXPECT_EQ(
      run.attribute("end_message").rfind("recording failed (run ended completed: all stages done): ", 0), 0u)
      << run.attribute("end_message");
  EXPECT_GE(run.samples().size(), flushed_before_full);
  EXPECT_LT(run.samples().size(), samples);
  for (std::size_t row = 0; row < run.samples().size(); ++row) {
    ASSERT_EQ(run.samples().sequence[row], synthetic_sample(row).sequence) << "row " << row;
    ASSERT_EQ(run.samples().time[row], synthetic_sample(row).time) << "row " << row;
  }
}

TEST(RunRecorderFailure, AFullDiskMakesFinishFailAndKeepsTheFlushedSamplesReadable) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("full.h5");
  ASSERT_EQ(record_onto_a_full_disk(path, scratch.file("error.txt"), true), finish_reported_failure);
  EXPECT_NE(read_text(scratch.file("error.txt")).find(path), std::string::npos);
  expect_failed_run_with_consistent_prefix(path);
}

TEST(RunRecorderFailure, ADiskStillFullAtFinishIsReportedWithTheRepairThatMakesTheFileReadable) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("still-full.h5");
  ASSERT_EQ(record_onto_a_full_disk(path, scratch.file("error.txt"), false), finish_reported_failure);
  const std::string error = read_text(scratch.file("error.txt"));
  // "truncate -s SIZE": parsed by hand, since std::regex draws GCC 12's false -Wmaybe-uninitialized under the
  // sanitizers
  const std::size_t at = error.find("truncate -s ");
  ASSERT_NE(at, std::string::npos) << error;
  const std::size_t digits = at + std::string("truncate -s ").size();
  const std::string size = error.substr(digits, error.find_first_not_of("0123456789", digits) - digits);
  ASSERT_FALSE(size.empty()) << error;
  const std::string repair = "truncate -s " + size;
  try {
    RunFile::open(path);
    FAIL() << "opened a truncated file";
  } catch (const RecorderError& failure) {
    EXPECT_NE(std::string(failure.what()).find(repair), std::string::npos) << failure.what();
  }

  std::filesystem::resize_file(path, std::stoull(size));  // the repair the message asks for
  expect_failed_run_with_consistent_prefix(path);
}

// A flush whose samples went out but whose events could not (the disk filled on the events' new chunk): the
// samples it flushed are durable and stay in the file; until 2026-12-25 the run was cut back to the flush
// before, at full speed every sample of it (0 of 1046). In a child, with the file size capped at what the
// first flush allocated, so that only a new chunk can fail: the second flush's samples go into the chunks the
// first one allocated, its events need one more chunk.
TEST(RunRecorderFailure, AFlushWhoseEventsFailKeepsTheSamplesItFlushed) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("events-full.h5");
  constexpr std::size_t first_rows = 10, second_rows = 20;
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    signal(SIGXFSZ, SIG_IGN);
    int code = 20;
    try {
      auto writer = RunFileWriter::create(path, testing::compaction_plan(), testing::run_metadata(),
                                          ExistingFile::replace);
      SampleBlock block(first_rows + second_rows);
      for (std::size_t i = 0; i < first_rows + second_rows; ++i) block.push(synthetic_sample(i));
      std::string error;
      const std::vector<RunEvent> one{{0.0, EventKind::run_start, -1, "run started"}};
      const bool first =
          writer->append(block, 0, first_rows, error) && writer->append(one, error) && writer->flush(error);
      const rlimit cap{static_cast<rlim_t>(std::filesystem::file_size(path)), RLIM_INFINITY};
      setrlimit(RLIMIT_FSIZE, &cap);
      const std::vector<RunEvent> many(2 * layout::event_chunk_rows,
                                       RunEvent{0.1, EventKind::press_event, 0, "x"});
      const bool samples_in = writer->append(block, first_rows, second_rows, error);
      const bool events_in = writer->append(many, error) && writer->flush(error);
      const rlimit lifted{RLIM_INFINITY, RLIM_INFINITY};
      setrlimit(RLIMIT_FSIZE, &lifted);
      std::string finish_error;
      writer->finish("failed", "recording failed", "now", true, finish_error);
      // 0: the case asked for (the events' flush failed, the samples' did not)
      code = !first                                         ? 21
             : !samples_in                                  ? 22
             : events_in                                    ? 23
             : error.find("'/events'") == std::string::npos ? 24
                                                            : 0;
    } catch (...) {
      code = 25;
    }
    _exit(code);
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0) << "the child did not meet the case (see its codes)";
  const RunFile run = RunFile::open(path);
  EXPECT_EQ(run.samples().size(), first_rows + second_rows);
  EXPECT_EQ(run.events().size(), 1u);
}

// A completed run of 100 samples, for the corruption tests to damage.
void write_completed_run_of_100_samples(const std::string& path) {
  auto recorder = RunRecorder::create(path, testing::compaction_plan(), testing::run_metadata());
  for (std::uint64_t i = 0; i < 100; ++i) recorder->append(synthetic_sample(i));
  std::string error;
  ASSERT_TRUE(recorder->finish(EndStatus::completed, "", error)) << error;
}

// Told to refuse an existing file, create() leaves it as it was: a run that checked the path, then spent
// seconds opening its press while another run wrote a file there, replaced that run's file until 2026-12-25.
TEST(RunRecorderFailure, CreateToldToRefuseAnExistingFileLeavesIt) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("taken.h5");
  write_completed_run_of_100_samples(path);
  try {
    RunRecorder::create(path, testing::compaction_plan(), testing::run_metadata(), ExistingFile::refuse);
    FAIL() << "created over an existing file";
  } catch (const FileExistsError& failure) {
    EXPECT_NE(std::string(failure.what()).find("exists"), std::string::npos) << failure.what();
  }
  EXPECT_EQ(RunFile::open(path).samples().size(), 100u);
  auto replaced = RunRecorder::create(path, testing::compaction_plan(), testing::run_metadata());
  std::string error;
  ASSERT_TRUE(replaced->finish(EndStatus::completed, "", error)) << error;
  EXPECT_EQ(RunFile::open(path).samples().size(), 0u);  // ExistingFile::replace, the default: --overwrite
}

// A viewer (h5py, HDFView) has last run's file open when the operator runs again with --overwrite. HDF5's
// H5Fcreate meets the viewer's lock only after its open(O_TRUNC): until 2026-12-25 the run was refused, and
// the finished file it "left" was 0 bytes. The refusal must leave the file whole.
TEST(RunRecorderFailure, ReplacingAFileAViewerHasOpenIsRefusedAndLeavesItWhole) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("viewed.h5");
  write_completed_run_of_100_samples(path);
  const auto size_before = std::filesystem::file_size(path);
  // What HDF5 holds in a viewer's process while the file is open: flock() on its own descriptor. (An
  // H5Fopen in this process would not do: HDF5 knows its own open files and refuses before opening.)
  const int viewer = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  ASSERT_GE(viewer, 0);
  ASSERT_EQ(::flock(viewer, LOCK_SH | LOCK_NB), 0);
  try {
    RunRecorder::create(path, testing::compaction_plan(), testing::run_metadata());
    FAIL() << "replaced a file a viewer has open";
  } catch (const RecorderError& refused) {
    EXPECT_NE(std::string(refused.what()).find("another program has it open"), std::string::npos)
        << refused.what();
  }
  ::close(viewer);
  EXPECT_EQ(std::filesystem::file_size(path), size_before);
  EXPECT_EQ(RunFile::open(path).samples().size(), 100u);
  // With the viewer closed, --overwrite replaces it.
  auto replaced = RunRecorder::create(path, testing::compaction_plan(), testing::run_metadata());
  std::string error;
  ASSERT_TRUE(replaced->finish(EndStatus::completed, "", error)) << error;
  EXPECT_EQ(RunFile::open(path).samples().size(), 0u);
}

// The file is removed while the run writes it (an operator cleaning a directory): finish() must not report a
// recording the path no longer holds.
TEST(RunRecorderFailure, AFileRemovedWhileItWasWrittenIsReported) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("removed.h5");
  auto recorder = RunRecorder::create(path, testing::compaction_plan(), testing::run_metadata());
  for (std::uint64_t i = 0; i < 1000; ++i) recorder->append(synthetic_sample(i));
  std::filesystem::remove(path);
  std::string error;
  EXPECT_FALSE(recorder->finish(EndStatus::completed, "done", error));
  EXPECT_NE(error.find("the file was removed or replaced while it was written; what was recorded is not at " +
                       path),
            std::string::npos)
      << error;
  EXPECT_EQ(recorder->samples_in_file(), 0u);
  EXPECT_FALSE(recorder->file_moved());
  // said as such ("0 of 1000 samples (those of its last successful flush)" had blamed the flushes)
  EXPECT_TRUE(recorder->file_removed());
}

// Overwrites rows [from, end) of dataset `name` with zero bytes, as a file cut short and extended again by
// `truncate -s` reads where its data had been.
void zero_rows_from(hid_t file, const std::string& name, hsize_t from) {
  const hid_t dataset = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  ASSERT_GE(dataset, 0) << name;
  const hid_t space = H5Dget_space(dataset);
  hsize_t rows = 0;
  H5Sget_simple_extent_dims(space, &rows, nullptr);
  ASSERT_GT(rows, from) << name;
  const hsize_t count = rows - from;
  H5Sselect_hyperslab(space, H5S_SELECT_SET, &from, nullptr, &count, nullptr);
  const hid_t memory = H5Screate_simple(1, &count, nullptr);
  const hid_t type = H5Dget_type(dataset);
  const std::vector<unsigned char> zeros(count * H5Tget_size(type), 0);
  EXPECT_GE(H5Dwrite(dataset, type, memory, space, H5P_DEFAULT, zeros.data()), 0) << name;
  H5Tclose(type);
  H5Sclose(memory);
  H5Sclose(space);
  H5Dclose(dataset);
}

// A probe cut a finished run file short and followed the advice to extend it again: the rows past the cut
// read as zeros, and inspect showed them as samples (time running back to 0 s, every one in stage 0) and the
// events as empty ones. A row that does not follow the one before (its sequence number not greater, its time
// earlier) is no sample, nor an event without a kind; the reader counts what it left out.
TEST(RunFileCorruption, RowsOfZerosAfterTheValidTableAreLeftOutAndCounted) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("zeroed.h5");
  {
    auto recorder = RunRecorder::create(path, testing::compaction_plan(), testing::run_metadata());
    for (std::uint64_t i = 0; i < 100; ++i) {
      if (i % 25 == 0)
        recorder->add_event({1e-3 * static_cast<double>(i), EventKind::stage_start, 0, "stage"});
      recorder->append(synthetic_sample(i));
    }
    std::string error;
    ASSERT_TRUE(recorder->finish(EndStatus::completed, "", error)) << error;
  }
  const RunFile whole = RunFile::open(path);
  ASSERT_EQ(whole.samples().size(), 100u);
  EXPECT_EQ(whole.unwritten_rows(), 0u);
  const std::size_t events = whole.events().size();
  ASSERT_GE(events, 4u);
  EXPECT_EQ(whole.unwritten_events(), 0u);
  {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    for (const auto& column : layout::columns) zero_rows_from(file, std::string("/data/") + column.name, 60);
    zero_rows_from(file, layout::events_dataset, 2);
    H5Fclose(file);
  }
  const RunFile damaged = RunFile::open(path);
  EXPECT_EQ(damaged.samples().size(), 60u);
  EXPECT_EQ(damaged.samples().time.back(), whole.samples().time[59]);
  EXPECT_EQ(damaged.unwritten_rows(), 40u);
  EXPECT_EQ(damaged.events().size(), 2u);
  EXPECT_EQ(damaged.unwritten_events(), events - 2);

  // a sequence number that steps back, or a time that does, ends the table there too
  {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    zero_rows_from(file, "/data/sequence", 30);  // rows 30..59 now have sequence 0, their times still rise
    H5Fclose(file);
  }
  EXPECT_EQ(RunFile::open(path).samples().size(), 30u);
}

// Renamed while the run wrote it: the samples are in the file under its new name, and the message had said
// they were lost ("removed or replaced ... not at PATH").
TEST(RunRecorderFailure, AFileRenamedWhileItWasWrittenIsSaidToHoldTheRecordUnderItsNewName) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("renamed.h5"), moved = scratch.file("moved.h5");
  auto recorder = RunRecorder::create(path, testing::compaction_plan(), testing::run_metadata());
  for (std::uint64_t i = 0; i < 1000; ++i) recorder->append(synthetic_sample(i));
  std::filesystem::rename(path, moved);
  std::string error;
  EXPECT_FALSE(recorder->finish(EndStatus::completed, "done", error));
  EXPECT_NE(
      error.find("the file was renamed, or another file put at its path, while it was written; what was "
                 "recorded is in the file under its new name"),
      std::string::npos)
      << error;
  EXPECT_NE(error.find("not at " + path), std::string::npos) << error;
  EXPECT_TRUE(recorder->file_moved());
  EXPECT_FALSE(recorder->file_removed());
  EXPECT_EQ(recorder->samples_in_file(), 1000u);  // in it, where it is now (the run had said 0)
  const RunFile run = RunFile::open(moved);
  EXPECT_EQ(run.samples().size(), 1000u);
  EXPECT_EQ(run.attribute("end_status"), "completed");
}

// An abort is stamped with the last sample's time, which can precede a stage_start recorded before it in the
// same poll (a review caught the first reader of damaged tables calling such a run DAMAGED and hiding its
// abort, safe ending and run_end). Events are cut only at a row without a kind.
TEST(RunFileCorruption, EventsOutOfTimeOrderAreAllRead) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("aborted.h5");
  {
    auto recorder = RunRecorder::create(path, testing::compaction_plan(), testing::run_metadata());
    for (std::uint64_t i = 0; i < 400; ++i) recorder->append(synthetic_sample(i));
    recorder->add_event({0.0, EventKind::run_start, -1, "run started"});
    recorder->add_event({0.391, EventKind::stage_start, 1, "stage 2/3"});
    recorder->add_event({0.385, EventKind::abort, -1, "interrupted"});
    recorder->add_event(
        {std::numeric_limits<double>::quiet_NaN(), EventKind::error, -1, "a frame's bad time"});
    recorder->add_event({0.399, EventKind::run_end, -1, "aborted"});
    std::string error;
    ASSERT_TRUE(recorder->finish(EndStatus::aborted, "interrupted", error)) << error;
  }
  const RunFile run = RunFile::open(path);
  ASSERT_EQ(run.events().size(), 5u);
  EXPECT_EQ(run.events()[2].kind, "abort");
  EXPECT_EQ(run.events()[4].kind, "run_end");
  EXPECT_EQ(run.unwritten_events(), 0u);
  EXPECT_EQ(run.unwritten_rows(), 0u);
}

// One flipped bit in the superblock's checksum (bytes 44-47 of a version 2 or 3 superblock with 8-byte
// addresses, as SWMR files have): HDF5's SWMR reader retried it with doubling sleeps and never returned.
TEST(RunFileCorruption, AFailedMetadataChecksumIsAnErrorNotAnEndlessRetry) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("flipped.h5");
  write_completed_run_of_100_samples(path);
  ASSERT_EQ(RunFile::open(path).samples().size(), 100u);
  {
    std::fstream file(path, std::ios::in | std::ios::out | std::ios::binary);
    file.seekg(44);
    char byte = 0;
    file.read(&byte, 1);
    byte ^= 1;
    file.seekp(44);
    file.write(&byte, 1);
  }
  try {
    RunFile::open(path);
    FAIL() << "opened a file whose superblock checksum fails";
  } catch (const RecorderError& failure) {
    EXPECT_NE(std::string(failure.what()).find("checksum"), std::string::npos) << failure.what();
  }
}

// A variable-length string's size in HDF5's global heap, which has no checksum, raised to 2 GB: HDF5 1.10
// copied that many bytes and the reader crashed (a segmentation fault in H5HG_read). The text "GCOL" in the
// file's own strings and events, spelling the collections' signature, is not taken for one.
TEST(RunFileCorruption, ADamagedGlobalHeapObjectIsAnErrorNotACrash) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("heap.h5");
  {
    auto recorder = RunRecorder::create(path, testing::compaction_plan(), testing::run_metadata());
    for (std::uint64_t i = 0; i < 100; ++i) recorder->append(synthetic_sample(i));
    recorder->add_event({0.5, EventKind::press_event, 0, "GCOL"});
    std::string error;
    ASSERT_TRUE(recorder->finish(EndStatus::completed, "GCOL GCOL", error)) << error;
  }
  ASSERT_EQ(RunFile::open(path).samples().size(), 100u);
  std::string bytes = read_text(path);
  std::size_t collection = bytes.find("GCOL\x01");
  ASSERT_NE(collection, std::string::npos);
  bytes[collection + 16 + 8 + 3] = 0x7a;  // the first object's size: 16-byte headers, the size at byte 8 of 8
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  try {
    RunFile::open(path);
    FAIL() << "opened a file whose global heap is damaged";
  } catch (const RecorderError& failure) {
    EXPECT_NE(std::string(failure.what()).find("damaged file: a global heap object at byte"),
              std::string::npos)
        << failure.what();
  }
}

// Replaces (or with `value` empty, deletes) a root attribute of a closed run file: an integer when `value`
// reads as one, else a string.
void set_root_attribute(const std::string& path, const char* name, const std::string& value) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  if (H5Aexists(file, name) > 0) {
    ASSERT_GE(H5Adelete(file, name), 0);
  }
  if (!value.empty()) {
    const hid_t space = H5Screate(H5S_SCALAR);
    char* end = nullptr;
    const long long number = std::strtoll(value.c_str(), &end, 10);
    if (*end == '\0') {
      const hid_t attribute = H5Acreate2(file, name, H5T_NATIVE_INT64, space, H5P_DEFAULT, H5P_DEFAULT);
      H5Awrite(attribute, H5T_NATIVE_INT64, &number);
      H5Aclose(attribute);
    } else {
      const hid_t type = H5Tcopy(H5T_C_S1);
      H5Tset_size(type, value.size() + 1);
      const hid_t attribute = H5Acreate2(file, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
      H5Awrite(attribute, type, value.c_str());
      H5Aclose(attribute);
      H5Tclose(type);
    }
    H5Sclose(space);
  }
  H5Fclose(file);
}

std::string open_error(const std::string& path) {
  try {
    RunFile::open(path);
  } catch (const RecorderError& failure) {
    return failure.what();
  }
  return "opened";
}

TEST(RunFileCorruption, AVersionThisReaderDoesNotKnowOrAMissingEndStatusIsRefused) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("attributes.h5");
  const std::vector<std::tuple<const char*, std::string, std::string>> cases = {
      {"format_version", "2", "format_version 2 is newer than this pressrig reads (1)"},
      {"format_version", "-1", "format_version '-1' is not a version number"},
      {"format_version", "", "no root attribute 'format_version'"},
      {"end_status", "", "end_status '' is none of completed"},
      {"end_status", "5", "end_status '5' is none of completed"},
      {"end_status", "completed", "opened"},  // as an ASCII string, as C and MATLAB write them
      {"format", "pressrig-run", "opened"},
  };
  for (const auto& [name, value, expected] : cases) {
    write_completed_run_of_100_samples(path);
    set_root_attribute(path, name, value);
    const std::string error = open_error(path);
    EXPECT_NE(error.find(expected), std::string::npos) << name << " = '" << value << "': " << error;
  }
}

void set_sample_value(const std::string& path, const char* name, double value) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t dataset = H5Dopen2(file, (std::string("/sample/") + name).c_str(), H5P_DEFAULT);
  ASSERT_GE(dataset, 0);
  EXPECT_GE(H5Dwrite(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &value), 0);
  H5Dclose(dataset);
  H5Fclose(file);
}

// What no protocol can give, in /sample: printed, it made a 300-digit volume fraction or a load amplitude
// without a unit.
TEST(RunFileCorruption, ASampleNoProtocolCouldDescribeIsRefused) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("sample.h5");
  const std::vector<std::tuple<const char*, double, std::string>> cases = {
      {"height", 0.0, "/sample/height is 0, not a length > 0"},
      {"cup_diameter", -0.05, "/sample/cup_diameter is -0.05, not a length > 0"},
      {"cup_diameter", 1e200, "/sample/cup_diameter 1e+200 m gives no finite area"},
      {"mass", std::numeric_limits<double>::infinity(), "/sample/mass is inf"},
      {"density", 1e-300, "give a volume fraction of"},
      {"density", std::nan(""), "/sample/density is nan"},
      {"density", 0.0, "opened"},  // unknown
  };
  for (const auto& [name, value, expected] : cases) {
    write_completed_run_of_100_samples(path);
    set_sample_value(path, name, value);
    const std::string error = open_error(path);
    EXPECT_NE(error.find(expected), std::string::npos) << name << " = " << value << ": " << error;
  }
}

// Every sample column's extent raised to 2^40 rows without writing them (the chunks stay unallocated, so the
// file stays small): what a damaged dataspace declares. The reader allocated the 8 TB before reading.
TEST(RunFileCorruption, AnExtentLargerThanTheFileIsAnErrorNotAnAllocation) {
  ScratchDirectory scratch;
  const std::string path = scratch.file("extent.h5");
  write_completed_run_of_100_samples(path);
  {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    const hsize_t rows = 1ull << 40;
    for (const auto& column : layout::columns) {
      const hid_t dataset =
          H5Dopen2(file, (std::string(layout::data_group) + "/" + column.name).c_str(), H5P_DEFAULT);
      ASSERT_GE(dataset, 0) << column.name;
      EXPECT_GE(H5Dset_extent(dataset, &rows), 0) << column.name;
      H5Dclose(dataset);
    }
    H5Fclose(file);
  }
  EXPECT_LT(std::filesystem::file_size(path), 10u << 20);
  try {
    RunFile::open(path);
    FAIL() << "read a file whose columns declare 2^40 rows";
  } catch (const RecorderError& failure) {
    EXPECT_NE(std::string(failure.what()).find("declares 1099511627776 rows"), std::string::npos)
        << failure.what();
  }
}

// One column damaged, the others whole: until 2026-12-25 the reader took the shortest column as the file's
// length and said nothing of a longer one, so one column raised to 10^12 rows, or one cut to 60 of 100, left
// a finished file that read as whole.
TEST(RunFileCorruption, OneColumnLongerOrShorterThanTheOthersIsNoticed) {
  ScratchDirectory scratch;
  const auto set_extent = [](const std::string& path, const char* column, hsize_t rows) {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    const hid_t dataset =
        H5Dopen2(file, (std::string(layout::data_group) + "/" + column).c_str(), H5P_DEFAULT);
    ASSERT_GE(dataset, 0) << column;
    EXPECT_GE(H5Dset_extent(dataset, &rows), 0) << column;
    H5Dclose(dataset);
    H5Fclose(file);
  };
  const std::string longer = scratch.file("longer.h5");
  write_completed_run_of_100_samples(longer);
  set_extent(longer, "time", 1'000'000'000'000ull);
  try {
    RunFile::open(longer);
    FAIL() << "read a file whose time column declares 10^12 rows";
  } catch (const RecorderError& failure) {
    EXPECT_NE(std::string(failure.what()).find("'/data/time': declares 1000000000000 rows"),
              std::string::npos)
        << failure.what();
  }

  const std::string shorter = scratch.file("shorter.h5");
  write_completed_run_of_100_samples(shorter);
  set_extent(shorter, "load", 60);
  const RunFile cut = RunFile::open(shorter);
  EXPECT_EQ(cut.samples().size(), 60u);
  EXPECT_EQ(cut.unwritten_rows(), 40u);  // what inspect reports as DAMAGED in a finished file
}
}  // namespace
}  // namespace pressrig::record
