// bench_dem: pressrig's DEM core against LAMMPS on the same packing and physics, side by side.
//   bench_dem [packed.data] [steps] [lammps input] [rounds]   (defaults: ../shared/bench/lammps/, 10000, 3)
// Alternates pressrig on 1 thread and LAMMPS (`lmp`, if installed) on 1 rank `rounds` times, both pinned to
// core 0. Then runs, in child processes and `rounds` times each: pressrig on 2 threads under each OpenMP wait
// policy with LAMMPS on 2 MPI ranks (`mpirun -np 2`, if installed) between them, pressrig on 1 thread pinned
// to each core, and two 1-thread copies at once (one per core: the machine's ceiling for 2 threads); then, in
// this process, 15 rounds of 2000-step runs of one system on 1 thread pinned to each core and on 2 threads
// (the paired speed-up, over the faster core of each round and over the mean of its two cores). Prints the
// contact (virial) pressure traces, particle-steps/s per core (best and median), the ratios on 1 and on 2
// cores, LAMMPS's own 2-rank speed-up and its 1- and 2-rank final pressures. Not a test: figures only.
//   bench_dem --scaling [packed.data] [lammps input]
// Replicates the packing (N = 4000, 32k, 256k, 1M), lets the four systems take turns for 7 rounds and prints
// the cost per particle-step on one thread pinned to core 0 (grains sorted by cell; best, median and range),
// its ratio to N = 32k (of the bests, and the median of each round's ratio), and the resident memory per
// particle. LAMMPS runs the same replicated packing (`replicate` after the input's read_data) on 1 rank on
// the same core in the first 3 rounds, and the same table is printed for it, with the speed ratio at each
// size. Then each size's 2-thread speed-up, paired (7 rounds of runs on 1 thread on each core and on 2
// threads of the same system).
//   bench_dem --paired [packed.data] [pairs]
// The main run's paired 2-thread speed-up alone (default 15 pairs).
// On a machine shared with other jobs, OpenMP's spinning barriers collapse when there are more runnable
// threads than cores, hence both wait policies (see docs/dem.md).
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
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
  double memory_mbytes = 0.0;  // LAMMPS only: its own per-rank memory estimate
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

// Pins the calling thread (and the processes it starts: lmp inherits the mask) to one core until restore():
// the cores of a shared host differ by up to 2x, and unpinned runs land on either.
class CorePin {
 public:
  explicit CorePin(int core) {  // core < 0: pins nothing
    if (core < 0) return;
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(core, &one);
    pinned_ = sched_getaffinity(0, sizeof(original_), &original_) == 0 &&
              sched_setaffinity(0, sizeof(one), &one) == 0;
  }
  CorePin(const CorePin&) = delete;
  CorePin& operator=(const CorePin&) = delete;
  ~CorePin() { restore(); }
  void restore() {
    if (pinned_) sched_setaffinity(0, sizeof(original_), &original_);
    pinned_ = false;
  }
  bool pinned() const { return pinned_; }

 private:
  cpu_set_t original_;
  bool pinned_ = false;
};

