// Both transports are one template over the Asio stream type: the timeouts are the same io_context::run_for
// then cancel() dance either way.
#include "drivers/wire/asio_transports.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/serial_port.hpp>
#include <boost/asio/write.hpp>
#include <cerrno>
#include <cstring>

#include "drivers/wire/wire_text.hpp"

namespace pressrig::wire {

namespace asio = boost::asio;
using boost::system::error_code;

namespace {

TransportStatus from_error(const error_code& error, const std::string& endpoint) {
  if (!error) return {};
  if (error == asio::error::eof || error == asio::error::connection_reset ||
      error == asio::error::broken_pipe)
    return {TransportStatus::Code::closed, endpoint + ": closed by the other end (" + error.message() + ")"};
  return {TransportStatus::Code::error, endpoint + ": " + error.message()};
}

// Opens a serial device as Asio's serial_port::open() would (raw, 8N1), but takes an exclusive lock on it
// first: a serial line cannot tell two hosts apart, so a second one's HELLO would reset the frame under a
// run, and Asio's open() already changes the line settings of the host that holds it. The lock (flock, the
// convention of serial tools, pyserial's exclusive=True among them; TIOCEXCL does not stop root) goes with
// the descriptor: closing it releases it, a reconnect takes it again.
int open_locked(const std::string& device, const std::string& endpoint) {
  const int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw TransportError(endpoint + ": cannot open: " + std::strerror(errno));
  auto refuse = [&](const std::string& why) {
    ::close(fd);
    throw TransportError(endpoint + ": cannot open: " + why);
  };
  // Any other failure means no such locks there: the device is used unlocked, as before.
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK)
    refuse(
        "another process holds this device (an exclusive lock on it: one host per line); nothing was sent");
  termios line{};
  if (::tcgetattr(fd, &line) != 0) {
    // ENOTTY's own text, "Inappropriate ioctl for device", did not say that a regular file or /dev/null
    // was named.
    refuse(errno == ENOTTY ? "not a terminal or serial device" : std::strerror(errno));
  }
  ::cfmakeraw(&line);
  line.c_iflag |= IGNPAR;
  line.c_cflag |= CREAD | CLOCAL;
  if (::tcsetattr(fd, TCSANOW, &line) != 0) refuse(std::strerror(errno));
  // What waits in the line was streamed to a host before this one (a frame goes on streaming into a line
  // whose host died, and `pressrig sim --pty` holds its end open): not this session's, so it is dropped.
  ::tcflush(fd, TCIFLUSH);
  return fd;
}

template <typename Stream>
class AsioStreamTransport : public ByteTransport {
 public:
  AsioStreamTransport(std::unique_ptr<asio::io_context> io, Stream stream, std::string endpoint)
      : io_(std::move(io)), stream_(std::move(stream)), endpoint_(std::move(endpoint)) {}
  ~AsioStreamTransport() override { close(); }

  TransportStatus write(std::string_view bytes, std::chrono::milliseconds timeout) override {
    if (!stream_.is_open()) return {TransportStatus::Code::closed, endpoint_ + ": closed"};
    error_code result = asio::error::would_block;
    asio::async_write(stream_, asio::buffer(bytes.data(), bytes.size()),
                      [&](const error_code& error, std::size_t) { result = error; });
    if (!run_until_done(result, timeout))
      return {TransportStatus::Code::timeout,
              endpoint_ + ": write timed out after " + seconds_text(timeout.count())};
    return from_error(result, endpoint_);
  }

  TransportStatus read_some(std::string& received, std::chrono::milliseconds timeout) override {
    if (!stream_.is_open()) return {TransportStatus::Code::closed, endpoint_ + ": closed"};
    error_code result = asio::error::would_block;
    std::size_t count = 0;
    stream_.async_read_some(asio::buffer(buffer_), [&](const error_code& error, std::size_t n) {
      result = error;
      count = n;
    });
    if (!run_until_done(result, timeout)) return {TransportStatus::Code::timeout, ""};
    received.append(buffer_.data(), count);
    if (count > 0 && result == asio::error::eof) return {};
    return from_error(result, endpoint_);
  }

  void close() override {
    if (!stream_.is_open()) return;
    error_code ignored;
    stream_.close(ignored);
  }

  std::string endpoint() const override { return endpoint_; }

