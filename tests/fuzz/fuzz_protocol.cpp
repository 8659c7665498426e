// Fuzz target: protocol text through everything `pressrig validate` does with it. A file is either refused
// with ProtocolError (every diagnostic with a message, formattable) or ProtocolIoError (an `extends` that
// cannot be read), or it compiles to a plan whose text and JSON summaries can be printed. Any other
// exception, a crash or a sanitizer report is a defect.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "fuzz_support.hpp"
#include "protocol/load_protocol.hpp"
#include "protocol/plan_summary.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pressrig::protocol;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    // Anchored in protocols/, so that the shipped files' `extends` resolve and the fuzzer can reach them.
    const StagePlan plan = load_protocol_text(text, PRESSRIG_SOURCE_DIR "/protocols/fuzz-input.json");
    std::ostringstream summary;
    print_plan_summary(plan, summary);
    const std::string json = plan_summary_json(plan).dump();
    pressrig::fuzz::require(!summary.str().empty() && !json.empty(), "a compiled plan prints a summary");
  } catch (const ProtocolError& error) {
    pressrig::fuzz::require(!error.diagnostics().empty(), "a ProtocolError carries its diagnostics");
    for (const Diagnostic& diagnostic : error.diagnostics()) {
      pressrig::fuzz::require(!diagnostic.message.empty(), "every diagnostic has a message");
    }
    pressrig::fuzz::require(!format(error.diagnostics()).empty(), "the diagnostics format");
  } catch (const ProtocolIoError& error) {
    pressrig::fuzz::require(error.what()[0] != '\0', "an unreadable extends says why");
  }
  return 0;
}
