// Loading a protocol file: read, parse, resolve `extends` and parameters, validate, compile to a StagePlan.
//
// Called at configuration time on the caller's thread (CLI `validate` and `run`); the returned plan is
// immutable. Every problem found in the file is collected and thrown together as ProtocolError; a file that
// cannot be read at all throws ProtocolIoError instead, so callers can tell "fix the file" from "find the file".
#pragma once

#include <map>
#include <stdexcept>
#include <string>

#include "protocol/diagnostic.hpp"
#include "protocol/stage_plan.hpp"

namespace pressrig::protocol {

struct LoadOptions {
  // Parameter overrides as text, e.g. {"confining", "1 MPa"} from `--set confining="1 MPa"`; every name must
  // be a parameter the protocol (or a file it extends) declares.
  std::map<std::string, std::string> parameters;
};

class ProtocolIoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// `extends` paths resolve relative to the directory of the file that names them.
StagePlan load_protocol(const std::string& path, const LoadOptions& options = {});

// As load_protocol, from text already in memory; `path` names it in diagnostics and anchors `extends`.
StagePlan load_protocol_text(const std::string& text, const std::string& path, const LoadOptions& options = {});

}  // namespace pressrig::protocol
