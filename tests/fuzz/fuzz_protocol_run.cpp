// Fuzz target: a protocol that compiles, run by the engine on the in-process simulated press for a few
// seconds of frame time, as `pressrig run` would run it (arm, then run). An input that starts with '{' is
// the protocol's text. Any other input edits one of the shipped protocols, so that the fuzzer reaches the
// engine with files that compile but hold strange values: its first byte picks the file, and each further
// line "N=TEXT" sets the N-th of the file's values (strings and numbers, in order, N modulo their count) to
// TEXT, as JSON when TEXT is a JSON value and as a string otherwise. What the frame refuses while arming
// is a PressError; once running, nothing throws, the samples are in frame-time order, and a run that did not
// complete says why. The samples are also finite: a claim about the simulated frame (the engine passes a
// sample that is not on to the observers, as the evidence of why it stopped). The run is cut by an observer
// that reports a failure after 40 polls, which takes the engine's safe ending as a full disk would.
#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/press.hpp"
#include "drivers/sim_press.hpp"
#include "engine/run_engine.hpp"
#include "fuzz_support.hpp"
#include "protocol/load_protocol.hpp"

namespace {

using namespace pressrig;

class CutAfterPolls : public engine::RunObserver {
 public:
  void on_sample(const record::RecordedSample& sample) override {
    fuzz::require(std::isfinite(sample.time) && std::isfinite(sample.position) &&
                      std::isfinite(sample.load) && std::isfinite(sample.strain),
                  "recorded samples are finite");
    fuzz::require(sample.time >= last_time_, "recorded samples are in frame-time order");
    last_time_ = sample.time;
  }
  void on_event(const record::RunEvent&) override {}
  void on_progress(const engine::RunProgress&) override { ++polls_; }
  std::string failure() const override { return polls_ > 40 ? "cut by the fuzz target" : ""; }

 private:
  double last_time_ = -INFINITY;
  int polls_ = 0;
};

const std::vector<nlohmann::json>& shipped_protocols() {
  static const std::vector<nlohmann::json> files = [] {
    std::vector<nlohmann::json> documents;
    for (const char* name : {"smoke.json", "step-relaxation.json", "compaction-ladder.json",
                             "relaxation-fast.json", "relaxation-slow.json"})
      documents.push_back(fuzz::json_file(std::string(PRESSRIG_SOURCE_DIR "/protocols/") + name));
    return documents;
  }();
  return files;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const auto& shipped = shipped_protocols();
  const std::string text =
      input.front() == '{'
          ? std::string(input)
          : fuzz::edited_json(shipped[static_cast<unsigned char>(input.front()) % shipped.size()],
                              input.substr(1));
  protocol::StagePlan plan;
  try {
    plan = protocol::load_protocol_text(text, PRESSRIG_SOURCE_DIR "/protocols/fuzz-input.json");
  } catch (const protocol::ProtocolError&) {
    return 0;  // fuzz_protocol checks the refusals
  } catch (const protocol::ProtocolIoError&) {
    return 0;
  }
  SimPressOptions options;
  options.specimen_model = "elastic";  // the cheaper model: more inputs a second
  SimPress press(options);
  static const auto logger =
      std::make_shared<spdlog::logger>("fuzz", std::make_shared<spdlog::sinks::null_sink_mt>());
  engine::EngineOptions engine_options;
  engine_options.unload_timeout = 5.0;  // s of frame time: the safe ending stays short
  engine::RunEngine engine(plan, press, logger, engine_options);
  CutAfterPolls observer;
  engine.add_observer(observer);
  try {
    engine.arm();
  } catch (const PressError& refused) {
    fuzz::require(refused.what()[0] != '\0', "a refusal while arming says why");
    return 0;
  }
  const std::atomic<bool> no_abort{false};
  const engine::RunOutcome outcome = engine.run(no_abort);
  fuzz::require(outcome.status == record::EndStatus::completed || !outcome.message.empty(),
                "a run that did not complete says why");
  fuzz::require(std::isfinite(outcome.frame_time), "the run's frame time is finite");
  return 0;
}
