// Compaction of the granular model under cyclic stress, driven directly through CompactionLaw (the law is
// stress-driven), with 40 stress samples per 1 Hz cycle: full 3600-cycle stages in milliseconds.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "sim/specimen/compaction_law.hpp"

namespace pressrig::sim {
namespace {

constexpr int samples_per_cycle = 40;

class Press {
 public:
  explicit Press(const CompactionParameters& parameters = {}) : law_(parameters) {}

  void ramp_to(double stress, int samples = 400) {
    for (int i = 1; i <= samples; ++i) law_.update(stress_ + (stress - stress_) * i / samples);
    stress_ = stress;
  }
  // One cycle between 0 and 2 * mean, starting at the mean and rising; returns the cycle-averaged strain.
  double cycle(double mean) {
    double sum = 0.0;
    for (int k = 1; k <= samples_per_cycle; ++k)
      sum += law_.update(mean * (1.0 + std::sin(2.0 * std::numbers::pi * k / samples_per_cycle)));
    stress_ = mean;
    return sum / samples_per_cycle;
  }
  // The paper's compaction stage: ramp to the mean, cycle, release to 0; returns the volume fraction there.
  double compaction_stage(double mean, int cycles) {
    ramp_to(mean);
    for (int n = 0; n < cycles; ++n) cycle(mean);
    ramp_to(0.0);
    return 0.6 / (1.0 - law_.plastic_strain());
  }
  const CompactionLaw& law() const { return law_; }

 private:
  CompactionLaw law_;
  double stress_ = 0.0;
};

TEST(CompactionLaw, HeightFallsLogarithmicallyAtLongTimesFasterAtFirst) {
  Press press;
  press.ramp_to(0.5e6);
  std::vector<double> averaged;  // cycle-averaged plastic strain: the height falls as it grows
  for (int n = 0; n < 3600; ++n) averaged.push_back(press.cycle(0.5e6));
  for (std::size_t n = 1; n < averaged.size(); ++n) ASSERT_GE(averaged[n], averaged[n - 1]) << n;

  // Least-squares slope of strain vs ln(cycle) over the late cycles, and the scatter about that line.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int count = 0;
  for (int n = 300; n <= 3600; n += 10) {
    const double x = std::log(static_cast<double>(n));
    const double y = averaged[n - 1];
    sx += x, sy += y, sxx += x * x, sxy += x * y, ++count;
  }
  const double slope = (count * sxy - sx * sy) / (count * sxx - sx * sx);
  const double intercept = (sy - slope * sx) / count;
  EXPECT_NEAR(slope, 1e-3, 0.15e-3) << "the default log strain e_c is 1e-3 per e-fold";
  for (int n = 300; n <= 3600; n += 100)
    EXPECT_NEAR(averaged[n - 1], intercept + slope * std::log(n), 0.05 * slope * std::log(12.0)) << n;

  // Faster than logarithmic early on: more compaction per e-fold in the first cycles than late.
  const double early_per_efold = (averaged[9] - averaged[0]) / std::log(10.0);
  EXPECT_GT(averaged[0], 0.0);
  EXPECT_GT(early_per_efold, 0.0);
  EXPECT_GT((averaged[29] - averaged[2]) / std::log(10.0), slope);
}

TEST(CompactionLaw, IrreversibleBranchToAPlateauThenAReversibleBranchRetraced) {
  Press press;
  const std::vector<double> up = {0.5e6, 1e6, 2e6, 3e6, 4e6};
  std::vector<double> first_up, down, second_up;
  for (double mean : up) first_up.push_back(press.compaction_stage(mean, 3600));
  for (auto it = up.rbegin() + 1; it != up.rend(); ++it) down.push_back(press.compaction_stage(*it, 3600));
  for (std::size_t i = 1; i < up.size(); ++i) second_up.push_back(press.compaction_stage(up[i], 3600));

  // Irreversible branch: rising, with shrinking increments (the plateau).
  for (std::size_t i = 1; i < first_up.size(); ++i) EXPECT_GT(first_up[i], first_up[i - 1]);
  EXPECT_LT(first_up[4] - first_up[3], 0.2 * (first_up[1] - first_up[0]));

  // Reversible branch: lowering the amplitude lowers the volume fraction, but stays above the first pass.
  const double span = first_up[4] - down.back();  // down = {3, 2, 1, 0.5} MPa
  ASSERT_GT(span, 0.0);
  for (std::size_t i = 1; i < down.size(); ++i) EXPECT_LT(down[i], down[i - 1]);
  EXPECT_GT(down.back(), first_up[0] + 2 * span) << "the irreversible compaction is kept";

  // Retraced: the second ascent (1, 2, 3, 4 MPa) lands on the descent's values (3, 2, 1 MPa) and the top.
  EXPECT_NEAR(second_up[0], down[2], 0.1 * span);
  EXPECT_NEAR(second_up[1], down[1], 0.1 * span);
  EXPECT_NEAR(second_up[2], down[0], 0.1 * span);
  EXPECT_NEAR(second_up[3], first_up[4], 0.15 * span);
}

TEST(CompactionLaw, QuietHoldsDoNotCompact) {
  Press press;
  press.ramp_to(1e6);
  const double before = press.law().plastic_strain();
  CompactionLaw copy = press.law();
  for (int i = 0; i < 100000; ++i) copy.update(1e6);
  EXPECT_EQ(copy.plastic_strain(), before);
}

TEST(CompactionLaw, DisabledRatesLeaveNoPlasticStrain) {
  CompactionParameters off;
  off.rate = 0.0;
  off.reversible_rate = 0.0;
  Press press(off);
  press.compaction_stage(2e6, 100);
  EXPECT_EQ(press.law().plastic_strain(), 0.0);
}

}  // namespace
}  // namespace pressrig::sim

