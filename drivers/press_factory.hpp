// open_press: turns a press URI from the command line into a Press.
//
// URIs: "sim" (the in-process simulated press), "tcp://HOST:PORT" and "serial:DEVICE?baud=..." (the wire
// driver, drivers/wire/wire_uri.hpp; it connects at once). Throws PressError naming the URI when it is malformed,
// names a transport this build does not have, or the link cannot be opened. Called once, at configuration time, on the caller's thread.
#pragma once

#include <memory>
#include <string>

#include "drivers/press.hpp"
#include "drivers/sim_press.hpp"

namespace pressrig {

std::unique_ptr<Press> open_press(const std::string& uri, const SimPressOptions& sim_options);

}  // namespace pressrig
