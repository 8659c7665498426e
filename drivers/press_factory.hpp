// open_press: turns a press URI from the command line into a Press.
//
// URIs: "sim" (the in-process simulated press). Throws PressError naming the URI when it is malformed or names a
// transport this build does not have. Called once, at configuration time, on the caller's thread.
#pragma once

#include <memory>
#include <string>

#include "drivers/press.hpp"
#include "drivers/sim_press.hpp"

namespace pressrig {

std::unique_ptr<Press> open_press(const std::string& uri, const SimPressOptions& sim_options);

}  // namespace pressrig