// The 2-thread speed-up measured in pairs. One system runs `segment` steps on 1 thread pinned to core 0, then
// on 1 thread pinned to core 1, then on 2 threads, `rounds` times. Each pair is timed within a second or two,
// so the drift of this machine's speed from minute to minute cancels out of its ratio, and the ratio is taken
// over the faster of its two 1-thread runs: an unpinned 1-thread run lands on either core, and on this host
// they differ by up to 2x. Leaves the system on 1 thread. Each switch splits the grains into new chunks (one
// untimed step) in equal shares; the balancing moves them only every 64 steps, so segments shorter than that
// (large N) run unbalanced and understate the speed-up when the two cores differ.
struct PairedRuns {
  std::vector<double> speedups;     // 2-thread rate over the pair's faster 1-thread run, sorted
  std::vector<double> core_ratios;  // the pair's slower 1-thread time over its faster, sorted
  // 2-thread rate over the mean of the pair's two 1-thread rates, sorted: 2 is perfect however unequal the
  // cores are, where over the faster core the most two threads can reach is 1 + (slower core's rate /
  // faster core's rate).
  std::vector<double> over_mean_core;
  // over the faster core, in the pairs whose two 1-thread runs were within 5 % of each other: there the
  // machine gave two equal cores, and what is lost is the code's (sorted; may be empty)
  std::vector<double> equal_cores;
};
PairedRuns paired_speedups(DemSystem& system, long segment, int rounds) {
  const auto timed = [&](int threads, int core) {
    CorePin pin(core);
    system.set_threads(threads);
    system.run(1);  // the new chunks' border lists are built here, not in the timed segment
    const auto t0 = std::chrono::steady_clock::now();
    system.run(static_cast<std::uint64_t>(segment));
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  timed(1, 0);  // warm-up
  timed(2, -1);
  PairedRuns runs;
  for (int r = 0; r < rounds; ++r) {
    const double core0 = timed(1, 0), core1 = timed(1, 1);
    const double two = timed(2, -1);
    const double faster = std::min(core0, core1);
    runs.speedups.push_back(faster / two);
    runs.core_ratios.push_back(std::max(core0, core1) / faster);
    runs.over_mean_core.push_back(2.0 / (two * (1.0 / core0 + 1.0 / core1)));
    if (std::max(core0, core1) <= 1.05 * faster) runs.equal_cores.push_back(faster / two);
  }
  std::sort(runs.speedups.begin(), runs.speedups.end());
  std::sort(runs.core_ratios.begin(), runs.core_ratios.end());
  std::sort(runs.over_mean_core.begin(), runs.over_mean_core.end());
  std::sort(runs.equal_cores.begin(), runs.equal_cores.end());
  system.set_threads(1);
  return runs;
}
PairedRuns paired_speedups(const std::string& data, long segment, int rounds) {
  DemSystem system = bench::make_lammps_case(data, 1);
  return paired_speedups(system, segment, rounds);
}

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// "median M, quartiles Q1-Q3, range MIN-MAX" of the paired speed-ups, the median of the 1-thread runs' core
// ratio (slower / faster), the median speed-up over the mean core, and the median over the pairs whose cores
// were equal.
std::string paired_spread(const PairedRuns& runs) {
  const std::vector<double>& sorted = runs.speedups;
  char equal[64] = "none";
  if (!runs.equal_cores.empty())
    std::snprintf(equal, sizeof equal, "median %.2f", median_of(runs.equal_cores));
  char text[320];
  std::snprintf(
      text, sizeof text,
      "median %.2f, quartiles %.2f-%.2f, range %.2f-%.2f (1-thread time, slower core / faster: "
      "median %.2f; over the mean of the two cores: median %.2f; in the %zu of %zu pairs whose cores "
      "were within 5 %%: %s)",
      sorted[sorted.size() / 2], sorted[sorted.size() / 4], sorted[sorted.size() * 3 / 4], sorted.front(),
      sorted.back(), median_of(runs.core_ratios), median_of(runs.over_mean_core), runs.equal_cores.size(),
      sorted.size(), equal);
  return text;
}

// Runs LAMMPS on `ranks` MPI ranks in a scratch directory and reads its thermo table (step ... c_pv ...) and
// loop time.
bool run_lammps(const std::string& data, const std::string& input, long steps, int ranks, RunFigures& fig) {
  if (std::system("command -v lmp > /dev/null 2>&1") != 0) return false;
  const auto dir = std::filesystem::temp_directory_path() / "pressrig_bench_dem_lammps";
  std::filesystem::create_directories(dir);
  const std::string log = (dir / "log.lammps").string();
  // A run that fails without a non-zero status must not leave the previous run's table to be read.
  std::filesystem::remove(log);
  // OpenMPI refuses to start as root unless told; --bind-to core keeps each rank on its own core, as the
  // pinned pressrig runs are.
  const std::string launcher = ranks > 1 ? "mpirun -np " + std::to_string(ranks) + " --bind-to core " +
                                               (geteuid() == 0 ? "--allow-run-as-root " : "")
                                         : "";
  const std::string cmd = "cd '" + dir.string() + "' && " + launcher + "lmp -in '" + input +
                          "' -var nbench " + std::to_string(steps) + " -var data '" + data + "' -log '" +
                          log + "' -screen none < /dev/null > /dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0) return false;
  std::ifstream in(log);
  std::string line;
  bool table = false;
  int procs = 0;
  while (std::getline(in, line)) {
    if (line.rfind("Step", line.find_first_not_of(' ')) == line.find_first_not_of(' ') &&
        line.find("c_pv") != std::string::npos) {
      table = true;
      continue;
    }
    if (line.rfind("Loop time of", 0) == 0) {
      table = false;
      std::string on;
      std::istringstream(line.substr(13)) >> fig.seconds >> on >> procs;
      continue;
    }
    if (line.rfind("Per MPI rank memory allocation", 0) == 0) {
      std::istringstream(line.substr(line.find('=') + 1)) >> fig.memory_mbytes;
      continue;
    }
    if (table) {
      std::istringstream row(line);
      double step, time, ke, pv;
      if (row >> step >> time >> ke >> pv) fig.trace.push_back(pv);
    }
  }
  // An mpirun from another MPI than lmp's starts `ranks` separate 1-rank runs, each timing the whole job.
  if (fig.trace.empty() || procs != ranks) return false;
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

// The LAMMPS case replicated ka x kb x kc times (same law, drag, skin and dt).
DemSystem replicated_case(const std::string& data, int ka, int kb, int kc) {
  Packing base = read_lammps_data_file(data);
  const Vec3 length = base.box.length();
  ParticleSystem grains;
  for (int a = 0; a < ka; ++a)
    for (int b = 0; b < kb; ++b)
      for (int c = 0; c < kc; ++c)
        for (std::size_t i = 0; i < base.particles.size(); ++i) {
          const Vec3 shift(a * length.x(), b * length.y(), c * length.z());
          grains.add(base.particles.position[i] + shift, base.particles.radius[i], 2500.0);
        }
  Box box = base.box;
  box.hi = box.lo + Vec3(ka * length.x(), kb * length.y(), kc * length.z());
  DemSystem one = bench::make_lammps_case(data, 1);
  DemSettings settings = one.settings();
  settings.sort_grains = true;  // grains reordered by cell at each rebuild: locality for large N
  return DemSystem(std::move(grains), box, {}, one.grain_law(), one.wall_law(), one.drag(), settings);
}

// Writes a variant of the LAMMPS input to the temp directory under `name` and returns its path.
std::string write_lammps_variant(const std::string& name, const std::string& script) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << script;
  return path.string();
}

// The LAMMPS input with `replicate ka kb kc` after its read_data line, written to a scratch file; empty when
// the input has no read_data line.
std::string replicated_lammps_input(const std::string& input, int ka, int kb, int kc) {
  std::ifstream original(input);
  std::string line, script;
  bool replicated = false;
  while (std::getline(original, line)) {
    script += line + "\n";
    const auto first = line.find_first_not_of(" \t");
    if (!replicated && first != std::string::npos && line.compare(first, 9, "read_data") == 0) {
      script +=
          "replicate " + std::to_string(ka) + " " + std::to_string(kb) + " " + std::to_string(kc) + "\n";
      replicated = true;
    }
  }
  if (!replicated) return {};
  return write_lammps_variant("pressrig_bench_dem_replicate_" + std::to_string(ka) + "x" +
                                  std::to_string(kb) + "x" + std::to_string(kc) + ".lmp",
                              script);
}

// One size's costs [ns per particle-step], one per round, against the same rounds' costs at N = 32k.
void print_cost_row(std::size_t n, long steps, const std::vector<double>& cost,
                    const std::vector<double>& base, double bytes_per_grain) {
  std::vector<double> paired;
  for (std::size_t round = 0; round < cost.size(); ++round) paired.push_back(cost[round] / base[round]);
  const double best = *std::min_element(cost.begin(), cost.end());
  const double worst = *std::max_element(cost.begin(), cost.end());
  const double base_best = *std::min_element(base.begin(), base.end());
  char spread[64];
  std::snprintf(spread, sizeof spread, "%.1f (%.0f-%.0f)", median_of(cost), best, worst);
  std::printf("%10zu %8ld %22.1f %22s %18.2f %27.2f %12.0f\n", n, steps, best, spread, best / base_best,
              median_of(paired), bytes_per_grain);
}

void print_cost_header() {
  std::printf("%10s %8s %22s %22s %18s %27s %12s\n", "N", "steps", "ns/particle-step best", "median (range)",
              "cost/32k best", "cost/32k per round (median)", "bytes/grain");
}

int scaling(const std::string& data, const std::string& input) {
  std::printf(
      "bench_dem --scaling: cost on one thread (pressrig, then LAMMPS on 1 rank, both pinned to core 0),\n"
      "then pressrig's 2-thread speed-ups; load average before: %s\n",
      read_uptime().c_str());
  // 4000 x 1, 8, 64 and 250 grains: N = 4000, 32k, 256k and 1M. All four systems are built first and then
  // take turns, a segment each per round: this machine's speed drifts from minute to minute, and a slow
  // minute (another tenant filling the shared L3) costs the cache-resident sizes most, so sizes measured
  // one after the other are not comparable. Each round's costs are compared with that round's 32k cost.
  // LAMMPS, the anchor, runs the same replicated packing in the first rounds, after pressrig's four sizes:
  // how flat a mature code's cost stays on this machine, measured in the same minutes.
  constexpr int rounds = 7, lammps_rounds = 3;
  struct Size {
    std::array<int, 3> copies;
    std::unique_ptr<DemSystem> system;
    double bytes_per_grain = 0.0;
    long steps = 0, lammps_steps = 0;
    std::vector<double> cost, lammps_cost;  // ns per particle-step, one per round
    double lammps_bytes_per_grain = 0.0;
    std::string lammps_input;
  };
  std::vector<Size> sizes;
  for (const auto& copies : {std::array{1, 1, 1}, {2, 2, 2}, {4, 4, 4}, {10, 5, 5}}) {
    const double rss0 = resident_bytes();
    Size size;
    size.copies = copies;
    size.system = std::make_unique<DemSystem>(replicated_case(data, copies[0], copies[1], copies[2]));
    const double n = static_cast<double>(size.system->particles().size());
    size.bytes_per_grain = (resident_bytes() - rss0) / n;
    size.steps = std::max(10L, static_cast<long>(8.0e6 / n));
    // the input prints its thermo table every steps/10, which LAMMPS wants whole
    size.lammps_steps = std::max(20L, size.steps / 10 * 10);
    size.system->run(5);  // warm-up
    sizes.push_back(std::move(size));
  }
  const bool have_lammps = std::system("command -v lmp > /dev/null 2>&1") == 0;
  const std::string lammps_data = std::filesystem::absolute(data).string();
  CorePin pin(0);
  for (int round = 0; round < rounds; ++round) {
    for (auto& size : sizes) {
      const auto t0 = std::chrono::steady_clock::now();
      size.system->run(static_cast<std::uint64_t>(size.steps));
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      size.cost.push_back(1e9 * t / (static_cast<double>(size.system->particles().size()) * size.steps));
    }
    if (!have_lammps || round >= lammps_rounds) continue;
    for (auto& size : sizes) {
      if (round == 0)
        size.lammps_input = replicated_lammps_input(std::filesystem::absolute(input).string(), size.copies[0],
                                                    size.copies[1], size.copies[2]);
      RunFigures l;
      if (size.lammps_input.empty() || !run_lammps(lammps_data, size.lammps_input, size.lammps_steps, 1, l))
        continue;
      const double n = static_cast<double>(size.system->particles().size());
      size.lammps_cost.push_back(1e9 * l.seconds / (n * static_cast<double>(size.lammps_steps)));
      size.lammps_bytes_per_grain = l.memory_mbytes * 1024.0 * 1024.0 / n;
    }
  }
  const bool pinned = pin.pinned();
  pin.restore();
  std::printf("\npressrig, 1 thread%s:\n",
              pinned ? " pinned to core 0" : " (not pinned: sched_setaffinity failed)");
  print_cost_header();
  const Size& base = sizes[1];  // N = 32k
  for (const auto& size : sizes)
    print_cost_row(size.system->particles().size(), size.steps, size.cost, base.cost, size.bytes_per_grain);
  const bool lammps_complete = have_lammps && std::all_of(sizes.begin(), sizes.end(), [](const Size& size) {
                                 return size.lammps_cost.size() == static_cast<std::size_t>(lammps_rounds);
                               });
  if (lammps_complete) {
    std::printf("\nLAMMPS, 1 rank, same core (bytes/grain: LAMMPS's own memory estimate):\n");
    print_cost_header();
    for (const auto& size : sizes)
      print_cost_row(size.system->particles().size(), size.lammps_steps, size.lammps_cost, base.lammps_cost,
                     size.lammps_bytes_per_grain);
    std::printf("\n%10s   %s\n", "N", "pressrig / LAMMPS speed, 1 core (bests; medians)");
    for (const auto& size : sizes) {
      const std::vector<double> first(size.cost.begin(), size.cost.begin() + lammps_rounds);
      std::printf("%10zu   %.2f; %.2f\n", size.system->particles().size(),
                  *std::min_element(size.lammps_cost.begin(), size.lammps_cost.end()) /
                      *std::min_element(size.cost.begin(), size.cost.end()),
                  median_of(size.lammps_cost) / median_of(first));
    }
  } else if (!have_lammps) {
    std::printf("\nLAMMPS (lmp) not found: install with `apt-get install -y lammps` for the anchor\n");
  } else {
    std::printf("\nLAMMPS failed on a replicated input: no anchor figures\n");
  }
  // Then the 2-thread speed-up at each size, paired as in the main run: how much of the 2-core machine a
  // step of that size can use (a small system's step is short, so its fixed per-step costs weigh more).
  std::printf("\n%10s   %s\n", "N", "pressrig 2-thread speed-up, paired");
  for (auto& size : sizes)
    std::printf("%10zu   %s\n", size.system->particles().size(),
                paired_spread(paired_speedups(*size.system, size.steps, 7)).c_str());
  std::printf("load average after: %s\n", read_uptime().c_str());
  return 0;
}

// `bench_dem --paired [packed.data] [pairs]`: the main run's paired 2-thread speed-up alone (2000-step
// segments at N = 4000): a minute's measurement, quick to repeat.
int paired_only(const std::string& data, int pairs) {
  std::printf(
      "bench_dem --paired: %d rounds of 2000-step runs on 1 thread pinned to each core and on 2 threads;\n"
      "load average before: %s\n",
      pairs, read_uptime().c_str());
  std::printf("speed-up over the faster core: %s\n",
              paired_spread(paired_speedups(data, 2000, pairs)).c_str());
  return 0;
}

}  // namespace

