#include "cli/pause_signal.hpp"

#include <unistd.h>

#include <cerrno>
#include <csignal>

namespace pressrig::cli {

namespace {

std::atomic<bool>* pause_flag = nullptr;
struct sigaction previous_stop {};

extern "C" void on_terminal_stop(int) {
  if (pause_flag == nullptr) return;
  const int saved_errno = errno;  // write(2) may change it under the code this interrupted
  // A toggle no other thread's handler can interleave with (SIGTSTP is not blocked in the recorder's thread).
  bool was = pause_flag->load();
  while (!pause_flag->compare_exchange_weak(was, !was)) {
  }
  const bool now_paused = !was;
  // Only async-signal-safe calls here: write(2), not iostreams. A request: the engine acts on it at its next
  // poll while the plan runs (not in a safe ending), and says so with a pause or resume event.
  static const char pausing[] =
      "\npressrig: pause requested: the press holds the running stage (Ctrl-Z again resumes, Ctrl-C ends the "
      "run safely)\n";
  static const char resuming[] = "\npressrig: resume requested\n";
  if (now_paused) {
    [[maybe_unused]] auto n = ::write(STDERR_FILENO, pausing, sizeof pausing - 1);
  } else {
    [[maybe_unused]] auto n = ::write(STDERR_FILENO, resuming, sizeof resuming - 1);
  }
  errno = saved_errno;
}

}  // namespace

PauseSignal::PauseSignal(std::atomic<bool>& pause_requested) {
  pause_flag = &pause_requested;
  struct sigaction action {};
  action.sa_handler = on_terminal_stop;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  sigaction(SIGTSTP, &action, &previous_stop);
}

PauseSignal::~PauseSignal() {
  sigaction(SIGTSTP, &previous_stop, nullptr);
  pause_flag = nullptr;
}

}  // namespace pressrig::cli
