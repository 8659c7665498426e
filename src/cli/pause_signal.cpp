#include "cli/pause_signal.hpp"

#include <unistd.h>

#include <csignal>

namespace pressrig::cli {

namespace {

std::atomic<bool>* pause_flag = nullptr;
struct sigaction previous_stop {};

extern "C" void on_terminal_stop(int) {
  if (pause_flag == nullptr) return;
  const bool now_paused = !pause_flag->load();
  pause_flag->store(now_paused);
  // Only async-signal-safe calls here: write(2), not iostreams.
  static const char pausing[] =
      "\npressrig: pause: holding the press where it is (Ctrl-Z again goes on, Ctrl-C ends the run safely)\n";
  static const char resuming[] = "\npressrig: resume: the stage goes on\n";
  if (now_paused) {
    [[maybe_unused]] auto n = ::write(STDERR_FILENO, pausing, sizeof pausing - 1);
  } else {
    [[maybe_unused]] auto n = ::write(STDERR_FILENO, resuming, sizeof resuming - 1);
  }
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
