// Reports of a RunAnalysis for `pressrig analyze`: a text report for people, JSON for scripts.
//
// Lifecycle: stateless functions; call from any thread. They format what they are given and never throw
// except on stream/allocation failure. Units: the text shows engineering units (MPa, mm) with the unit
// named; the JSON keeps SI and names the unit in each key (`_Pa`, `_m`, `_s`, `_N`, `_Hz`); NaN is null.
#pragma once

#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>

#include "analysis/run_analysis.hpp"

namespace pressrig::analysis {

void write_text_report(std::ostream& out, const RunAnalysis& analysis, const SampleDescription& sample,
                       const std::string& path);

nlohmann::json to_json(const RunAnalysis& analysis, const SampleDescription& sample, const std::string& path);

}  // namespace pressrig::analysis