namespace pressrig::sim {
namespace {

// A held setpoint is never perfectly still: the servo jitters the stress around it every tick. Summed over
// the 1e6 ticks of a relaxation hold that jitter travels as far as a compaction stage; the play must keep it
// from compacting the packing, while an excursion larger than the play still does.
TEST(CompactionLaw, ServoJitterAroundAHeldStressDoesNotCompact) {
  CompactionParameters parameters;  // defaults: play half-width 20 kPa
  CompactionLaw law(parameters);
  for (int i = 1; i <= 1000; ++i) law.update(4e6 * i / 1000.0);  // a loose packing confined to 4 MPa
  std::uint64_t state = 12345;
  auto jitter = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return (static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5) * 2e4;  // +-10 kPa
  };
  // The ramp left the played stress w below 4 MPa; the first jitter peaks take up that slack.
  for (int tick = 0; tick < 1000; ++tick) law.update(4e6 + jitter());
  const double confined = law.plastic_strain();
  for (int tick = 0; tick < 1000000; ++tick) law.update(4e6 + jitter());
  EXPECT_NEAR(law.plastic_strain(), confined, 1e-7);  // without the play: > 1e-5 (next test)

  for (int cycle = 0; cycle < 10; ++cycle) {
    law.update(4e6 + 1e5);
    law.update(4e6 - 1e5);
  }
  EXPECT_GT(law.plastic_strain(), confined + 1e-6);
}

TEST(CompactionLaw, WithoutThePlayJitterWouldCompact) {
  CompactionParameters parameters;
  parameters.travel_threshold = 0.0;
  CompactionLaw law(parameters);
  for (int i = 1; i <= 1000; ++i) law.update(4e6 * i / 1000.0);
  const double confined = law.plastic_strain();
  for (int tick = 0; tick < 100000; ++tick) law.update(4e6 + (tick % 2 ? 5e3 : -5e3));
  EXPECT_GT(law.plastic_strain(), confined + 1e-5);
}

}  // namespace
}  // namespace pressrig::sim
