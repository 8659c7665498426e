// Private to pressrig_record: the bounded hand-off between the producer (engine thread) and the recorder's
// writer thread.
//
// Samples travel in fixed-capacity blocks of columns, so the producer takes a lock once per block, not once per
// sample. A block being filled is also readable by the writer up to its published() row count, so a slow or
// stalled producer's last samples still reach the file within a flush interval.
// Lifecycle: constructed by the recorder; the producer fills the block from acquire(), gives it to push() (which
// waits while `capacity` blocks are queued) and calls close() when done; the writer drains with take(), reads the
// filling() block, and returns blocks with recycle(). Threading: exactly one producer and one consumer thread;
// only the consumer recycles blocks, so a block it can see is never freed or reused under it.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <vector>

#include "record/run_recorder.hpp"

namespace pressrig::record {

class SampleBlock {
 public:
  explicit SampleBlock(std::size_t capacity);

  // Producer only.
  bool full() const { return size_ == capacity_; }
  std::size_t size() const { return size_; }
  void push(const RecordedSample& sample) {
    time_[size_] = sample.time;
    position_[size_] = sample.position;
    load_[size_] = sample.load;
    stress_[size_] = sample.stress;
    strain_[size_] = sample.strain;
    setpoint_[size_] = sample.setpoint;
    stage_[size_] = sample.stage;
    sequence_[size_] = sample.sequence;
    ++size_;
    published_.store(size_, std::memory_order_release);  // a plain store on x86
  }

  // Any thread: rows [0, published()) are complete and never change until the block is recycled.
  std::size_t published() const { return published_.load(std::memory_order_acquire); }
  // Order of the block in the run (0, 1, ...): tells the writer whether this block's rows come next.
  std::uint64_t serial() const { return serial_.load(std::memory_order_acquire); }

  const double* time() const { return time_.get(); }
  const double* position() const { return position_.get(); }
  const double* load() const { return load_.get(); }
  const double* stress() const { return stress_.get(); }
  const double* strain() const { return strain_.get(); }
  const double* setpoint() const { return setpoint_.get(); }
  const std::uint32_t* stage() const { return stage_.get(); }
  const std::uint64_t* sequence() const { return sequence_.get(); }

 private:
  friend class SampleHandoff;

  std::size_t capacity_;
  std::size_t size_ = 0;
  std::atomic<std::size_t> published_{0};
  std::atomic<std::uint64_t> serial_{0};
  std::unique_ptr<double[]> time_, position_, load_, stress_, strain_, setpoint_;
  std::unique_ptr<std::uint32_t[]> stage_;
  std::unique_ptr<std::uint64_t[]> sequence_;
};

struct Handoff {
  std::vector<std::unique_ptr<SampleBlock>> blocks;  // in serial order
  std::vector<RunEvent> events;
  bool closed = false;  // the producer closed the queue and nothing is left after this hand-off
};

class SampleHandoff {
 public:
  SampleHandoff(std::size_t capacity_blocks, std::size_t block_rows);

  // Producer side.
  std::unique_ptr<SampleBlock> acquire();  // the next block in serial order; becomes filling()
  void push(std::unique_ptr<SampleBlock> block);  // waits while the queue is full
  void push(RunEvent event);
  void close();

  // Consumer side. take() waits until something is queued, the queue is closed, or `deadline`.
  Handoff take(std::chrono::steady_clock::time_point deadline);
  const SampleBlock* filling() const { return filling_.load(std::memory_order_acquire); }
  void recycle(std::unique_ptr<SampleBlock> block);

 private:
  const std::size_t capacity_;
  const std::size_t block_rows_;
  std::uint64_t next_serial_ = 0;  // producer only
  std::atomic<const SampleBlock*> filling_{nullptr};
  std::mutex mutex_;
  std::condition_variable queued_;
  std::condition_variable space_;
  std::deque<std::unique_ptr<SampleBlock>> blocks_;
  std::vector<RunEvent> events_;
  std::vector<std::unique_ptr<SampleBlock>> spare_;
  bool closed_ = false;
};

}  // namespace pressrig::record