// The fastest of several runs (seconds > 0), and the median.
RunFigures best(const std::vector<RunFigures>& runs) {
  RunFigures out;
  out.seconds = -1.0;
  for (const auto& r : runs)
    if (r.seconds > 0.0 && (out.seconds < 0.0 || r.seconds < out.seconds)) out = r;
  return out;
}
RunFigures median(std::vector<RunFigures> runs) {
  std::erase_if(runs, [](const RunFigures& r) { return !(r.seconds > 0.0); });
  if (runs.empty()) {
    RunFigures none;
    none.seconds = -1.0;
    return none;
  }
  std::sort(runs.begin(), runs.end(), [](const auto& a, const auto& b) { return a.seconds < b.seconds; });
  return runs[runs.size() / 2];
}

// Child mode: `bench_dem --pressrig-only THREADS CPU DATA STEPS` runs pressrig alone (pinned to CPU unless it
// is -1) under the caller's OMP_WAIT_POLICY, which libgomp reads only at start-up, and prints one line:
// "seconds final_pressure".
int pressrig_only(int argc, char** argv) {
  if (argc < 6) return 64;
  const int threads = std::atoi(argv[2]);
  const int cpu = std::atoi(argv[3]);
  const CorePin pin(cpu);  // for the child's whole life
  if (cpu >= 0 && !pin.pinned()) return 1;
  run_pressrig(argv[4], 2000, threads);  // warm-up: a fresh process's first run is up to 20 % slower
  const RunFigures fig = run_pressrig(argv[4], std::atol(argv[5]), threads);
  std::printf("%.17g %.17g\n", fig.seconds, fig.final_pressure);
  return 0;
}

