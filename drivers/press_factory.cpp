#include "drivers/press_factory.hpp"

#include "drivers/wire/wire_uri.hpp"

namespace pressrig {

std::unique_ptr<Press> open_press(const std::string& uri, const SimPressOptions& sim_options) {
  if (uri == "sim") return std::make_unique<SimPress>(sim_options);
  if (wire::is_wire_uri(uri)) return wire::open_wire_press(uri);
  throw PressError("open_press: \"" + uri + "\" is not a press URI (expected sim, tcp://HOST:PORT or serial:DEVICE)");
}

}  // namespace pressrig
