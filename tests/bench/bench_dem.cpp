// bench_dem: pressrig's DEM core against LAMMPS on the same packing and physics, side by side.
//   bench_dem [packed.data] [steps] [lammps input]   (defaults: ../shared/bench/lammps/, 10000 steps)
// Runs pressrig on 1 and 2 threads, then LAMMPS (`lmp`, if installed) on 1 rank, and prints the contact
// (virial) pressure traces, particle-steps/s per core and the ratios. Not a test: it prints figures only.
//   bench_dem --scaling [packed.data]
// Replicates the packing k x k x k times (N = 4000 k^3 up to 864k) and prints the cost per particle-step on
// one thread (grains sorted by cell) and the resident memory per particle.
// On a machine shared with other jobs, OpenMP's spinning barriers collapse when there are more runnable
// threads than cores; run with OMP_WAIT_POLICY=passive there (see docs/dem.md).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "sim/dem/measurements.hpp"
#include "tests/bench/bench_dem_lammps_case.hpp"

namespace {

using namespace pressrig::dem;

struct RunFigures {
  double seconds = 0.0;
  double final_pressure = 0.0;
  std::vector<double> trace;
  std::size_t rebuilds = 0;
};

RunFigures run_pressrig(const std::string& data, long steps, int threads) {
  DemSystem system = bench::make_lammps_case(data, threads);
  RunFigures fig;
  fig.trace.push_back(stress(system).contact_pressure());
  const long chunk = std::max(1L, steps / 10);
  double seconds = 0.0;
  for (long done = 0; done < steps; done += chunk) {
    const auto t0 = std::chrono::steady_clock::now();
    system.run(static_cast<std::uint64_t>(std::min(chunk, steps - done)));
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    fig.trace.push_back(stress(system).contact_pressure());
  }
  fig.seconds = seconds;
  fig.final_pressure = fig.trace.back();
  fig.rebuilds = system.neighbours().rebuild_count();
  return fig;
}

// Runs LAMMPS in a scratch directory and reads its thermo table (step ... c_pv ...) and loop time.
bool run_lammps(const std::string& data, const std::string& input, long steps, RunFigures& fig) {
  if (std::system("command -v lmp > /dev/null 2>&1") != 0) return false;
  const auto dir = std::filesystem::temp_directory_path() / "pressrig_bench_dem_lammps";
  std::filesystem::create_directories(dir);
  const std::string log = (dir / "log.lammps").string();
  const std::string cmd = "cd '" + dir.string() + "' && lmp -in '" + input + "' -var nbench " +
                          std::to_string(steps) + " -var data '" + data + "' -log '" + log +
                          "' -screen none > /dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0) return false;
  std::ifstream in(log);
  std::string line;
  bool table = false;
  while (std::getline(in, line)) {
    if (line.rfind("Step", line.find_first_not_of(' ')) == line.find_first_not_of(' ') && line.find("c_pv") != std::string::npos) {
      table = true;
      continue;
    }
    if (line.rfind("Loop time of", 0) == 0) {
      table = false;
      std::istringstream(line.substr(13)) >> fig.seconds;
      continue;
    }
    if (table) {
      std::istringstream row(line);
      double step, time, ke, pv;
      if (row >> step >> time >> ke >> pv) fig.trace.push_back(pv);
    }
  }
  if (fig.trace.empty()) return false;
  fig.final_pressure = fig.trace.back();
  return true;
}

std::string read_uptime() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

double resident_bytes() {
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") {
      double kb = 0.0;
      in >> kb;
      return kb * 1024.0;
    }
    std::getline(in, key);
  }
  return 0.0;
}

// The LAMMPS case replicated k times along each axis (same law, drag, skin and dt).
DemSystem replicated_case(const std::string& data, int k) {
  Packing base = read_lammps_data_file(data);
  const Vec3 length = base.box.length();
  ParticleSystem grains;
  for (int a = 0; a < k; ++a)
    for (int b = 0; b < k; ++b)
      for (int c = 0; c < k; ++c)
        for (std::size_t i = 0; i < base.particles.size(); ++i) {
          const Vec3 shift(a * length.x(), b * length.y(), c * length.z());
          grains.add(base.particles.position[i] + shift, base.particles.radius[i], 2500.0);
        }
  Box box = base.box;
  box.hi = box.lo + k * length;
  DemSystem one = bench::make_lammps_case(data, 1);
  DemSettings settings = one.settings();
  settings.sort_grains = true;  // grains reordered by cell at each rebuild: locality for large N
  return DemSystem(std::move(grains), box, {}, one.grain_law(), one.wall_law(), one.drag(), settings);
}