// Starts the child mode in the background; its figures are read by collect_child.
FILE* start_child(const char* self, const std::string& policy, int threads, int cpu, const std::string& data,
                  long steps) {
  const std::string cmd = "OMP_WAIT_POLICY=" + policy + " '" + self + "' --pressrig-only " +
                          std::to_string(threads) + " " + std::to_string(cpu) + " '" + data + "' " +
                          std::to_string(steps);
  return popen(cmd.c_str(), "r");
}

// Reads a child's line and waits for it; seconds < 0 when it failed.
RunFigures collect_child(FILE* out) {
  RunFigures fig;
  fig.seconds = -1.0;
  if (!out) return fig;
  if (std::fscanf(out, "%lf %lf", &fig.seconds, &fig.final_pressure) != 2) fig.seconds = -1.0;
  if (pclose(out) != 0) fig.seconds = -1.0;
  return fig;
}

RunFigures pressrig_child(const char* self, const std::string& policy, int threads, int cpu,
                          const std::string& data, long steps) {
  return collect_child(start_child(self, policy, threads, cpu, data, steps));
}

// Two children at once, one per core, each alone on its data: what this machine gives two copies of the job
// that share nothing but the hardware. Their combined rate is the ceiling for 2 threads.
std::pair<RunFigures, RunFigures> two_copies_at_once(const char* self, const std::string& data, long steps) {
  FILE* first = start_child(self, "passive", 1, 0, data, steps);
  FILE* second = start_child(self, "passive", 1, 1, data, steps);
  return {collect_child(first), collect_child(second)};
}

