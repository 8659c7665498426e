#include "drivers/press_factory.hpp"

namespace pressrig {

std::unique_ptr<Press> open_press(const std::string& uri, const SimPressOptions& sim_options) {
  if (uri == "sim") return std::make_unique<SimPress>(sim_options);
  if (uri.starts_with("tcp://") || uri.starts_with("serial:"))
    throw PressError("open_press: \"" + uri + "\": wire drivers (tcp://, serial:) are not built yet");
  throw PressError("open_press: \"" + uri + "\" is not a press URI (expected sim, tcp://HOST:PORT or serial:DEVICE)");
}

}  // namespace pressrig
