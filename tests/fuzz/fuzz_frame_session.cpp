// Fuzz target: the simulated frame's side of the wire protocol (sim::FrameSession) fed a host's commands.
// Each input line is one command, sealed with its CRC so that the fuzzer reaches the commands rather than
// the checksum; a line that starts with '~' goes in raw, framing and all. After each line the session steps
// a few slices and its output is read. A first line "#elastic" picks that specimen (granular otherwise), and
// a line "!detach" breaks the link. The header promises that nothing throws after construction, and the
// frame only ever sends lines a host can read: each is sealed and decodes.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "drivers/wire/line_framing.hpp"
#include "drivers/wire/wire_messages.hpp"
#include "fuzz_support.hpp"
#include "sim/wire_server/frame_session.hpp"

namespace {

using namespace pressrig;

void check_output(const std::string& output) {
  wire::LineSplitter splitter;
  splitter.feed(output);
  std::string line;
  bool overflowed = false;
  while (splitter.next(line, overflowed)) {
    fuzz::require(!overflowed, "the frame sends no over-long line");
    std::string_view body;
    fuzz::require(wire::unseal(line, body) == wire::LineStatus::ok, "the frame's lines are sealed");
    wire::FrameLine decoded;
    std::string detail;
    fuzz::require(wire::decode_frame_line(body, decoded, detail) == wire::DecodeStatus::ok,
                  "the frame's lines decode");
  }
  fuzz::require(splitter.buffered() == 0, "the frame's output ends with a whole line");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  sim::SessionOptions options;
  // A first line "#elastic" picks the other specimen model, so that both are reached.
  constexpr std::string_view elastic = "#elastic\n";
  if (input.substr(0, elastic.size()) == elastic) options.specimen_model = "elastic";
  sim::FrameSession session(options);

  double host_now = 0.0;
  std::size_t begin = 0;
  constexpr int steps_per_line = 8;
  while (begin < input.size()) {
    std::size_t end = input.find('\n', begin);
    if (end == std::string_view::npos) end = input.size();
    const std::string_view command = input.substr(begin, end - begin);
    begin = end + 1;
    if (!command.empty() && command.front() == '~') {
      session.receive(command.substr(1), host_now);
    } else if (command == "!detach") {
      session.detach();
    } else {
      session.receive(wire::seal(command), host_now);
    }
    for (int step = 0; step < steps_per_line; ++step) {
      host_now += 0.01;
      session.step(host_now);
      check_output(session.take_output(host_now));
    }
  }
  return 0;
}
