// The stage plan: a protocol file compiled to what the run engine executes.
//
// Produced by compile_protocol() (protocol/compile.hpp) from a validated protocol; immutable afterwards and
// read by the engine, the recorder (written to /plan) and `pressrig validate`'s dry-run summary. All SI: sweeps
// are expanded, stress is already converted to load with the sample's area, strain targets use the sample
// height as gauge length.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "drivers/frame_types.hpp"

namespace pressrig::protocol {

// What the protocol file said the stage is, kept for display and analysis; the engine runs `segment`.
enum class StageKind : std::uint8_t { ramp, hold, cycle, step };
// The control the file asked for. `stress` runs as frame load control.
enum class StageControl : std::uint8_t { position, load, stress, strain };

// Log-spaced stages stream this fast and the engine keeps the samples nearest the log-spaced times.
inline constexpr double log_stream_rate = 1000.0;  // Hz
// Uniform sampling slower than slow_stream_rate streams faster and is thinned by the engine, so that the link
// watchdog (a run fails after 10 s without a sample) and the software limits hear from the press ten times a
// second at least, however rarely the file takes a sample. The stream is the smallest multiple of the rate
// from 10 to 100 Hz whose period is a whole number of milliseconds: any frame whose servo runs at a multiple
// of 1 kHz gives it, and its ticks fall on the instants the engine keeps, so a 4 Hz stage (streamed at 20 Hz)
// is 4 Hz exactly. A rate with no such multiple (0.3 Hz, 3 Hz) streams at slow_stream_rate, its instants then
// within half a stream period (a 3 Hz stream, as before 2026-12-25, a 1 kHz frame refuses).
inline constexpr double slow_stream_rate = 10.0;  // Hz

struct Acquisition {
  double rate = 100.0;          // Hz: uniform sampling (log-spaced: log_stream_rate)
  bool log_spaced = false;      // keep samples at log-spaced times from the stage start instead
  double log_first = 1e-3;      // s: first log-spaced sample after stage start
  int log_per_decade = 20;      // log-spaced samples per decade of time

  // The rate the frame streams at during the stage; the engine keeps the samples the settings ask for.
  double stream_rate() const;
};

struct PlannedStage {
  std::uint32_t index = 0;     // position in the plan, 0-based; the segment's tag
  std::string name;            // e.g. "ladder[3]/oscillate" (sweep blocks append [i])
  StageKind kind = StageKind::hold;
  StageControl control = StageControl::position;
  frame::Segment segment;      // SI, ready for Press::queue()
  Acquisition acquisition;
  double estimated_duration = 0.0;  // s, from the protocol alone (NaN when it depends on the specimen)
  std::string source_pointer;  // JSON pointer of the stage in the protocol file, e.g. "/stages/3"
  // "FILE:LINE:COL" of the stage in the file that holds it (a base file for a stage reached through
  // `extends`), for messages about the stage that only the press can raise, at run time.
  std::string source_place;
};

// The sample block: the specimen as the operator describes it.
struct Sample {
  double cup_diameter = 0.0;   // m
  double height = 0.0;         // m, initial fill height, the strain gauge length
  double grain_diameter = 0.0; // m
  double mass = 0.0;           // kg (0 when unknown: no volume fraction)
  double density = 0.0;        // kg/m^3 of the grain material (0 when unknown)
  std::string material;

  double area() const;                                 // m^2
  double volume_fraction(double current_height) const; // mass / (density * area * h); NaN if unknown
  frame::SpecimenGeometry geometry() const;
};

// Software limits: checked against the plan before the run, and supervised by the engine on every sample.
struct Limits {
  double max_load = 0.0;    // N (the tighter of max load and max stress * area)
  double max_stroke = 0.0;  // m
  double max_rate = 0.0;    // m/s crosshead speed the plan may ask for
  double max_speed = 0.0;   // m/s measured crosshead speed the run trips above; 0: not supervised
};

struct StagePlan {
  std::string name;
  std::string description;
  Sample sample;
  Limits limits;
  std::vector<PlannedStage> stages;
  double estimated_duration = 0.0;  // s, sum over stages with a known duration
  double peak_load = 0.0;           // N, highest load any stage commands or ends on

  std::string source_path;
  std::string source_text;
  std::string source_sha256;  // hex

  // What else the plan was compiled from, so a run file alone says how to reproduce it.
  struct BaseSource {
    std::string path, text, sha256;
  };
  std::vector<BaseSource> base_sources;                    // files reached through `extends`, nearest first
  std::map<std::string, std::string> parameter_overrides;  // --set NAME=VALUE, as given
};

std::string to_string(StageKind);
std::string to_string(StageControl);

}  // namespace pressrig::protocol
