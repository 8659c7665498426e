// bench_dem_accuracy: what a time step buys. For a range of dt, the cost of simulating a given time against
// the error left, in two cases, and where each case stops running (the stability monitor):
//  - the binary impact of sim/dem/scenes/impact_glass_spheres.json (Chung & Ooi test 1), run through the
//    scene file: d_max, t_c and the rebound velocity against Hertz, and the steps one contact takes;
//  - the LAMMPS comparison packing (packed.data, 4000 grains, damped, about 1 MPa) on one thread pinned to
//    core 0: the contact pressure after 50 us against the finest dt's, and the wall time per simulated us.
// Not a test: figures only (docs/dem.md, "Stability and the time step").
//   bench_dem_accuracy [packed.data]
#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <numbers>
#include <string>
#include <vector>

#include "dem_scene/load_scene.hpp"
#include "sim/dem/measurements.hpp"
#include "sim/dem/stability.hpp"
#include "sim/dem/time_scales.hpp"
#include "tests/bench/bench_dem_lammps_case.hpp"
#include "tests/dem/impact_runner.hpp"

namespace {

using namespace pressrig::dem;

double seconds_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// A bar whose length grows with log10(error) from 1e-7 (empty) to 1 (50 characters).
std::string log_bar(double error) {
  const double decades = std::clamp(std::log10(std::max(error, 1e-7)) + 7.0, 0.0, 7.0);
  return std::string(static_cast<std::size_t>(std::lround(decades / 7.0 * 50.0)), '#');
}

// The peak of a sampled curve: a parabola through the largest sample and its two neighbours, so that the
// error charted is the integrator's and not where the steps happened to fall around the peak.
double interpolated_peak(const std::vector<double>& y) {
  const auto k = static_cast<std::size_t>(std::max_element(y.begin(), y.end()) - y.begin());
  if (k == 0 || k + 1 >= y.size()) return y[k];
  const double curvature = y[k - 1] - 2.0 * y[k] + y[k + 1];
  if (!(curvature < 0.0)) return y[k];
  const double offset = 0.5 * (y[k - 1] - y[k + 1]) / curvature;
  return y[k] - 0.25 * (y[k - 1] - y[k + 1]) * offset;
}

void impact_chart() {
  const Scene base = pressrig::dem_scene::load_scene_file(std::string(PRESSRIG_DEM_SCENES_DIR) +
                                                          "/impact_glass_spheres.json")
                         .scene;
  const ListedGrain& a = base.particles.grains[0];
  const ListedGrain& b = base.particles.grains[1];
  const double v = (a.velocity - b.velocity).norm();
  const testing::HertzImpact theory{pair_moduli(base.material, base.material).e_star, a.radius / 2,
                                    testing::sphere_mass(a.radius, base.material.density) / 2, v};
  const double d_max = theory.max_overlap();
  // exact: t_c = 2 (d_max / v) * integral_0^1 (1 - x^(5/2))^(-1/2) dx = 2.9432 d_max / v; written with the
  // moduli it is 2.8683 (m*^2 / (R* E*^2 v))^(1/5), of which Chung & Ooi's 2.87 (HertzImpact) is the rounding
  const double t_c = 2.0 * d_max / v * std::tgamma(1.4) * std::sqrt(std::numbers::pi) / std::tgamma(0.9);
  const double gap = (b.position - a.position).norm() - a.radius - b.radius;
  const double t_r = rayleigh_time(base.material, a.radius);
  std::printf(
      "Binary impact (%s): glass, R = %.0f mm, %.0f m/s relative; Hertz d_max = %.4g m, t_c = %.4g s,\n"
      "t_R = %.4g s. Errors relative to Hertz: d_max from a parabola through the samples around the peak; "
      "t_c\n"
      "from the first and last touching steps, each extended to zero overlap at that step's approach speed;\n"
      "the rebound velocity against the incoming one (elastic).\n",
      base.name.c_str(), a.radius * 1e3, v, d_max, t_c, t_r);
  std::printf("%9s %9s %9s %11s %11s %11s  %s\n", "dt/t_c", "dt/t_R", "steps/t_c", "d_max err", "t_c err",
              "rebound err", "log10 of the largest error, 1e-7 to 1");
  for (double steps_per_contact : {5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0}) {
    Scene s = base;
    s.time_step = t_c / steps_per_contact;
    s.steps = static_cast<std::uint64_t>(std::ceil((gap / v + 1.5 * t_c) / s.time_step)) + 2;
    s.thermo_every = s.steps;
    s.trajectory_every = 1;
    s.contacts_every = 1;
    s.check_every = 1;
    std::vector<double> overlaps;
    double first_touch = -1.0, last_touch = 0.0, first_overlap = 0.0, last_overlap = 0.0;
    std::uint64_t first_step = 0, last_step = 0;
    SceneCallbacks callbacks;
    callbacks.contacts = [&](std::uint64_t step, double time, const std::vector<ContactRow>& rows) {
      for (const ContactRow& c : rows) {
        overlaps.push_back(c.overlap);
        if (first_touch < 0.0) {
          first_touch = time;
          first_overlap = c.overlap;
          first_step = step;
        }
        last_touch = time;
        last_overlap = c.overlap;
        last_step = step;
      }
    };
    std::vector<double> relative_speed(s.steps + 1, v);  // per step, along the line of centres (x)
    Vec3 rebound = Vec3::Zero();
    callbacks.trajectory = [&](const std::vector<TrajectoryRow>& rows) {
      if (rows.size() != 2) return;
      relative_speed[rows[0].step] = std::abs((rows[0].velocity - rows[1].velocity).x());
      for (const TrajectoryRow& r : rows)
        if (r.id == 1) rebound = r.velocity;
    };
    const SceneResult result = run_scene(s, callbacks);
    if (!result.stability.ok()) {
      std::printf("%9.4f %9.4f %9.0f  stops: %s\n", 1.0 / steps_per_contact, s.time_step / t_r,
                  steps_per_contact, result.stability.message.c_str());
      continue;
    }
    if (overlaps.empty()) {
      std::printf("%9.4f %9.4f %9.0f  the grains never touched\n", 1.0 / steps_per_contact, s.time_step / t_r,
                  steps_per_contact);
      continue;
    }
    const double contact_time = (last_touch + last_overlap / relative_speed[last_step]) -
                                (first_touch - first_overlap / relative_speed[first_step]);
    const double errors[3] = {std::abs(interpolated_peak(overlaps) / d_max - 1.0),
                              std::abs(contact_time / t_c - 1.0),
                              (rebound - b.velocity).norm() / b.velocity.norm()};
    std::printf("%9.4f %9.4f %9.0f %11.2e %11.2e %11.2e  |%s\n", 1.0 / steps_per_contact, s.time_step / t_r,
                steps_per_contact, errors[0], errors[1], errors[2],
                log_bar(*std::max_element(errors, errors + 3)).c_str());
  }
}

void packing_chart(const std::string& data) {
  constexpr double simulated = 5e-5;  // s: the LAMMPS case's pressure is on its plateau by then
  const std::vector<double> dt_in_1e8_s = {0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0};
  DemSystem probe = bench::make_lammps_case(data, 1);
  const auto& radii = probe.particles().radius;
  const double t_r = shortest_rayleigh_time(Material{}, probe.particles()).time;
  std::printf(
      "\nDense packing (%s): %zu grains, 1 thread on core 0, the contact pressure after %.0f us against\n"
      "the finest dt's; t_R = %.4g s (the grains' shortest). The LAMMPS comparison runs at dt = 1e-8 s.\n",
      data.c_str(), radii.size(), simulated * 1e6, t_r);
  std::printf("%10s %8s %14s %16s %14s %11s  %s\n", "dt [s]", "dt/t_R", "steps", "wall s / sim us",
              "pressure [Pa]", "error", "log10 of the error, 1e-7 to 1");
  double reference = 0.0;
  for (double unit : dt_in_1e8_s) {
    DemSystem system = bench::make_lammps_case(data, 1);
    const double dt = unit * 1e-8;
    system.set_time_step(dt);
    const auto steps = static_cast<std::uint64_t>(std::llround(simulated / dt));
    StabilityMonitor monitor(StabilityLimits{}, t_r);
    const double start = seconds_now();
    const StabilityReport report = run_checked(system, steps, 100, monitor);
    const double wall = seconds_now() - start;
    if (!report.ok()) {
      std::printf("%10.3g %8.3f %14llu  stops: %s\n", dt, dt / t_r, static_cast<unsigned long long>(steps),
                  report.message.c_str());
      continue;
    }
    const double pressure = stress(system).contact_pressure();
    if (reference == 0.0) reference = pressure;
    const double error = std::abs(pressure / reference - 1.0);
    std::printf("%10.3g %8.3f %14llu %16.4f %14.2f %11.2e  |%s\n", dt, dt / t_r,
                static_cast<unsigned long long>(steps), wall / (simulated * 1e6), pressure, error,
                unit == dt_in_1e8_s.front() ? "(reference)" : log_bar(error).c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  cpu_set_t core0;
  CPU_ZERO(&core0);
  CPU_SET(0, &core0);
  sched_setaffinity(0, sizeof core0, &core0);
  const std::string data =
      argc > 1 ? argv[1] : std::string(PRESSRIG_SOURCE_DIR) + "/tests/data/lammps/packed.data";
  try {
    impact_chart();
    packing_chart(data);
  } catch (const std::exception& e) {  // a missing or malformed packing or scene file
    std::fprintf(stderr, "bench_dem_accuracy: %s\n", e.what());
    return 2;
  }
  return 0;
}