int usage() {
  std::fprintf(stderr,
               "usage: bench_dem [packed.data] [steps] [lammps input] [rounds]\n"
               "       bench_dem --scaling [packed.data] [lammps input]\n"
               "       bench_dem --paired [packed.data] [pairs]\n");
  return 2;
}

int run_bench(int argc, char** argv);

int main(int argc, char** argv) {
  try {
    return run_bench(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_dem: %s\n", e.what());
    return 1;
  }
}

// The packing and LAMMPS input shipped beside the project (../shared/bench/lammps/).
constexpr const char* default_data = "/work/shared/bench/lammps/packed.data";
constexpr const char* default_input = "/work/shared/bench/lammps/in.hm_bench_from_data.lmp";

int run_bench(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "--pressrig-only") return pressrig_only(argc, argv);
  if (argc > 1 && std::string(argv[1]) == "--paired")
    return paired_only(argc > 2 ? argv[2] : default_data, argc > 3 ? std::max(1, std::atoi(argv[3])) : 15);
  if (argc > 1 && argv[1][0] == '-' && std::string(argv[1]) != "--scaling") return usage();
  if (argc > 1 && std::string(argv[1]) == "--scaling")
    return scaling(argc > 2 ? argv[2] : default_data, argc > 3 ? argv[3] : default_input);
  const std::string data = argc > 1 ? argv[1] : default_data;
  const long steps = argc > 2 ? std::atol(argv[2]) : 10000;
  const std::string input = argc > 3 ? argv[3] : default_input;
  const int rounds = argc > 4 ? std::max(1, std::atoi(argv[4])) : 3;
  const double n = static_cast<double>(read_lammps_data_file(data).particles.size());
  const char* self = "/proc/self/exe";
  const std::string self_path = std::filesystem::read_symlink(self).string();

  std::printf("bench_dem: %s, N = %.0f, %ld steps, dt = 1e-8 s, %d rounds; load average before: %s\n",
              data.c_str(), n, steps, rounds, read_uptime().c_str());
  // This machine's speed drifts by 10-30 % from minute to minute: every configuration runs `rounds` times,
  // pressrig and LAMMPS alternating, and the best and the median of each are compared.
  // Both 1-thread contenders run pinned to the same core. The mask is restored for what follows.
  CorePin pin(0);
  const bool pinned = pin.pinned();
  run_pressrig(data, 2000, 1);  // warm-up: a fresh process's first run is up to 20 % slower
  // lmp runs in a scratch directory, so it is given absolute paths
  const std::string lammps_data = std::filesystem::absolute(data).string();
  const std::string lammps_input = std::filesystem::absolute(input).string();
  std::vector<RunFigures> ones, lammps_runs;
  bool have_lammps = true;
  for (int r = 0; r < rounds; ++r) {
    ones.push_back(run_pressrig(data, steps, 1));
    RunFigures l;
    if (have_lammps && run_lammps(lammps_data, lammps_input, steps, 1, l))
      lammps_runs.push_back(l);
    else
      have_lammps = false;
  }
  ones.push_back(run_pressrig(data, steps, 1));
  pin.restore();
  // Two threads under each OpenMP wait policy, and one thread pinned to each core: on a shared host the two
  // cores are not equally fast, and the speed-up is also given against what the two cores do alone.
  // LAMMPS on 2 ranks takes its turn between pressrig's two 2-thread runs of each round, so that the 2-core
  // ratio compares runs made in the same minutes.
  std::vector<RunFigures> actives, passives, core0s, core1s, pairs, lammps2_runs;
  const bool have_mpirun = std::system("command -v mpirun > /dev/null 2>&1") == 0;
  bool have_lammps2 = have_lammps && have_mpirun;
  for (int r = 0; r < rounds; ++r) {
    actives.push_back(pressrig_child(self_path.c_str(), "active", 2, -1, data, steps));
    RunFigures l;
    if (have_lammps2 && run_lammps(lammps_data, lammps_input, steps, 2, l))
      lammps2_runs.push_back(l);
    else
      have_lammps2 = false;
    passives.push_back(pressrig_child(self_path.c_str(), "passive", 2, -1, data, steps));
    core0s.push_back(pressrig_child(self_path.c_str(), "passive", 1, 0, data, steps));
    core1s.push_back(pressrig_child(self_path.c_str(), "passive", 1, 1, data, steps));
    // as one run whose rate is the two copies' rates added
    const auto [first, second] = two_copies_at_once(self_path.c_str(), data, steps);
    RunFigures pair;
    pair.seconds = first.seconds > 0.0 && second.seconds > 0.0
                       ? 1.0 / (1.0 / first.seconds + 1.0 / second.seconds)
                       : -1.0;
    pairs.push_back(pair);
  }
  const RunFigures& one = ones.front();
  const RunFigures lammps = have_lammps ? best(lammps_runs) : RunFigures{};
  const RunFigures active = best(actives), passive = best(passives), core0 = best(core0s),
                   core1 = best(core1s);
  const RunFigures& two = active;
  // The same input with LAMMPS's incremental tangential model (mindlin/force), which is pressrig's law.
  RunFigures lammps_force;
  bool have_force = false;
  if (have_lammps) {
    std::ifstream original(lammps_input);
    std::stringstream text;
    text << original.rdbuf();
    std::string script = text.str();
    const std::string from = "tangential mindlin NULL", to = "tangential mindlin/force NULL";
    if (const auto at = script.find(from); at != std::string::npos) {
      script.replace(at, from.size(), to);
      have_force =
          run_lammps(lammps_data, write_lammps_variant("pressrig_bench_dem_mindlin_force.lmp", script), steps,
                     1, lammps_force);
    }
  }

  std::printf("\n%8s %16s %16s\n", "step", "pressrig 1 thr", "LAMMPS");
  for (std::size_t k = 0; k < one.trace.size(); ++k)
    std::printf("%8ld %16.2f %16s\n", static_cast<long>(k) * std::max(1L, steps / 10), one.trace[k],
                have_lammps && k < lammps.trace.size() ? std::to_string(lammps.trace[k]).c_str() : "-");

  auto rate = [&](const RunFigures& f) {
    return f.seconds > 0.0 ? n * static_cast<double>(steps) / f.seconds : 0.0;
  };
  const double ps1 = rate(best(ones));
  std::printf("\npressrig 1 thread : %.3e particle-steps/s best of %zu (median %.3e), %zu list builds; %s\n",
              ps1, ones.size(), rate(median(ones)), one.rebuilds,
              pinned ? "it and LAMMPS on 1 rank pinned to core 0" : "not pinned (sched_setaffinity failed)");
  std::printf("pressrig 1 thread pinned: core 0 %.3e, core 1 %.3e particle-steps/s\n", rate(core0),
              rate(core1));
  const double cores_alone = rate(core0) + rate(core1);
  // The cores of a shared host differ by up to 40 %: the speed-up over the faster one alone is the
  // conservative figure.
  const double faster_core = std::max(rate(core0), rate(core1));
  const double ceiling = rate(best(pairs));
  std::printf(
      "two 1-thread copies at once, one per core: %.3e particle-steps/s together, %.2f x 1 thread (the "
      "machine's own 2-core scaling of this job)\n",
      ceiling, ceiling / ps1);
  for (const auto& [name, f] :
       {std::pair<const char*, const RunFigures&>{"active ", active}, {"passive", passive}})
    std::printf(
        "pressrig 2 threads, OMP_WAIT_POLICY=%s: %.3e particle-steps/s, speed-up %.2f over 1 thread, "
        "%.2f over the faster core alone, %.2f over the mean core alone, %.0f %% of the two copies\n",
        name, rate(f), rate(f) / ps1, faster_core > 0.0 ? rate(f) / faster_core : 0.0,
        cores_alone > 0.0 ? 2.0 * rate(f) / cores_alone : 0.0,
        ceiling > 0.0 ? 100.0 * rate(f) / ceiling : 0.0);
  std::printf("1 vs 2 threads final pressure difference: %.3e Pa (active), %.3e Pa (passive)\n",
              one.final_pressure - active.final_pressure, one.final_pressure - passive.final_pressure);
  std::printf(
      "pressrig 2 threads, paired with 1 thread on each core in this process (15 pairs of 2000-step runs, "
      "over the faster core of each pair, libgomp's default wait policy): speed-up %s\n",
      paired_spread(paired_speedups(data, 2000, 15)).c_str());
  if (have_lammps) {
    const double psl = rate(lammps);
    std::printf("LAMMPS 1 rank     : %.3f s, %.3e particle-steps/s per core best of %zu (median %.3e)\n",
                lammps.seconds, psl, lammps_runs.size(), rate(median(lammps_runs)));
    std::printf(
        "ratio pressrig/LAMMPS per core: 1 thread %.2f (medians %.2f), 2 threads (active) vs 1 rank %.2f\n",
        ps1 / psl, rate(median(ones)) / rate(median(lammps_runs)), rate(two) / 2.0 / psl);
    std::printf("final pressure: pressrig %.2f Pa, LAMMPS %.2f Pa, difference %+.3f %%\n", one.final_pressure,
                lammps.final_pressure, 100.0 * (one.final_pressure / lammps.final_pressure - 1.0));
    if (have_force)
      std::printf(
          "LAMMPS with tangential mindlin/force (pressrig's incremental law): %.2f Pa, difference %+.2e %%\n",
          lammps_force.final_pressure, 100.0 * (one.final_pressure / lammps_force.final_pressure - 1.0));
    if (have_lammps2) {
      const RunFigures lammps2 = best(lammps2_runs);
      const double psl2 = rate(lammps2), psl2_median = rate(median(lammps2_runs));
      std::printf(
          "LAMMPS 2 ranks    : %.3f s, %.3e particle-steps/s best of %zu (median %.3e), %.3e per core; "
          "speed-up %.2f over 1 rank (medians %.2f)\n",
          lammps2.seconds, psl2, lammps2_runs.size(), psl2_median, psl2 / 2.0, psl2 / psl,
          psl2_median / rate(median(lammps_runs)));
      // The policy is chosen once, by the best run, so that best and median ratios describe the same runs.
      const bool passive_wins = rate(passive) > rate(active);
      const double ps2 = rate(passive_wins ? passive : active);
      const double ps2_median = rate(median(passive_wins ? passives : actives));
      std::printf(
          "ratio pressrig 2 threads (OMP_WAIT_POLICY=%s, the faster by best) / LAMMPS 2 ranks: %.2f "
          "(medians %.2f)\n",
          passive_wins ? "passive" : "active", ps2 / psl2, ps2_median / psl2_median);
      // 1 and 2 ranks differ only in the order of the sums; the log keeps 8 significant digits.
      double largest = 0.0;
      for (std::size_t k = 0; k < std::min(lammps.trace.size(), lammps2.trace.size()); ++k)
        largest = std::max(largest, std::abs(lammps2.trace[k] / lammps.trace[k] - 1.0));
      std::printf(
          "LAMMPS final pressure: 1 rank %.2f Pa, 2 ranks %.2f Pa, difference %+.1e %% (largest over the "
          "trace %.1e %%)\n",
          lammps.final_pressure, lammps2.final_pressure,
          100.0 * (lammps2.final_pressure / lammps.final_pressure - 1.0), 100.0 * largest);
    } else if (!have_mpirun) {
      std::printf(
          "LAMMPS on 2 ranks skipped: mpirun not found; install with `apt-get install -y openmpi-bin` (the "
          "lammps package pulls it in)\n");
    } else {
      std::printf("LAMMPS on 2 ranks (mpirun -np 2 --bind-to core lmp) failed: no 2-rank figures\n");
    }
  } else {
    std::printf(
        "LAMMPS (lmp) not found or failed: install with `apt-get install -y lammps` for the comparison\n");
  }
  std::printf("load average after: %s\n", read_uptime().c_str());
  return 0;
}
