#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "analysis/run_analysis.hpp"

namespace pressrig::analysis {
namespace {

constexpr double fill_height = 0.0762;
constexpr double diameter = 0.0508;
constexpr double density = 2500.0;
constexpr double compaction_b = 4e-6;  // m per e-fold
constexpr double released_strain = 0.012;
constexpr double confinement = 4e6;  // Pa
constexpr double step_stress = 0.2e6;

double area() {
  return std::numbers::pi * diameter * diameter / 4.0;
}
double fill_mass() {
  return 0.60 * density * area() * fill_height;
}

// A recorded run built sample by sample: ramp, 1 Hz stress cycles, release, ramp to 4 MPa, strain hold,
// fast strain step and the relaxation hold.
struct SyntheticRun {
  std::vector<StageRow> stages;
  std::vector<double> time, load, stress, strain;
  std::vector<std::uint32_t> stage;
  double clock = 0.0;

  void add(std::uint32_t tag, double dt, double stress_pa, double strain_value) {
    clock += dt;
    time.push_back(clock);
    stress.push_back(stress_pa);
    load.push_back(stress_pa * area());
    strain.push_back(strain_value);
    stage.push_back(tag);
  }
  RunInput input() const {
    RunInput in;
    in.sample = {fill_height, diameter, fill_mass(), density};
    in.stages = stages;
    in.time = time;
    in.load = load;
    in.stress = stress;
    in.strain = strain;
    in.stage = stage;
    return in;
  }
};

SyntheticRun ladder_and_relaxation() {
  SyntheticRun run;
  const double mean_load = 0.5e6 * area();
  run.stages = {
      {0, "load", "ramp", "stress"},    {1, "oscillate", "cycle", "stress", mean_load, mean_load, 1.0},
      {2, "release", "ramp", "stress"}, {3, "confine", "ramp", "stress"},
      {4, "settle", "hold", "strain"},  {5, "step", "step", "strain"},
      {6, "relax", "hold", "strain"},
  };
  for (int i = 0; i < 100; ++i) run.add(0, 0.1, 0.5e6 * i / 99.0, 0.005 * i / 99.0);
  const double cycle_start = run.clock;
  run.stages[1].start_time = cycle_start;  // as the stage_start event gives it
  const double strain_at_1s = 0.008;
  for (int i = 0; i < 200 * 50; ++i) {
    const double t = run.clock + 0.02 - cycle_start;  // time since the stage started
    const double phase = std::sin(2 * std::numbers::pi * t);
    run.add(1, 0.02, 0.5e6 * (1 + phase),
            strain_at_1s + compaction_b / fill_height * std::log(t) + 1e-4 * phase);
  }
  for (int i = 0; i < 100; ++i) {
    run.add(2, 0.1, 0.5e6 * (1.0 - (i + 1) / 100.0), i < 90 ? released_strain + 1e-4 : released_strain);
  }
  for (int i = 0; i < 100; ++i) run.add(3, 0.1, confinement * (i + 1) / 100.0, released_strain + 1e-3);
  for (int i = 0; i < 10; ++i) run.add(4, 0.1, confinement, released_strain + 1e-3);
  for (int i = 0; i < 18; ++i)
    run.add(5, 0.01, confinement + step_stress * (i + 1) / 18.0,
            released_strain + 1e-3 + 1.76e-3 * (i + 1) / 18.0);
  const double step_end = run.clock;
  for (int k = 0; k <= 100; ++k) {
    const double t = 1e-2 * std::pow(10.0, k / 20.0);
    run.clock = step_end + t;
    run.time.push_back(run.clock);
    const double s = confinement + step_stress * relaxation_model(t, 0.9, 0.09, 2e-3, 1.4);
    run.stress.push_back(s);
    run.load.push_back(s * area());
    run.strain.push_back(released_strain + 2.76e-3);
    run.stage.push_back(6);
  }
  return run;
}

TEST(RunAnalysis, FindsCyclesReleaseAndRelaxation) {
  const SyntheticRun run = ladder_and_relaxation();
  const RunAnalysis analysis = analyze_run(run.input());

  ASSERT_EQ(analysis.compactions.size(), 1u);
  const CompactionResult& cycles = analysis.compactions[0];
  EXPECT_EQ(cycles.stage, 1u);
  EXPECT_NEAR(cycles.duration, 200.0, 1e-9);
  EXPECT_NEAR(cycles.stress_amplitude, 0.5e6, 1.0);
  ASSERT_EQ(cycles.slope.status, LogSlopeStatus::ok);
  EXPECT_NEAR(cycles.slope.window_start, 20.0, 1e-9);  // 10% of the stage
  // Strain grows as +ln t so the height falls as -ln t: a positive slope, in m and in strain per e-fold.
  EXPECT_NEAR(cycles.slope.slope.value, compaction_b, 0.01 * compaction_b);
  EXPECT_NEAR(cycles.strain_slope.value, compaction_b / fill_height, 0.01 * compaction_b / fill_height);
  // what the frame did: the commanded load cycle, 50 samples per cycle
  const double mean_load = 0.5e6 * area();
  EXPECT_NEAR(cycles.measured_amplitude, mean_load, 1e-3 * mean_load);
  EXPECT_NEAR(cycles.measured_mean, mean_load, 1e-3 * mean_load);
  EXPECT_NEAR(cycles.samples_per_cycle, 50.0, 0.01);

  ASSERT_EQ(analysis.releases.size(), 1u);
  const ReleaseResult& release = analysis.releases[0];
  EXPECT_EQ(release.stage, 2u);
  EXPECT_EQ(release.cycle_stage, 1u);
  EXPECT_EQ(release.height_stage, 2u);  // the next stage loads again: the release's own end
  EXPECT_NEAR(release.final_height, fill_height * (1 - released_strain), 1e-12);
  EXPECT_NEAR(release.volume_fraction, 0.60 / (1 - released_strain), 1e-9);
  EXPECT_NEAR(release.cycle_stress_amplitude, 0.5e6, 1.0);

  // Stage 4 is a strain hold after a ramp, not after a step: only stage 6 is a relaxation.
  ASSERT_EQ(analysis.relaxations.size(), 1u);
  const RelaxationResult& relax = analysis.relaxations[0];
  EXPECT_EQ(relax.hold_stage, 6u);
  EXPECT_EQ(relax.step_stage, 5u);
  EXPECT_DOUBLE_EQ(relax.baseline_stress, confinement);
  EXPECT_NEAR(relax.step_stress, step_stress, 1e-6);
  ASSERT_EQ(relax.fit.status, RelaxationFitStatus::ok) << relax.fit.message;
  EXPECT_NEAR(relax.fit.A.value, 0.9, 1e-6);
  EXPECT_NEAR(relax.fit.B.value, 0.09, 1e-5);
  EXPECT_NEAR(relax.fit.C.value, 2e-3, 1e-7);
  EXPECT_NEAR(relax.fit.tau1.value, 1.4, 1e-4);
  EXPECT_TRUE(analysis.notes.empty()) << analysis.notes.front();
}

// Load cycles of 1 MPa +- 1 MPa commanded at `frequency`; the frame runs `followed` of the amplitude around a
// mean `mean_shift` times the commanded one, sampled every `dt`.
SyntheticRun cycles_only(double frequency, double dt, double followed, double mean_shift) {
  SyntheticRun run;
  const double load = 1e6 * area();
  run.stages = {{0, "oscillate", "cycle", "stress", load, load, frequency}, {1, "release", "ramp", "load"}};
  run.stages[0].start_time = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const double t = run.clock + dt;
    const double phase = std::sin(2 * std::numbers::pi * frequency * t + 0.3);
    run.add(0, dt, 1e6 * (mean_shift + followed * phase), 0.008 + 1e-4 * std::log(t));
  }
  for (int i = 0; i < 20; ++i) run.add(1, 0.1, 1e6 * (1.0 - (i + 1) / 20.0), 0.008);
  return run;
}

bool has_note(const RunAnalysis& analysis, const std::string& text) {
  for (const std::string& note : analysis.notes)
    if (note.find(text) != std::string::npos) return true;
  return false;
}

// A strain reading that is no number among a release's last samples is left out of its height: until
// 2026-12-25 one made the height and the volume fraction n/a, "sample mass or density unknown".
TEST(RunAnalysis, ANonFiniteStrainAtAReleasesEndIsLeftOutOfItsHeight) {
  SyntheticRun run = ladder_and_relaxation();
  std::size_t last_of_release = 0;
  for (std::size_t i = 0; i < run.stage.size(); ++i)
    if (run.stage[i] == 2) last_of_release = i;
  for (std::size_t i = last_of_release - 2; i <= last_of_release; ++i) run.strain[i] = std::nan("");
  const RunAnalysis analysis = analyze_run(run.input());
  ASSERT_EQ(analysis.releases.size(), 1u);
  EXPECT_NEAR(analysis.releases[0].final_height, fill_height * (1 - released_strain), 1e-12);
  EXPECT_NEAR(analysis.releases[0].volume_fraction, 0.60 / (1 - released_strain), 1e-9);
}

TEST(RunAnalysis, ACycleTheFrameDidNotFollowIsNotedWithWhatItDid) {
  // A frame asked for more than its servo follows: half the amplitude, about a mean 60 % high.
  const RunAnalysis analysis = analyze_run(cycles_only(10.0, 1e-3, 0.5, 1.6).input());
  ASSERT_EQ(analysis.compactions.size(), 1u);
  const double load = 1e6 * area();
  EXPECT_NEAR(analysis.compactions[0].measured_amplitude, 0.5 * load, 0.01 * load);
  EXPECT_NEAR(analysis.compactions[0].measured_mean, 1.6 * load, 0.01 * load);
  EXPECT_TRUE(has_note(analysis,
                       "stage 0 (oscillate): the frame did not follow the cycle: amplitude 1013 N (50 % "
                       "of the commanded 2027 N), mean 3243 N (commanded 2027 N)"))
      << (analysis.notes.empty() ? "no note" : analysis.notes.front());
  // followed within 10 %: no note
  EXPECT_TRUE(analyze_run(cycles_only(10.0, 1e-3, 0.95, 1.0).input()).notes.empty());
  // nor on less than one whole cycle (2 s of a 0.1 Hz cycle, as a run aborted early leaves), whose rms is no
  // amplitude: until 2026-12-25 a followed one was said not to have been
  const RunAnalysis part = analyze_run(cycles_only(0.1, 1e-3, 1.0, 1.0).input());
  EXPECT_FALSE(has_note(part, "did not follow")) << part.notes.front();
  // but a stage of exactly one cycle, whose samples span one interval less than it, is judged
  SyntheticRun one = cycles_only(0.5, 1e-3, 0.5, 1.0);
  one.stages[0].start_time = one.time.front();  // 2000 samples, 1.999 s from the first to the last
  EXPECT_TRUE(has_note(analyze_run(one.input()), "did not follow"));
}

TEST(RunAnalysis, CyclesSampledTooSparselyToAverageAreNoted) {
  // 100 Hz cycles sampled at 20 Hz: 0.2 samples per cycle, each "cycle average" one sample at a drifting
  // phase
  const RunAnalysis sparse = analyze_run(cycles_only(100.0, 0.05, 1.0, 1.0).input());
  ASSERT_EQ(sparse.compactions.size(), 1u);
  EXPECT_NEAR(sparse.compactions[0].samples_per_cycle, 0.2, 1e-3);
  EXPECT_TRUE(
      has_note(sparse, "stage 0 (oscillate): 0.2 samples per cycle of 100 Hz, too few to average a cycle"))
      << (sparse.notes.empty() ? "no note" : sparse.notes.front());
  EXPECT_FALSE(has_note(sparse, "did not follow")) << "an amplitude from aliased samples is not judged";
  // nor measured, nor a slope fitted to samples that are no cycle averages
  EXPECT_TRUE(std::isnan(sparse.compactions[0].measured_amplitude));
  EXPECT_EQ(sparse.compactions[0].slope.status, LogSlopeStatus::aliased);
  // 5 samples per cycle are enough
  const RunAnalysis enough = analyze_run(cycles_only(4.0, 0.05, 1.0, 1.0).input());
  EXPECT_TRUE(enough.notes.empty()) << enough.notes.front();
}

// A compressive strain step after which the stress is lower (the specimen gave way): the fit still runs, and
// a note says that it is no relaxation.
TEST(RunAnalysis, AStressJumpAgainstTheStrainStepIsNoted) {
  SyntheticRun run = ladder_and_relaxation();
  for (std::size_t i = 0; i < run.stage.size(); ++i) {
    if (run.stage[i] >= 5) run.stress[i] = 2 * confinement - run.stress[i];  // mirrored about the baseline
  }
  const RunAnalysis analysis = analyze_run(run.input());
  ASSERT_EQ(analysis.relaxations.size(), 1u);
  EXPECT_LT(analysis.relaxations[0].step_stress, 0.0);
  ASSERT_EQ(analysis.notes.size(), 1u);
  EXPECT_NE(
      analysis.notes[0].find("stage 6 (relax): the stress jumped by -0.2 MPa against the strain step of "
                             "0.00176: the specimen did not carry the step"),
      std::string::npos)
      << analysis.notes[0];
}

// As the engine records a step: the sample of the tick on which the strain reached its target is the hold's
// first, at the hold's stage_start, and the step's own samples stop a tick short of the target. An elastic
// specimen, whose stress follows the strain and then stays, must give Ds(t)/Ds(0) = 1 and the whole step.
TEST(RunAnalysis, DsZeroIsTakenWhereTheStepReachedItsTarget) {
  SyntheticRun run;
  run.stages = {
      {0, "settle", "hold", "stress"}, {1, "step", "step", "strain"}, {2, "relax", "hold", "strain"}};
  const double modulus = step_stress / 1.76e-3;                                // Pa per unit strain
  for (int i = 0; i < 20; ++i) run.add(0, 0.1, confinement, released_strain);  // 10 Hz, the last at 2.0 s
  run.stages[1].start_time = 2.05;  // between two settle samples, as on a frame
  run.clock = 2.05;
  const int ticks = 180;  // 0.18 s at 1 kHz
  for (int i = 1; i <= ticks; ++i) {
    const double strain = 1.76e-3 * i / ticks;
    run.add(i < ticks ? 1 : 2, 1e-3, confinement + modulus * strain, released_strain + strain);
  }
  run.stages[2].start_time = run.time.back();
  for (int k = 1; k <= 100; ++k) {
    run.add(2, run.stages[2].start_time + 1e-3 * std::pow(10.0, k / 20.0) - run.clock,
            confinement + step_stress, released_strain + 1.76e-3);
  }
  const RunAnalysis analysis = analyze_run(run.input());
  ASSERT_EQ(analysis.relaxations.size(), 1u);
  const RelaxationResult& relax = analysis.relaxations[0];
  EXPECT_NEAR(relax.step_strain, 1.76e-3, 1e-12);
  EXPECT_NEAR(relax.step_stress, step_stress, 1e-6);
  EXPECT_DOUBLE_EQ(relax.step_end_time, run.stages[2].start_time);
  EXPECT_NEAR(relax.step_duration, 0.18, 1e-9);  // from the step's start, not from the settle's last sample
  ASSERT_EQ(relax.fit.status, RelaxationFitStatus::log_only) << relax.fit.message;  // a flat hold
  EXPECT_NEAR(relax.fit.A.value, 1.0, 1e-9);
  EXPECT_NEAR(relax.fit.t_first, 0.18, 0.02);  // the fit starts after the step's duration
}

// The fallbacks: a hold with no sample at its start (a thinned stream) takes Ds(0) from the step's last
// sample, t = 0 still at the hold's start; a file without stage_start events (NaN start times) measures from
// the samples alone, as before those times were read.
TEST(RunAnalysis, DsZeroFallsBackToTheStepsLastSample) {
  SyntheticRun run;
  run.stages = {
      {0, "settle", "hold", "stress"}, {1, "step", "step", "strain"}, {2, "relax", "hold", "strain"}};
  for (int i = 0; i < 20; ++i) run.add(0, 0.1, confinement, released_strain);
  for (int i = 1; i <= 18; ++i)
    run.add(1, 0.01, confinement + step_stress * i / 18.0, released_strain + 1.76e-3 * i / 18.0);
  const double step_end = run.clock;
  for (int k = 1; k <= 100; ++k)
    run.add(2, step_end + 0.05 * std::pow(10.0, k / 20.0) - run.clock, confinement + step_stress,
            released_strain + 1.76e-3);

  SyntheticRun thinned = run;
  thinned.stages[1].start_time = 2.0;
  thinned.stages[2].start_time = step_end;  // no hold sample there: its first is 56 ms later
  const RelaxationResult a = analyze_run(thinned.input()).relaxations.at(0);
  EXPECT_NEAR(a.step_stress, step_stress, 1e-6);
  EXPECT_DOUBLE_EQ(a.step_end_time, step_end);
  EXPECT_NEAR(a.step_duration, step_end - 2.0, 1e-12);

  const RelaxationResult b = analyze_run(run.input()).relaxations.at(0);  // start times NaN
  EXPECT_NEAR(b.step_stress, step_stress, 1e-6);
  EXPECT_DOUBLE_EQ(b.step_end_time, step_end);
  EXPECT_NEAR(b.step_duration, step_end - 2.0, 1e-12);  // from the baseline sample, the settle's last
  EXPECT_NEAR(b.fit.A.value, 1.0, 1e-9);
}

TEST(RunAnalysis, CyclesThatDoNotUnloadHaveNoRelease) {
  SyntheticRun run = ladder_and_relaxation();
  for (std::size_t i = 0; i < run.stage.size(); ++i) {
    if (run.stage[i] == 2) run.load[i] = 0.4e6 * area();  // the "release" stops at 0.4 MPa
  }
  const RunAnalysis analysis = analyze_run(run.input());
  EXPECT_EQ(analysis.compactions.size(), 1u);
  EXPECT_TRUE(analysis.releases.empty());
}

TEST(RunAnalysis, FlatStepGivesAStatusNotAFit) {
  SyntheticRun run = ladder_and_relaxation();
  for (std::size_t i = 0; i < run.stage.size(); ++i) {
    if (run.stage[i] >= 5) run.stress[i] = confinement;
  }
  const RunAnalysis analysis = analyze_run(run.input());
  ASSERT_EQ(analysis.relaxations.size(), 1u);
  EXPECT_EQ(analysis.relaxations[0].fit.status, RelaxationFitStatus::degenerate);
  EXPECT_NE(analysis.relaxations[0].fit.message.find("Ds(0)"), std::string::npos);
}

TEST(RunAnalysis, RunEndedBeforeTheHoldIsNoted) {
  SyntheticRun run = ladder_and_relaxation();
  std::size_t keep = 0;
  while (keep < run.stage.size() && run.stage[keep] != 6) ++keep;
  run.time.resize(keep);
  run.load.resize(keep);
  run.stress.resize(keep);
  run.strain.resize(keep);
  run.stage.resize(keep);
  const RunAnalysis analysis = analyze_run(run.input());
  EXPECT_TRUE(analysis.relaxations.empty());
  ASSERT_EQ(analysis.notes.size(), 1u);
  EXPECT_NE(analysis.notes[0].find("stage 6"), std::string::npos);
}

// A ladder: cycles at two amplitudes, each followed by a hold at load, a release and a settle hold at ~0
// (where the packing still creeps). One release per cycle stage, with its own cycle's amplitude, and the
// height taken at the end of the settle hold (the paper's point D).
TEST(RunAnalysis, LadderGivesOneReleasePerCycleStage) {
  SyntheticRun run;
  const double amplitudes[] = {0.5e6, 1e6};
  const double released[] = {0.010, 0.013};
  const double creep = 1e-4;
  for (std::uint32_t rung = 0; rung < 2; ++rung) {
    const double load = amplitudes[rung] * area();
    const std::uint32_t base = 4 * rung;
    run.stages.push_back({base, "oscillate", "cycle", "stress", load, load, 1.0});
    run.stages.push_back({base + 1, "hold", "hold", "stress"});
    run.stages.push_back({base + 2, "release", "ramp", "load"});
    run.stages.push_back({base + 3, "settle", "hold", "load"});
    for (int i = 0; i < 50 * 20; ++i) {
      run.add(base, 0.02, amplitudes[rung] * (1 + std::sin(0.04 * std::numbers::pi * (i + 1))),
              released[rung]);
    }
    for (int i = 0; i < 10; ++i) run.add(base + 1, 0.1, amplitudes[rung], released[rung]);
    for (int i = 0; i < 20; ++i) run.add(base + 2, 0.1, amplitudes[rung] * (19 - i) / 20.0, released[rung]);
    for (int i = 0; i < 20; ++i) run.add(base + 3, 0.1, 1e3, released[rung] + creep);
  }
  const RunAnalysis analysis = analyze_run(run.input());
  ASSERT_EQ(analysis.compactions.size(), 2u);
  ASSERT_EQ(analysis.releases.size(), 2u);
  for (std::uint32_t rung = 0; rung < 2; ++rung) {
    const ReleaseResult& release = analysis.releases[rung];
    EXPECT_EQ(release.cycle_stage, 4 * rung);
    EXPECT_EQ(release.stage, 4 * rung + 2);  // the hold at load does not end near zero load
    EXPECT_EQ(release.height_stage, 4 * rung + 3);
    EXPECT_NEAR(release.final_height, fill_height * (1 - released[rung] - creep), 1e-12);
    EXPECT_NEAR(release.cycle_stress_amplitude, amplitudes[rung], 1e-6);
    EXPECT_NEAR(release.volume_fraction, 0.60 / (1 - released[rung] - creep), 1e-9);
  }
}

TEST(RunAnalysis, NothingToAnalyse) {
  SyntheticRun run;
  run.stages = {{0, "load", "ramp", "position"}, {1, "hold", "hold", "position"}};
  for (int i = 0; i < 20; ++i) run.add(i < 10 ? 0 : 1, 0.1, 1e5, 1e-4);
  EXPECT_TRUE(analyze_run(run.input()).empty());
  EXPECT_TRUE(analyze_run(RunInput{}).empty());
}

}  // namespace
}  // namespace pressrig::analysis
