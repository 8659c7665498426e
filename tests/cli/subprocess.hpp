// Runs the pressrig executable as an operator would, for end-to-end tests: arguments in, exit code and output
// out, optionally interrupted with a signal once the child has printed a given text.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace pressrig::test {

struct ProcessResult {
  int exit_code = -1;   // -1 when killed by a signal
  int signal = 0;       // the signal that killed it, if any
  std::string out;
  std::string err;
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Runs `exe args...`. When `signal_number` is non-zero, sends it once `wait_for_text` appears in the child's
// stdout (polled every 20 ms, for at most `patience`) and `delay_after_text` has passed.
inline ProcessResult run_process(const std::string& exe, const std::vector<std::string>& args, int signal_number = 0,
                                 const std::string& wait_for_text = "",
                                 std::chrono::milliseconds delay_after_text = std::chrono::milliseconds(0),
                                 std::chrono::seconds patience = std::chrono::seconds(60)) {
  static int counter = 0;
  const std::string stem = "/tmp/pressrig-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  const std::string out_path = stem + ".out", err_path = stem + ".err";
  const pid_t child = ::fork();
  if (child == 0) {
    const int out_fd = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err_fd = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(out_fd, STDOUT_FILENO);
    ::dup2(err_fd, STDERR_FILENO);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(exe.c_str()));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  ProcessResult result;
  if (signal_number != 0) {
    const auto deadline = std::chrono::steady_clock::now() + patience;
    while (std::chrono::steady_clock::now() < deadline) {
      if (slurp(out_path).find(wait_for_text) != std::string::npos) break;
      int status = 0;
      if (::waitpid(child, &status, WNOHANG) == child) {  // ended before the signal
        result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        result.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
        result.out = slurp(out_path);
        result.err = slurp(err_path);
        return result;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::this_thread::sleep_for(delay_after_text);
    ::kill(child, signal_number);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  result.out = slurp(out_path);
  result.err = slurp(err_path);
  ::unlink(out_path.c_str());
  ::unlink(err_path.c_str());
  return result;
}

}  // namespace pressrig::test
