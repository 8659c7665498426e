// Runs the pressrig executable as an operator would, for the CLI's end-to-end tests: arguments in, exit code
// and output out, optionally interrupted with a signal once the child has printed a given text. Built on the
// shared child-process helpers; every wait is bounded.
#pragma once

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/child_process.hpp"

namespace pressrig::test {

struct ProcessResult {
  int exit_code = -1;  // -1 when killed by a signal or when it outlived `patience`
  int signal = 0;      // the signal that ended it, if any
  std::string out;
  std::string err;
};

// Runs `exe args...` for at most `patience`. When `signal_number` is non-zero, sends it once `wait_for_text`
// appears in the child's stdout (polled every 20 ms) and `delay_after_text` has passed.
inline ProcessResult run_process(const std::string& exe, const std::vector<std::string>& args, int signal_number = 0,
                                 const std::string& wait_for_text = "",
                                 std::chrono::milliseconds delay_after_text = std::chrono::milliseconds(0),
                                 std::chrono::seconds patience = std::chrono::seconds(120)) {
  const std::string out_path = scratch_path(".out"), err_path = scratch_path(".err");
  const pid_t child = spawn(exe, args, out_path, err_path);
  const auto deadline = std::chrono::steady_clock::now() + patience;
  bool signalled = signal_number == 0;
  int status = 0;
  bool ended = false;
  for (;;) {
    if (::waitpid(child, &status, WNOHANG) == child) {
      ended = true;
      break;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(child, SIGKILL);
      ::waitpid(child, &status, 0);
      break;
    }
    if (!signalled && read_text(out_path).find(wait_for_text) != std::string::npos) {
      std::this_thread::sleep_for(delay_after_text);
      ::kill(child, signal_number);
      signalled = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ProcessResult result;
  result.exit_code = ended && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  result.out = read_text(out_path);
  result.err = read_text(err_path);
  ::unlink(out_path.c_str());
  ::unlink(err_path.c_str());
  return result;
}

}  // namespace pressrig::test