 private:
  // Runs the pending operation for at most `timeout`; on timeout cancels it and waits for the cancellation.
  bool run_until_done(error_code& result, std::chrono::milliseconds timeout) {
    io_->restart();
    io_->run_for(timeout);
    if (result != asio::error::would_block) return true;
    error_code ignored;
    stream_.cancel(ignored);
    io_->restart();
    io_->run();
    return result != asio::error::operation_aborted && result != asio::error::would_block;
  }

  std::unique_ptr<asio::io_context> io_;
  Stream stream_;
  std::string endpoint_;
  std::array<char, 65536> buffer_{};
};

}  // namespace

std::unique_ptr<ByteTransport> connect_tcp(const std::string& host, std::uint16_t port,
                                           std::chrono::milliseconds connect_timeout) {
  const std::string endpoint = tcp_uri(host, port);
  auto io = std::make_unique<asio::io_context>();
  asio::ip::tcp::socket socket(*io);
  error_code result = asio::error::would_block;
  asio::ip::tcp::resolver resolver(*io);
  error_code resolve_error;
  const auto endpoints = resolver.resolve(host, std::to_string(port), resolve_error);
  if (resolve_error) throw TransportError(endpoint + ": cannot resolve the host: " + resolve_error.message());
  asio::async_connect(socket, endpoints, [&](const error_code& error, const auto&) { result = error; });
  io->run_for(connect_timeout);
  if (result == asio::error::would_block) {
    error_code ignored;
    socket.close(ignored);
    io->restart();
    io->run();
    throw TransportError(endpoint + ": no connection within " + seconds_text(connect_timeout.count()));
  }
  if (result) throw TransportError(endpoint + ": cannot connect: " + result.message());
  // Lines are small and latency matters more than packing them.
  socket.set_option(asio::ip::tcp::no_delay(true), result);
  return std::make_unique<AsioStreamTransport<asio::ip::tcp::socket>>(std::move(io), std::move(socket),
                                                                      endpoint);
}

std::unique_ptr<ByteTransport> open_serial(const std::string& device, const SerialSettings& settings) {
  const char parity_letter = settings.parity == SerialSettings::Parity::none   ? 'N'
                             : settings.parity == SerialSettings::Parity::even ? 'E'
                                                                               : 'O';
  const std::string endpoint = "serial:" + device + " " + std::to_string(settings.baud) + " " +
                               std::to_string(settings.data_bits) + parity_letter +
                               std::to_string(settings.stop_bits);
  auto io = std::make_unique<asio::io_context>();
  asio::serial_port port(*io);
  error_code error;
  const int fd = open_locked(device, endpoint);
  port.assign(fd, error);
  if (error) {
    ::close(fd);
    throw TransportError(endpoint + ": cannot open: " + error.message());
  }
  using asio::serial_port_base;
  const auto parity = settings.parity == SerialSettings::Parity::none   ? serial_port_base::parity::none
                      : settings.parity == SerialSettings::Parity::even ? serial_port_base::parity::even
                                                                        : serial_port_base::parity::odd;
  const auto flow = settings.flow == SerialSettings::FlowControl::none ? serial_port_base::flow_control::none
                    : settings.flow == SerialSettings::FlowControl::software
                        ? serial_port_base::flow_control::software
                        : serial_port_base::flow_control::hardware;
  const auto stop =
      settings.stop_bits == 2 ? serial_port_base::stop_bits::two : serial_port_base::stop_bits::one;
  // The setting is named: a device may refuse one (a pty, data=7) and take the others.
  const char* refused = "";
  const auto apply = [&](const char* name, const auto& option) {
    if (error) return;
    port.set_option(option, error);
    if (error) refused = name;
  };
  apply("baud", serial_port_base::baud_rate(settings.baud));
  apply("parity", serial_port_base::parity(parity));
  apply("flow", serial_port_base::flow_control(flow));
  apply("data", serial_port_base::character_size(settings.data_bits));
  apply("stop", serial_port_base::stop_bits(stop));
  if (error)
    throw TransportError(endpoint + ": cannot set the line settings (" + refused + "): " + error.message());
  return std::make_unique<AsioStreamTransport<asio::serial_port>>(std::move(io), std::move(port), endpoint);
}

}  // namespace pressrig::wire
