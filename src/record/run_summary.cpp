#include "record/run_summary.hpp"

#include <algorithm>
#include <map>

#include "record/file_layout.hpp"

namespace pressrig::record {

RunSummary summarize(const RunFile& run) {
  RunSummary summary;
  summary.end_status = run.attribute("end_status");
  summary.interrupted = summary.end_status == layout::running_status;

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
  }
  for (auto& [index, stage] : stages) {
    for (const auto& row : run.plan())
      if (row.index == index) stage.name = row.name;
    summary.stages.push_back(stage);
  }
  return summary;
}

}  // namespace pressrig::record
