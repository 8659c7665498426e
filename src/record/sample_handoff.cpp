#include "record/sample_handoff.hpp"

#include <utility>

namespace pressrig::record {

SampleBlock::SampleBlock(std::size_t capacity)
    : capacity_(capacity),
      time_(new double[capacity]),
      position_(new double[capacity]),
      load_(new double[capacity]),
      stress_(new double[capacity]),
      strain_(new double[capacity]),
      setpoint_(new double[capacity]),
      stage_(new std::uint32_t[capacity]),
      sequence_(new std::uint64_t[capacity]) {}

SampleHandoff::SampleHandoff(std::size_t capacity_blocks, std::size_t block_rows)
    : capacity_(capacity_blocks), block_rows_(block_rows) {}

std::unique_ptr<SampleBlock> SampleHandoff::acquire() {
  std::unique_ptr<SampleBlock> block;
  {
    std::lock_guard lock(mutex_);
    if (!spare_.empty()) {
      block = std::move(spare_.back());
      spare_.pop_back();
    }
  }
  if (!block) block = std::make_unique<SampleBlock>(block_rows_);
  block->serial_.store(next_serial_++, std::memory_order_relaxed);
  filling_.store(block.get(), std::memory_order_release);
  return block;
}

void SampleHandoff::push(std::unique_ptr<SampleBlock> block) {
  std::unique_lock lock(mutex_);
  space_.wait(lock, [this] { return blocks_.size() < capacity_; });
  blocks_.push_back(std::move(block));
  lock.unlock();
  queued_.notify_one();
}

void SampleHandoff::push(RunEvent event) {
  {
    std::lock_guard lock(mutex_);
    events_.push_back(std::move(event));
  }
  queued_.notify_one();
}

void SampleHandoff::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  queued_.notify_one();
}

Handoff SampleHandoff::take(std::chrono::steady_clock::time_point deadline) {
  Handoff handoff;
  std::unique_lock lock(mutex_);
  queued_.wait_until(lock, deadline, [this] { return closed_ || !blocks_.empty() || !events_.empty(); });
  while (!blocks_.empty()) {
    handoff.blocks.push_back(std::move(blocks_.front()));
    blocks_.pop_front();
  }
  handoff.events.swap(events_);
  handoff.closed = closed_;
  lock.unlock();
  space_.notify_one();
  return handoff;
}

void SampleHandoff::recycle(std::unique_ptr<SampleBlock> block) {
  block->size_ = 0;
  block->published_.store(0, std::memory_order_relaxed);
  std::lock_guard lock(mutex_);
  spare_.push_back(std::move(block));
}

}  // namespace pressrig::record
