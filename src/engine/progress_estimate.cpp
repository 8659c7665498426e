#include "engine/progress_estimate.hpp"

#include <algorithm>
#include <cmath>

namespace pressrig::engine {

RunProgress progress_at(const protocol::StagePlan& plan, std::uint32_t stage, double stage_start,
                        double frame_time, const frame::Sample& last) {
  RunProgress progress;
  const double area = plan.sample.area();
  progress.stage = stage;
  progress.stage_count = static_cast<std::uint32_t>(plan.stages.size());
  progress.elapsed = frame_time;
  progress.load = last.load;
  progress.stress = area > 0.0 ? last.load / area : 0.0;
  progress.strain = last.strain;
  progress.position = last.position;
  if (stage >= plan.stages.size()) return progress;

  const protocol::PlannedStage& running = plan.stages[stage];
  const double in_stage = frame_time - stage_start;
  if (running.segment.kind == frame::SegmentKind::sine && running.segment.frequency > 0.0) {
    progress.cycle_count = running.segment.cycles;
    progress.cycle = static_cast<std::uint64_t>(std::max(0.0, in_stage * running.segment.frequency));
    if (progress.cycle_count > 0 && progress.cycle > progress.cycle_count)
      progress.cycle = progress.cycle_count;
  }
  // A stage whose length depends on the specimen adds nothing: the figure is then a lower bound.
  for (std::size_t i = stage; i < plan.stages.size(); ++i) {
    const double estimate = plan.stages[i].estimated_duration;
    if (!std::isfinite(estimate)) {
      progress.remaining_is_lower_bound = true;
      continue;
    }
    progress.remaining += i == stage ? std::max(0.0, estimate - in_stage) : estimate;
  }
  return progress;
}

}  // namespace pressrig::engine
