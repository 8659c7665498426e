// RunRecorder's implementation: a producer-side block, the hand-off queue and the writer thread that owns the
// HDF5 file between create() and finish().
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <ctime>
#include <mutex>
#include <thread>

#include "record/run_file_writer.hpp"
#include "record/run_recorder.hpp"
#include "record/sample_handoff.hpp"

namespace pressrig::record {

namespace {

// Writes reach readers and the disk at least this often; well under the one second the contract promises, so
// a busy machine still keeps it.
constexpr std::chrono::milliseconds flush_interval{250};
constexpr std::size_t queue_blocks = 16;  // 16 x 16384 rows: ~15 MB buffered before append() waits

std::string utc_now() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm parts{};
  gmtime_r(&now, &parts);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &parts);
  return text;
}

class Hdf5RunRecorder final : public RunRecorder {
 public:
  explicit Hdf5RunRecorder(std::unique_ptr<RunFileWriter> file)
      : file_(std::move(file)), handoff_(queue_blocks, layout::sample_chunk_rows), block_(handoff_.acquire()) {
    writer_ = std::thread([this] {
      write_loop();
      const std::lock_guard lock(done_mutex_);
      writer_done_ = true;
      done_.notify_one();
    });
  }

  ~Hdf5RunRecorder() override {
    if (!finished_) {
      std::string ignored;
      finish(EndStatus::failed, "recorder destroyed before the run finished", ignored);
    }
  }

  void append(const RecordedSample& sample) override {
    if (finished_) return;
    ++appended_;
    block_->push(sample);
    if (block_->full()) hand_off_block();
  }

  void add_event(const RunEvent& event) override {
    if (finished_) return;
    handoff_.push(event);
  }

  bool finish(EndStatus status, const std::string& message, std::string& error) override {
    if (finished_) {
      error = "RunRecorder: finish() already called";
      return false;
    }
    finished_ = true;
    handoff_.push(std::move(block_));  // possibly empty: the writer just recycles it
    handoff_.close();
    if (slow_finish_notice_) {
      std::unique_lock lock(done_mutex_);
      if (!done_.wait_for(lock, slow_finish_after_, [this] { return writer_done_; })) {
        lock.unlock();
        const std::uint64_t flushed = flushed_.load(std::memory_order_relaxed);
        slow_finish_notice_(appended_ > flushed ? appended_ - flushed : 0);
      }
    }
    writer_.join();

    std::string end_status = to_string(status);
    std::string end_message = message;
    error.clear();
    if (!write_error_.empty()) {
      // The run's own ending is kept in the message (unless it already names the failure, as a run that ended
      // because of it does); the file says it is incomplete.
      end_status = to_string(EndStatus::failed);
      if (message.find(write_error_) == std::string::npos)
        end_message =
            "recording failed (run ended " + to_string(status) + ": " + message + "): " + write_error_;
      error = write_error_;
    }
    std::string close_error;
    const bool closed = file_->finish(end_status, end_message, utc_now(), !write_error_.empty(), close_error);
    if (!close_error.empty()) error += (error.empty() ? "" : "; ") + close_error;
    return closed && write_error_.empty();
  }

  void on_slow_finish(std::function<void(std::uint64_t)> notice, std::chrono::milliseconds after) override {
    slow_finish_notice_ = std::move(notice);
    slow_finish_after_ = after;
  }

  std::string write_failure() const override {
    if (!write_failed_.load(std::memory_order_acquire)) return {};
    const std::lock_guard lock(failure_mutex_);
    return failure_;
  }

  std::uint64_t samples_written() const override { return written_.load(std::memory_order_relaxed); }
  std::uint64_t samples_in_file() const override { return file_->durable_rows(); }
  bool file_moved() const override { return file_->moved(); }
  bool file_removed() const override { return file_->removed(); }

 private:
  void hand_off_block() {
    handoff_.push(std::move(block_));
    block_ = handoff_.acquire();
  }

  // Runs on the writer thread. Blocks are written in serial order; the block the producer is still filling is
  // written up to its published rows at every flush, so samples reach the file within a flush interval even
  // when the producer is slow or stalls. After a write error the loop keeps draining the queue so append()
  // never waits forever.
  void write_loop() {
    h5::silence_error_printing();
    auto next_flush = std::chrono::steady_clock::now() + flush_interval;
    for (;;) {
      Handoff work = handoff_.take(next_flush);
      for (auto& block : work.blocks) {
        write_rows(*block, block->published());
        ++next_serial_;
        rows_taken_ = 0;
        handoff_.recycle(std::move(block));
      }
      if (write_error_.empty()) file_->append(work.events, write_error_);
      const auto now = std::chrono::steady_clock::now();
      if (now >= next_flush || work.closed) {
        const SampleBlock* filling = handoff_.filling();
        if (!work.closed && filling != nullptr && filling->serial() == next_serial_)
          write_rows(*filling, filling->published());
        if (write_error_.empty()) file_->flush(write_error_);
        flushed_.store(file_->durable_rows(), std::memory_order_relaxed);
        next_flush = now + flush_interval;
      }
      publish_failure();
      if (work.closed) return;
    }
  }

  // Writer thread: the first write error, for write_failure() on the run's thread.
  void publish_failure() {
    if (write_error_.empty() || write_failed_.load(std::memory_order_relaxed)) return;
    {
      const std::lock_guard lock(failure_mutex_);
      failure_ = write_error_;
    }
    write_failed_.store(true, std::memory_order_release);
  }

  // Writes rows [rows_taken_, end) of the block whose rows come next in the file.
  void write_rows(const SampleBlock& block, std::size_t end) {
    if (end <= rows_taken_) return;
    if (write_error_.empty() && file_->append(block, rows_taken_, end - rows_taken_, write_error_))
      written_.fetch_add(end - rows_taken_, std::memory_order_relaxed);
    rows_taken_ = end;
  }

  std::unique_ptr<RunFileWriter> file_;
  SampleHandoff handoff_;
  std::unique_ptr<SampleBlock> block_;  // the producer's block being filled
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> flushed_{0};  // the file's rows at the writer's last flush
  std::string write_error_;  // writer thread's until it is joined
  std::atomic<bool> write_failed_{false};
  mutable std::mutex failure_mutex_;
  std::string failure_;            // a copy of the first write error, under failure_mutex_
  std::uint64_t next_serial_ = 0;  // writer thread: serial of the block whose rows come next
  std::size_t rows_taken_ = 0;     // writer thread: rows of that block already in the file
  bool finished_ = false;
  std::uint64_t appended_ = 0;  // producer: samples given to append()
  std::function<void(std::uint64_t)> slow_finish_notice_;
  std::chrono::milliseconds slow_finish_after_{0};
  std::mutex done_mutex_;
  std::condition_variable done_;
  bool writer_done_ = false;  // under done_mutex_: the writer thread has left its loop
  std::thread writer_;
};

}  // namespace

std::unique_ptr<RunRecorder> RunRecorder::create(const std::string& path, const protocol::StagePlan& plan,
                                                 const RunMetadata& meta, ExistingFile existing) {
  return std::make_unique<Hdf5RunRecorder>(RunFileWriter::create(path, plan, meta, existing));
}

}  // namespace pressrig::record