int scaling(const std::string& data) {
  std::printf("bench_dem --scaling: one thread, load average before: %s\n", read_uptime().c_str());
  std::printf("%10s %8s %14s %14s %12s\n", "N", "steps", "ns/particle-step", "p-steps/s", "bytes/grain");
  for (int k : {1, 2, 4, 6}) {
    const double rss0 = resident_bytes();
    DemSystem system = replicated_case(data, k);
    const double n = static_cast<double>(system.particles().size());
    const double bytes = (resident_bytes() - rss0) / n;
    const long steps = std::max(20L, static_cast<long>(8.0e6 / n));
    system.run(5);  // warm-up
    const auto t0 = std::chrono::steady_clock::now();
    system.run(static_cast<std::uint64_t>(steps));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%10.0f %8ld %14.1f %14.3e %12.0f\n", n, steps, 1e9 * s / (n * steps), n * steps / s, bytes);
  }
  std::printf("load average after: %s\n", read_uptime().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // libgomp reads its wait policy once, at start-up: re-run ourselves with passive waiting unless the caller
  // chose a policy. Spinning barriers collapse (0.06-0.2x) when other jobs share the two cores; passive
  // waiting costs a few microseconds per barrier on an idle machine.
  if (std::getenv("OMP_WAIT_POLICY") == nullptr) {
    setenv("OMP_WAIT_POLICY", "passive", 1);
    execv("/proc/self/exe", argv);
  }
  std::printf("OMP_WAIT_POLICY=%s\n", std::getenv("OMP_WAIT_POLICY"));
  if (argc > 1 && std::string(argv[1]) == "--scaling")
    return scaling(argc > 2 ? argv[2] : "/work/shared/bench/lammps/packed.data");
  const std::string data = argc > 1 ? argv[1] : "/work/shared/bench/lammps/packed.data";
  const long steps = argc > 2 ? std::atol(argv[2]) : 10000;
  const std::string input = argc > 3 ? argv[3] : "/work/shared/bench/lammps/in.hm_bench_from_data.lmp";
  const double n = static_cast<double>(read_lammps_data_file(data).particles.size());

  std::printf("bench_dem: %s, N = %.0f, %ld steps, dt = 1e-8 s; load average before: %s\n", data.c_str(), n,
              steps, read_uptime().c_str());
  const RunFigures one = run_pressrig(data, steps, 1);
  const RunFigures two = run_pressrig(data, steps, 2);
  RunFigures lammps;
  const bool have_lammps = run_lammps(std::filesystem::absolute(data).string(),
                                      std::filesystem::absolute(input).string(), steps, lammps);
  // The same input with LAMMPS's incremental tangential model (mindlin/force), which is pressrig's law.
  RunFigures lammps_force;
  bool have_force = false;
  if (have_lammps) {
    std::ifstream original(std::filesystem::absolute(input));
    std::stringstream text;
    text << original.rdbuf();
    std::string script = text.str();
    const std::string from = "tangential mindlin NULL", to = "tangential mindlin/force NULL";
    if (const auto at = script.find(from); at != std::string::npos) {
      script.replace(at, from.size(), to);
      const auto variant = std::filesystem::temp_directory_path() / "pressrig_bench_dem_mindlin_force.lmp";
      std::ofstream(variant) << script;
      have_force = run_lammps(std::filesystem::absolute(data).string(), variant.string(), steps, lammps_force);
    }
  }

  std::printf("\n%8s %16s %16s %16s\n", "step", "pressrig 1 thr", "pressrig 2 thr", "LAMMPS");
  for (std::size_t k = 0; k < one.trace.size(); ++k)
    std::printf("%8ld %16.2f %16.2f %16s\n", static_cast<long>(k) * std::max(1L, steps / 10), one.trace[k],
                two.trace[k],
                have_lammps && k < lammps.trace.size() ? std::to_string(lammps.trace[k]).c_str() : "-");

  const double ps1 = n * static_cast<double>(steps) / one.seconds;
  const double ps2 = n * static_cast<double>(steps) / two.seconds;
  std::printf("\npressrig 1 thread : %.3f s, %.3e particle-steps/s per core, %zu list builds\n", one.seconds, ps1,
              one.rebuilds);
  std::printf("pressrig 2 threads: %.3f s, %.3e particle-steps/s total, %.3e per core, speed-up %.2f\n",
              two.seconds, ps2, ps2 / 2.0, one.seconds / two.seconds);
  std::printf("1 vs 2 threads final pressure difference: %.3e Pa\n", one.final_pressure - two.final_pressure);
  if (have_lammps) {
    const double psl = n * static_cast<double>(steps) / lammps.seconds;
    std::printf("LAMMPS 1 rank     : %.3f s, %.3e particle-steps/s per core\n", lammps.seconds, psl);
    std::printf("ratio pressrig/LAMMPS per core: 1 thread %.2f, 2 threads %.2f\n", ps1 / psl, ps2 / 2.0 / psl);
    std::printf("final pressure: pressrig %.2f Pa, LAMMPS %.2f Pa, difference %+.3f %%\n", one.final_pressure,
                lammps.final_pressure, 100.0 * (one.final_pressure / lammps.final_pressure - 1.0));
    if (have_force)
      std::printf("LAMMPS with tangential mindlin/force (pressrig's incremental law): %.2f Pa, difference %+.2e %%\n",
                  lammps_force.final_pressure, 100.0 * (one.final_pressure / lammps_force.final_pressure - 1.0));
  } else {
    std::printf("LAMMPS (lmp) not found or failed: install with `apt-get install -y lammps` for the comparison\n");
  }
  std::printf("load average after: %s\n", read_uptime().c_str());
  return 0;
}
