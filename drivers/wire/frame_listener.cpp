// One loop for both transports: poll() the descriptor, feed the session, step it while the host keeps up
// (the session produces only while less than `high_water` bytes wait to be written: backpressure), write.
#include "drivers/wire/frame_listener.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>

#include "drivers/wire/line_framing.hpp"
#include "drivers/wire/wire_messages.hpp"
#include "drivers/wire/wire_text.hpp"

namespace pressrig::wire {

namespace asio = boost::asio;

namespace {

constexpr std::size_t high_water = 256 * 1024;

double host_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

enum class SessionEnd { host_gone, close_requested, stopped, superseded };

// Called when another host is waiting to connect, with how long the served host has been silent (host s);
// returns true to end the served session for the waiting host.
using AnotherHostWaiting = std::function<bool(double silent_for)>;

// Serves one session on a non-blocking descriptor until the host goes, the session asks to close, stop, or
// (with an `acceptor` descriptor) `another_host_waiting` says the waiting host takes over.
SessionEnd pump(int fd, sim::FrameSession& session, const std::atomic<bool>& stop, int acceptor = -1,
                const AnotherHostWaiting& another_host_waiting = {}) {
  std::string unsent;
  char buffer[65536];
  double last_read = host_seconds();
  while (!stop.load()) {
    const double now = host_seconds();
    if (unsent.size() < high_water) session.step(now);
    unsent += session.take_output(now);
    if (session.wants_close()) return SessionEnd::close_requested;

    // A host that sends but never reads gets no more reading from us either: memory stays bounded.
    const bool can_take = unsent.size() < high_water;
    pollfd descriptors[2] = {
        {fd, static_cast<short>((can_take ? POLLIN : 0) | (unsent.empty() ? 0 : POLLOUT)), 0},
        {acceptor, POLLIN, 0}};
    pollfd& descriptor = descriptors[0];
    const int timeout_ms = session.streaming() || session.has_output() ? 1 : 20;
    if (::poll(descriptors, acceptor >= 0 ? 2 : 1, unsent.empty() ? timeout_ms : 20) < 0 && errno != EINTR)
      return SessionEnd::host_gone;
    if (acceptor >= 0 && (descriptors[1].revents & POLLIN) &&
        another_host_waiting(host_seconds() - last_read))
      return SessionEnd::superseded;
    if (descriptor.revents & POLLIN) {
      const ssize_t got = ::read(fd, buffer, sizeof buffer);
      if (got == 0) return SessionEnd::host_gone;
      if (got < 0 && errno != EAGAIN && errno != EINTR) return SessionEnd::host_gone;
      if (got > 0) {
        last_read = host_seconds();
        session.receive(std::string_view(buffer, static_cast<std::size_t>(got)), last_read);
      }
    } else if (descriptor.revents & (POLLHUP | POLLERR)) {
      return SessionEnd::host_gone;
    }
    if (!unsent.empty() && (descriptor.revents & POLLOUT)) {
      const ssize_t written = ::write(fd, unsent.data(), unsent.size());
      if (written < 0 && errno != EAGAIN && errno != EINTR) return SessionEnd::host_gone;
      if (written > 0) unsent.erase(0, static_cast<std::size_t>(written));
    }
  }
  return SessionEnd::stopped;
}

void note(const ListenerOptions& options, const std::string& text) {
  if (options.on_note) options.on_note(text);
}

struct Pty {
  int master = -1;
  int slave = -1;
  ~Pty() {
    if (slave >= 0) ::close(slave);
    if (master >= 0) ::close(master);
  }
};

void open_pty(Pty& pty, const std::string& link_path) {
  auto fail = [&](const std::string& what) {
    throw ListenerError("pty " + link_path + ": " + what + ": " + std::strerror(errno));
  };
  pty.master = ::posix_openpt(O_RDWR | O_NOCTTY);
  if (pty.master < 0) fail("posix_openpt");
  if (::grantpt(pty.master) != 0 || ::unlockpt(pty.master) != 0) fail("grantpt/unlockpt");
  const char* slave_name = ::ptsname(pty.master);
  if (slave_name == nullptr) fail("ptsname");
  // Holding the slave open keeps the master readable across host reconnects; raw mode, or the line
  // discipline would echo and rewrite our lines.
  pty.slave = ::open(slave_name, O_RDWR | O_NOCTTY);
  if (pty.slave < 0) fail("open slave");
  termios settings{};
  if (::tcgetattr(pty.slave, &settings) != 0) fail("tcgetattr");
  ::cfmakeraw(&settings);
  if (::tcsetattr(pty.slave, TCSANOW, &settings) != 0) fail("tcsetattr");
  ::fcntl(pty.master, F_SETFL, ::fcntl(pty.master, F_GETFL) | O_NONBLOCK);
  std::error_code ignored;
  if (std::filesystem::is_symlink(link_path, ignored)) std::filesystem::remove(link_path, ignored);
  if (::symlink(slave_name, link_path.c_str()) != 0) fail(std::string("symlink to ") + slave_name);
}

// Accepts the host calling on `acceptor` and tells it, with `R ? ERR 32`, that the frame serves `peer`.
void turn_away(asio::ip::tcp::acceptor& acceptor, const std::string& peer, const ListenerOptions& options) {
  asio::ip::tcp::socket caller(acceptor.get_executor());
  boost::system::error_code ignored;
  acceptor.accept(caller, ignored);
  if (ignored) return;
  wire::Reply busy;
  busy.id_known = false;
  busy.error = wire::ErrorCode::busy;
  busy.message = "busy: this frame serves the host connected from " + peer + " (one host at a time)";
  const std::string line = wire::seal(wire::encode(busy));
  asio::write(caller, asio::buffer(line), ignored);
  const std::string caller_address = caller.remote_endpoint(ignored).address().to_string();
  // Closing with the caller's command unread would reset the connection, and a reset can discard the line
  // before the caller reads it: end our side, and take what it sends for a moment (at most 50 ms).
  caller.shutdown(asio::ip::tcp::socket::shutdown_send, ignored);
  const double give_up = host_seconds() + 0.05;
  char unread[4096];
  for (pollfd waiting{caller.native_handle(), POLLIN, 0}; host_seconds() < give_up;) {
    if (::poll(&waiting, 1, 10) > 0 && ::read(caller.native_handle(), unread, sizeof unread) <= 0) break;
  }
  caller.close(ignored);
  note(options, "turned away a host from " + caller_address + ": serving " + peer);
}

}  // namespace

std::string listen_host_problem(const std::string& host) {
  boost::system::error_code not_an_address;
  asio::ip::make_address(host, not_an_address);
  if (!not_an_address) return {};
  return "\"" + host +
         "\" is not a numeric IP address (listen on 127.0.0.1, 0.0.0.0, ::1 or an address of this host;"
         " names are not resolved)";
}

void serve_tcp(const std::string& host, std::uint16_t port, const ListenerOptions& options,
               const std::atomic<bool>& stop) {
  asio::io_context io;
  asio::ip::tcp::acceptor acceptor(io);
  const std::string where = tcp_uri(host, port);
  if (const std::string problem = listen_host_problem(host); !problem.empty())
    throw ListenerError(where + ": cannot listen: " + problem);
  const asio::ip::address address = asio::ip::make_address(host);
  try {
    const asio::ip::tcp::endpoint endpoint(address, port);
    acceptor.open(endpoint.protocol());
    acceptor.set_option(asio::ip::tcp::acceptor::reuse_address(true));
    acceptor.bind(endpoint);
    acceptor.listen();
    acceptor.non_blocking(true);
  } catch (const boost::system::system_error& error) {
    throw ListenerError(where + ": cannot listen: " + error.what());
  }
  const std::string uri = tcp_uri(host, acceptor.local_endpoint().port());
  std::unique_ptr<sim::FrameSession> session;
  try {
    // One frame for all connections, as a real frame: a host whose link broke can come back and resume.
    session = std::make_unique<sim::FrameSession>(options.session);
  } catch (const std::invalid_argument& bad) {
    throw ListenerError(uri + ": " + bad.what());
  }
  if (options.on_ready) options.on_ready(uri);
  while (!stop.load()) {
    pollfd waiting{acceptor.native_handle(), POLLIN, 0};
    if (::poll(&waiting, 1, session->streaming() ? 1 : 20) <= 0) {
      // No host: a real-clock frame runs on (its watchdog holds it); what it says is kept for a resume.
      session->step(host_seconds());
      session->take_output(host_seconds());
      continue;
    }
    boost::system::error_code error;
    asio::ip::tcp::socket socket(io);
    acceptor.accept(socket, error);
    if (error) continue;
    socket.set_option(asio::ip::tcp::no_delay(true), error);
    socket.non_blocking(true, error);
    const std::string peer = socket.remote_endpoint(error).address().to_string();
    note(options, "host connected from " + peer);
    // One host at a time, as a frame's one control port. A host that calls while the served one is talking
    // is told so and turned away; once the served one has been silent for half its watchdog period (at least
    // 1 s; 2 s without a watchdog), it is taken for gone (a link that broke without a word reaching us: the
    // host coming back to resume is the caller), and the caller is served, before the watchdog holds the
    // frame.
    const auto another_host_waiting = [&](double silent_for) {
      const double watchdog = session->watchdog_timeout();
      const double presumed_gone_after = watchdog > 0.0 ? std::max(1.0, 0.5 * watchdog) : 2.0;
      if (silent_for > presumed_gone_after) return true;
      turn_away(acceptor, peer, options);
      return false;
    };
    const SessionEnd end =
        pump(socket.native_handle(), *session, stop, acceptor.native_handle(), another_host_waiting);
    socket.close(error);
    session->detach();
    note(options, end == SessionEnd::close_requested ? "connection dropped (injected fault)"
                  : end == SessionEnd::superseded
                      ? "host from " + peer + " silent, taken for gone: serving the host now calling"
                      : "host disconnected");
    if (options.once && end != SessionEnd::superseded) return;
  }
}

void serve_pty(const std::string& link_path, const ListenerOptions& options, const std::atomic<bool>& stop) {
  // Throws invalid_argument for a bad specimen, before anything is served.
  sim::FrameSession session(options.session);
  bool announced = false;
  std::error_code ignored;
  while (!stop.load()) {
    Pty pty;
    open_pty(pty, link_path);
    if (!announced && options.on_ready) options.on_ready("serial:" + link_path);
    announced = true;
    const SessionEnd end = pump(pty.master, session, stop);
    session.detach();
    if (end != SessionEnd::close_requested || options.once) break;
    // A pty "drops" by hanging up (the host's reads end); a new one takes its place at the same path.
    note(options, "line hung up (injected fault)");
  }
  std::filesystem::remove(link_path, ignored);
}

}  // namespace pressrig::wire
