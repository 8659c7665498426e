#include "cli/abort_signals.hpp"

#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>

namespace pressrig::cli {

namespace {

std::atomic<bool>* abort_flag = nullptr;
const char* abort_notice = "";
std::size_t abort_notice_length = 0;
const char* again_notice = "";
std::size_t again_notice_length = 0;
struct sigaction previous_int {};
struct sigaction previous_term {};
struct sigaction previous_hangup {};

extern "C" void on_interrupt(int) {
  if (abort_flag == nullptr) return;
  const int saved_errno = errno;  // write(2) may change it under the code this interrupted
  const bool already = abort_flag->exchange(true);
  // Only async-signal-safe calls here: write(2), not iostreams.
  static const char first[] = "\npressrig: interrupt: ";
  static const char again[] = "\npressrig: ";
  static const char ellipsis[] = "...\n";
  static const char newline[] = "\n";
  if (already) {
    [[maybe_unused]] auto n = ::write(STDERR_FILENO, again, sizeof again - 1);
    n = ::write(STDERR_FILENO, again_notice, again_notice_length);
    n = ::write(STDERR_FILENO, newline, sizeof newline - 1);
  } else {
    [[maybe_unused]] auto n = ::write(STDERR_FILENO, first, sizeof first - 1);
    n = ::write(STDERR_FILENO, abort_notice, abort_notice_length);
    n = ::write(STDERR_FILENO, ellipsis, sizeof ellipsis - 1);
  }
  errno = saved_errno;
}

}  // namespace

AbortSignals::AbortSignals(std::atomic<bool>& flag, const char* notice, const char* again) {
  abort_flag = &flag;
  abort_notice = notice;
  abort_notice_length = std::strlen(notice);
  again_notice = again;
  again_notice_length = std::strlen(again);
  struct sigaction action {};
  action.sa_handler = on_interrupt;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  sigaction(SIGINT, &action, &previous_int);
  sigaction(SIGTERM, &action, &previous_term);
  // A closed terminal (or a lost ssh session) ends the run as an interrupt does, not by the default kill,
  // which left the frame loaded and the file unfinished.
  sigaction(SIGHUP, &action, &previous_hangup);
}

AbortSignals::~AbortSignals() {
  sigaction(SIGINT, &previous_int, nullptr);
  sigaction(SIGTERM, &previous_term, nullptr);
  sigaction(SIGHUP, &previous_hangup, nullptr);
  abort_flag = nullptr;
}

}  // namespace pressrig::cli
