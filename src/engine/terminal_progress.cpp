#include "engine/terminal_progress.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ostream>

#include "protocol/display.hpp"

namespace pressrig::engine {

TerminalProgress::TerminalProgress(std::ostream& out, bool interactive, double plain_interval)
    : out_(out), interactive_(interactive), plain_interval_(plain_interval) {}

TerminalProgress::~TerminalProgress() { finish(); }

void TerminalProgress::finish() {
  if (line_open_) {
    out_ << "\r\033[2K" << std::flush;
    line_open_ = false;
  }
}

void TerminalProgress::on_event(const record::RunEvent& event) {
  if (event.kind == record::EventKind::stage_end) return;  // the next stage_start says enough
  finish();
  // Flushed at once: an operator (or a script tailing a log) must see a limit trip or a stage change when it
  // happens, not when a buffer fills.
  out_ << "[" << protocol::show_duration(event.time) << "] " << record::to_string(event.kind) << ": " << event.message
       << std::endl;
  last_draw_ = {};  // redraw the status at once
}

std::string TerminalProgress::status_line(const RunProgress& progress) const {
  char text[256];
  std::string cycles;
  if (progress.cycle_count > 0)  // the cycle running, as an operator counts: "cycle 1/10" during the first
    cycles = "  cycle " + std::to_string(std::min(progress.cycle + 1, progress.cycle_count)) + "/" +
             std::to_string(progress.cycle_count);
  // What is left of stages whose length depends on the specimen is unknown: "> 0:00:00.00" said nothing.
  const std::string left = progress.remaining_is_lower_bound && !(progress.remaining > 0.0)
                               ? "unknown"
                               : std::string(progress.remaining_is_lower_bound ? ">" : "") +
                                     protocol::show_duration(progress.remaining);
  std::snprintf(text, sizeof text, "%s%s%s  t %s  left %s  load %.4g kN  stress %.4g MPa",
                progress.paused ? "PAUSED  " : "", progress.stage_name.c_str(), cycles.c_str(),
                protocol::show_duration(progress.elapsed).c_str(), left.c_str(), progress.load * 1e-3,
                progress.stress * 1e-6);
  return text;
}

void TerminalProgress::on_progress(const RunProgress& progress) {
  const auto now = std::chrono::steady_clock::now();
  const auto interval = interactive_ ? std::chrono::duration<double>(0.2) : plain_interval_;
  if (last_draw_ != std::chrono::steady_clock::time_point{} && now - last_draw_ < interval) return;
  last_draw_ = now;
  if (interactive_) {
    out_ << "\r\033[2K" << status_line(progress) << std::flush;
    line_open_ = true;
  } else {
    // Flushed: a plain line goes to a log or a pipe, which someone tails through an hour-long hold, and which
    // would otherwise hold it until the run ends (or lose it to a kill).
    out_ << status_line(progress) << std::endl;
  }
}

}  // namespace pressrig::engine
