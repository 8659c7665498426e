// `pressrig analyze` on a DEM run file (format "pressrig-dem-run"): the sliding fraction over the run from
// its thermo table, and the sliding correlation C(t, t_w) of its contact snapshots with the paper's
// stretched-exponential fit for each waiting time (src/analysis/sliding_correlation.hpp).
//
// Lifecycle: one call per command, on the command's thread. Errors: record::RecorderError from reading the
// file, which the caller reports as an unreadable file (exit 5).
#pragma once

#include <ostream>
#include <string>

namespace pressrig::cli {

void analyze_dem_run(const std::string& path, bool json, std::ostream& out);

}  // namespace pressrig::cli
