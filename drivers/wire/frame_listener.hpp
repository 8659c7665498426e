// The simulated frame on a real wire: serves sim::FrameSession over TCP (Asio acceptor) or a pseudo-terminal
// (posix_openpt, its slave linked at a path so the serial driver opens it like a tty).
//
// Lifecycle: serve_tcp()/serve_pty() block the calling thread, one host at a time (one frame session for
// all connections: a HELLO starts afresh, HELLO resume=T resumes; on TCP a caller is turned away with
// `R ? ERR 32` while the served host talks, and served instead once that host has been silent for half its
// watchdog period, at least 1 s, or 2 s without one: a link broken on the host's side only; a pty cannot
// tell who opened its slave, so there the hosts' own lock on the device keeps a second one off), until `stop`
// is set (from any thread or a signal handler; it is checked at least every 20 ms) or, with `once`, the first
// host is gone (TCP: the connection closed; pty: the line was hung up by an injected drop, since a pty does
// not tell when its slave is closed). `on_ready` is called once the endpoint exists, with its URI
// ("tcp://127.0.0.1:41234", "serial:/tmp/press"). Throws ListenerError naming the endpoint when it cannot be
// set up; a host's misbehaviour never throws (it only ends that session). Threading: the callbacks run on the
// serving thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>

#include "sim/wire_server/frame_session.hpp"

namespace pressrig::wire {

class ListenerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ListenerOptions {
  sim::SessionOptions session;
  bool once = false;
  std::function<void(const std::string& uri)> on_ready;
  std::function<void(const std::string& note)> on_note;  // connection opened / closed, for the operator
};

// Why `host` cannot be listened on as written (it must be a numeric IP address), or empty when it can.
// serve_tcp() refuses such a host too; a command line checks it first, as a usage error.
std::string listen_host_problem(const std::string& host);

void serve_tcp(const std::string& host, std::uint16_t port, const ListenerOptions& options,
               const std::atomic<bool>& stop);
void serve_pty(const std::string& link_path, const ListenerOptions& options, const std::atomic<bool>& stop);

}  // namespace pressrig::wire
