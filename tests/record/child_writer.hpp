// A recorder running in a forked child process, for the tests that need a real second process: a SWMR reader
// in another process than the writer, and a writer killed with SIGKILL. The child reports how many samples it
// has appended through a pipe after every batch.
#pragma once

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <thread>

#include "record_fixtures.hpp"

namespace pressrig::record::testing {

inline constexpr std::uint64_t child_finished = UINT64_MAX;
inline constexpr std::uint64_t child_create_failed = UINT64_MAX - 1;

struct ChildWriter {
  pid_t pid = -1;
  int progress = -1;  // read end of the pipe
};

// Appends synthetic_sample(0...) in batches of `batch`, pausing `pause` after each, until `total` samples
// (then finishes the file as completed and reports child_finished); total == 0 appends until killed.
inline ChildWriter start_child_writer(const std::string& path, std::uint64_t batch, std::chrono::microseconds pause,
                                      std::uint64_t total) {
  int fds[2];
  if (pipe(fds) != 0) return {};
  const pid_t pid = fork();
  if (pid != 0) {
    close(fds[1]);
    return {pid, fds[0]};
  }
  close(fds[0]);
  auto report = [fd = fds[1]](std::uint64_t value) {
    if (write(fd, &value, sizeof value) != sizeof value) _exit(3);
  };
  try {
    auto recorder = RunRecorder::create(path, compaction_plan(), run_metadata());
    report(0);
    std::uint64_t appended = 0;
    while (total == 0 || appended < total) {
      for (std::uint64_t i = 0; i < batch; ++i) recorder->append(synthetic_sample(appended++));
      report(appended);
      std::this_thread::sleep_for(pause);
    }
    std::string error;
    const bool ok = recorder->finish(EndStatus::completed, "child done", error);
    report(child_finished);
    _exit(ok ? 0 : 4);
  } catch (...) {
    report(child_create_failed);
    _exit(2);
  }
}

// Waits up to `timeout` for the next progress report; false on timeout or when the child has gone.
inline bool next_progress(const ChildWriter& child, std::uint64_t& value, std::chrono::milliseconds timeout) {
  pollfd entry{child.progress, POLLIN, 0};
  if (poll(&entry, 1, static_cast<int>(timeout.count())) <= 0) return false;
  return read(child.progress, &value, sizeof value) == sizeof value;
}

// Kills the child (SIGKILL) and reaps it; returns true if it died of that signal.
inline bool kill_child(ChildWriter& child) {
  kill(child.pid, SIGKILL);
  int status = 0;
  waitpid(child.pid, &status, 0);
  close(child.progress);
  child.pid = -1;
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
}

inline int wait_child(ChildWriter& child) {
  int status = 0;
  waitpid(child.pid, &status, 0);
  close(child.progress);
  child.pid = -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Leaves at `path` the file of a writer killed mid-run after `samples` samples had been appended and flushed.
inline bool make_interrupted_run(const std::string& path, std::uint64_t samples) {
  ChildWriter child = start_child_writer(path, samples, std::chrono::seconds(30), 0);
  std::uint64_t progress = 0;
  bool appended = false;
  while (next_progress(child, progress, std::chrono::seconds(10)))
    if (progress == samples) {
      appended = true;
      break;
    }
  // The writer flushes at least once per second; wait past that before the kill.
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));
  return kill_child(child) && appended;
}

}  // namespace pressrig::record::testing
