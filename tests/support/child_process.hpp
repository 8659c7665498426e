// Child processes for the end-to-end tests (cli, wire): a `pressrig sim` server in the background (stopped with
// SIGTERM, then SIGKILL if it lingers) and a `pressrig run` to completion. Every wait is bounded.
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

inline std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

inline std::string scratch_path(const std::string& suffix) {
  static int counter = 0;
  return "/tmp/pressrig-wire-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + suffix;
}

// `in_child` runs in the child before the exec (resource limits, signal dispositions the exec keeps).
inline pid_t spawn(const std::string& exe, const std::vector<std::string>& args, const std::string& out_path,
                   const std::string& err_path, void (*in_child)() = nullptr) {
  const pid_t child = ::fork();
  if (child == 0) {
    if (in_child != nullptr) in_child();
    const int out_fd = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err_fd = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(out_fd, STDOUT_FILENO);
    ::dup2(err_fd, STDERR_FILENO);
    std::vector<char*> argv{const_cast<char*>(exe.c_str())};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  return child;
}

struct Finished {
  int exit_code = -1;  // -1: killed or timed out
  std::string out, err;
  double seconds = 0.0;
};

// Waits for `child` at most `patience`, then kills it.
inline int wait_bounded(pid_t child, std::chrono::milliseconds patience) {
  const auto deadline = std::chrono::steady_clock::now() + patience;
  int status = 0;
  while (::waitpid(child, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(child, SIGKILL);
      ::waitpid(child, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

inline Finished run_to_end(const std::string& exe, const std::vector<std::string>& args,
                           std::chrono::seconds patience = std::chrono::seconds(30)) {
  const std::string out = scratch_path(".out"), err = scratch_path(".err");
  const auto started = std::chrono::steady_clock::now();
  Finished result;
  result.exit_code = wait_bounded(spawn(exe, args, out, err), patience);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  result.out = read_text(out);
  result.err = read_text(err);
  ::unlink(out.c_str());
  ::unlink(err.c_str());
  return result;
}

// `pressrig sim ...` in the background; uri() is what it printed after "listening on ".
class SimServer {
 public:
  SimServer(const std::string& exe, const std::vector<std::string>& args)
      : out_(scratch_path(".out")), err_(scratch_path(".err")) {
    pid_ = spawn(exe, args, out_, err_);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    const std::string marker = "listening on ";
    while (std::chrono::steady_clock::now() < deadline) {
      const std::string text = read_text(out_);
      const auto at = text.find(marker);
      if (at != std::string::npos && text.find('\n', at) != std::string::npos) {
        uri_ = text.substr(at + marker.size(), text.find('\n', at) - at - marker.size());
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  ~SimServer() {
    ::kill(pid_, SIGTERM);
    wait_bounded(pid_, std::chrono::seconds(5));
    ::unlink(out_.c_str());
    ::unlink(err_.c_str());
  }
  const std::string& uri() const { return uri_; }
  std::string errors() const { return read_text(err_); }

 private:
  std::string out_, err_;
  pid_t pid_ = -1;
  std::string uri_;
};

}  // namespace pressrig::test
