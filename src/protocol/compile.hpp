// Compiles parsed protocol files into a StagePlan: merges an `extends` chain, binds parameters and overrides,
// expands sweep blocks, converts to SI frame segments, estimates durations and checks the limits.
//
// Pure function of its inputs, called on the loading thread by load_protocol(). Throws ProtocolError with
// every problem found.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "protocol/json_locator.hpp"
#include "protocol/load_protocol.hpp"
#include "protocol/stage_plan.hpp"

namespace pressrig::protocol {

// One protocol file as read from disk.
struct SourceFile {
  std::string path;
  std::string text;
  nlohmann::json document;
  JsonLocator locator;
};

// chain[0] is the file the operator named; chain[i + 1] is the file chain[i] extends.
StagePlan compile_protocol(const std::vector<SourceFile>& chain, const LoadOptions& options);

}  // namespace pressrig::protocol
