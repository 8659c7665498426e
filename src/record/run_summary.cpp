#include "record/run_summary.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <string_view>

#include "record/file_layout.hpp"

namespace pressrig::record {

namespace {

bool ends_the_protocol(const EventRow& event) {
  if (event.kind == to_string(EventKind::limit_trip) || event.kind == to_string(EventKind::abort) ||
      event.kind == to_string(EventKind::error))
    return true;
  // what the press driver says of its own link carries this prefix (docs/file-format.md, /events)
  return event.kind == to_string(EventKind::press_event) &&
         !std::string_view(event.message).starts_with("press: ");
}

bool is_planned(const RunFile& run, std::uint32_t stage) {
  return std::any_of(run.plan().begin(), run.plan().end(),
                     [stage](const PlanRow& row) { return row.index == stage; });
}

}  // namespace

std::optional<EventRow> protocol_ending(const RunFile& run) {
  if (run.attribute("end_status") == to_string(EndStatus::completed)) return std::nullopt;
  for (const EventRow& event : run.events())
    if (ends_the_protocol(event)) return std::isfinite(event.time) ? std::optional(event) : std::nullopt;
  return std::nullopt;
}

RunSummary summarize(const RunFile& run) {
  RunSummary summary;
  summary.end_status = run.attribute("end_status");
  summary.interrupted = summary.end_status == layout::running_status;
  summary.ending = protocol_ending(run);

  const SampleColumns& samples = run.samples();
  summary.samples = samples.size();
  if (samples.size() == 0) return summary;

  summary.first_time = samples.time.front();
  summary.last_time = samples.time.back();
  const auto [min_load, max_load] = std::minmax_element(samples.load.begin(), samples.load.end());
  summary.min_load = *min_load;
  summary.max_load = *max_load;
  const auto [min_stress, max_stress] = std::minmax_element(samples.stress.begin(), samples.stress.end());
  summary.min_stress = *min_stress;
  summary.max_stress = *max_stress;

  std::map<std::uint32_t, StageSummary> stages;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    auto [entry, inserted] = stages.try_emplace(samples.stage[i]);
    StageSummary& stage = entry->second;
    if (inserted) {
      stage.stage = samples.stage[i];
      stage.first_time = samples.time[i];
    }
    ++stage.samples;
    stage.last_time = samples.time[i];
    if (summary.ending && samples.time[i] > summary.ending->time) ++stage.samples_after_ending;
  }
  for (auto& [index, stage] : stages) {
    for (const auto& row : run.plan())
      if (row.index == index) stage.name = row.name;
    stage.in_plan = is_planned(run, index);
    if (!stage.in_plan) stage.samples_after_ending = 0;  // the safe ending comes after it by design
    summary.stages.push_back(stage);
  }
  return summary;
}

}  // namespace pressrig::record
