#include "sim/dem/stability.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <sstream>
#include <string>

#include "sim/dem/damping_rate.hpp"
#include "sim/dem/measurements.hpp"

namespace pressrig::dem {

namespace {

// Where the bound came from: the one-grain estimate that starts the iteration, or so many passes of it.
std::string after_iterations(int iterations) {
  if (iterations == 0) return "from the grains' own rates, before any iteration";
  return "after " + std::to_string(iterations) + (iterations == 1 ? " iteration" : " iterations");
}

// The cause to give a failure the damping may have made, where the damping check could not see it: a state
// gone non-finite, or an instability that came and went between two checks. Named when one contact at the
// overlap limit (damping_reach) is already past the time step's limit, and then beside `otherwise`, which
// it does not rule out. (A grain's fill of 12 such contacts, tried first, named the damping of blow-ups that
// a gamma_n of 12 to 50 did not cause, and that more damping prevented.)
std::string cause_with_damping(const DemSystem& system, double overlap_fraction,
                               const std::string& otherwise) {
  const double dt = system.settings().time_step;
  const DampingReach reach = damping_reach(system, overlap_fraction);
  if (!(reach.one_contact * dt >= 2.0)) return otherwise;
  std::ostringstream cause;
  // No time step is suggested: the rate is that of the deepest overlap allowed, which the contacts of most
  // runs are far from.
  cause << "contact damping or drag too strong for this time step: one contact at the overlap limit ("
        << 100.0 * overlap_fraction << " % of the radius) would damp grain "
        << system.particles().id[reach.grain] << " at " << reach.one_contact
        << " 1/s (rate x dt = " << reach.one_contact * dt
        << "; velocity-Verlet needs it below 2): less damping or a shorter step; or " << otherwise;
  return cause.str();
}

}  // namespace

StabilityMonitor::StabilityMonitor(StabilityLimits limits, double rayleigh_time)
    : limits_(limits), rayleigh_time_(rayleigh_time) {}

StabilityReport StabilityMonitor::check(const DemSystem& system) {
  const auto start = std::chrono::steady_clock::now();
  StabilityReport report = judge(system);
  ++cost_.checks;
  cost_.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

StabilityReport StabilityMonitor::judge(const DemSystem& system) {
  StabilityReport report;
  report.step = system.step_count();
  const auto& p = system.particles();
  const double dt_ratio = system.settings().time_step / rayleigh_time_;
  auto fail = [&](StabilityStatus status, const std::string& what, const std::string& cause) {
    std::ostringstream m;
    m << "DEM blow-up at step " << report.step << " (t = " << system.time() << " s): " << what
      << ". Likely cause: " << cause << " (dt = " << system.settings().time_step << " s = " << dt_ratio
      << " Rayleigh times).";
    report.status = status;
    report.message = m.str();
    return report;
  };
  auto with_damping = [&](const std::string& otherwise) {
    return cause_with_damping(system, limits_.max_overlap_fraction, otherwise);
  };
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!p.position[i].allFinite() || !p.velocity[i].allFinite() || !p.angular_velocity[i].allFinite() ||
        !p.force[i].allFinite())
      return fail(
          StabilityStatus::non_finite, "grain " + std::to_string(p.id[i]) + " has a non-finite state",
          with_damping(dt_ratio > 0.3 ? "time step too large for the contact stiffness"
                                      : "a NaN/Inf parameter or an extreme overlap in the initial packing"));
    // finite, but so fast that its energy (and with it the kinetic stress) overflows
    const double energy = p.mass[i] * (p.velocity[i].squaredNorm() +
                                       p.angular_velocity[i].squaredNorm() * p.radius[i] * p.radius[i]);
    if (!std::isfinite(energy)) {
      std::ostringstream what;
      what << "grain " << p.id[i] << " has velocity components up to " << p.velocity[i].cwiseAbs().maxCoeff()
           << " m/s and spin components up to " << p.angular_velocity[i].cwiseAbs().maxCoeff()
           << " rad/s: its kinetic energy is not a finite number";
      return fail(
          StabilityStatus::non_finite, what.str(),
          with_damping("a grain's velocity or spin in the scene is absurdly large, or the time step far "
                       "too large"));
    }
  }
  double worst = 0.0;
  std::string worst_pair;
  std::optional<DampingScreen> screen;
  if (limits_.check_damping) screen.emplace(system);
  system.for_each_contact([&](const ContactView& c) {
    if (screen) screen->add(c);
    const double r =
        c.j >= 0 ? std::min(p.radius[c.i], p.radius[static_cast<std::size_t>(c.j)]) : p.radius[c.i];
    if (c.overlap / r > worst) {
      worst = c.overlap / r;
      worst_pair = "grain " + std::to_string(p.id[c.i]) +
                   (c.j >= 0 ? " and grain " + std::to_string(p.id[static_cast<std::size_t>(c.j)])
                             : " and wall " + system.walls()[static_cast<std::size_t>(-c.j - 1)].name);
    }
  });
  if (worst > limits_.max_overlap_fraction) {
    std::ostringstream what;
    what << "overlap of " << worst_pair << " reached " << 100.0 * worst << " % of the radius (limit "
         << 100.0 * limits_.max_overlap_fraction << " %)";
    return fail(
        StabilityStatus::excessive_overlap, what.str(),
        with_damping(dt_ratio > 0.3
                         ? "time step too large: contacts are crossed in too few steps"
                         : "loading too fast or too hard for the material (walls/box driven too fast?)"));
  }
  if (screen && screen->bound() >= 2.0 / system.settings().time_step) {
    // the bound cannot prove the step stable: find the fastest rate itself
    const double dt = system.settings().time_step;
    // Stable once the upper bound is below the limit (but for a chance of 1e-9; the next check starts
    // afresh): a settled rate is near an eigenvalue, not surely the largest. A rate at the limit or above it
    // is a lower bound, so it proves the step unstable; so does one that 300 passes leave undecided, which
    // can happen only within about 0.3 % of the limit.
    const DampingRate rate = damping_rate_(system, {.decide_below = 2.0 / dt});
    ++cost_.damping_iterated;
    cost_.damping_iterations += static_cast<std::uint64_t>(rate.iterations);
    if (rate.upper * dt >= 2.0) {
      std::ostringstream what, cause;
      if (rate.fastest * dt >= 2.0 && rate.converged)
        what << "the damping's fastest mode, at a rate of " << rate.fastest << " 1/s, grows by a factor "
             << rate.fastest * dt - 1.0 << " a step (rate x dt = " << rate.fastest * dt
             << "; velocity-Verlet needs it below 2)";
      else if (rate.fastest * dt >= 2.0)
        what << "the damping's fastest mode grows: its rate is at least " << rate.fastest << " 1/s "
             << after_iterations(rate.iterations) << " (rate x dt >= " << rate.fastest * dt
             << "; velocity-Verlet needs it below 2)";
      else
        what << "the damping's fastest rate could not be shown below the time step's limit: "
             << after_iterations(rate.iterations) << " it is at least " << rate.fastest
             << " 1/s (rate x dt >= " << rate.fastest * dt << ") and at most " << rate.upper
             << " 1/s (rate x dt <= " << rate.upper * dt << "; velocity-Verlet needs it below 2)";
      what << "; grain " << p.id[rate.grain] << " alone is damped at " << rate.one_grain << " 1/s";
      // the step to suggest: from the rate found when it is past the limit, from its upper bound when the
      // check could only not rule out that it is (the rate itself would suggest a longer step than this one)
      const double suggested = 2.0 / (rate.fastest * dt >= 2.0 ? rate.fastest : rate.upper);
      cause << "contact damping or drag too strong for this time step: dt below " << suggested << " s ("
            << suggested / rayleigh_time_
            << " Rayleigh times; a little less with the contacts' stiffness), or less damping";
      return fail(StabilityStatus::damping_unstable, what.str(), cause.str());
    }
  }
  if (limits_.check_energy) {
    const double energy = kinetic_energy(p).total() + contact_elastic_energy(system);
    // Booked by the force loop at every step: sampling the walls' power at the checks alone missed a contact
    // that opened and closed between two of them (a plate's whole impact, taken for a blow-up).
    const double work_so_far = wall_work(system);
    if (primed_) {
      const double work = work_so_far - last_wall_work_;
      const double scale = std::max({last_energy_, 1e-3 * first_energy_, 1e-300});
      if (energy - last_energy_ - work > limits_.max_energy_growth * scale) {
        std::ostringstream what;
        what << "energy grew from " << last_energy_ << " J to " << energy << " J with " << work
             << " J of wall work";
        return fail(
            StabilityStatus::energy_growth, what.str(),
            with_damping(dt_ratio > 0.3
                             ? "time step too large: the integrator pumps energy into stiff contacts"
                             : "an energy source: check damping signs, wall motion or box deformation"));
      }
    } else {
      first_energy_ = energy;
      primed_ = true;
    }
    last_energy_ = energy;
    last_wall_work_ = work_so_far;
  }
  return report;
}

StabilityReport run_checked(DemSystem& system, std::uint64_t steps, std::uint64_t check_every,
                            StabilityMonitor& monitor) {
  StabilityReport report = monitor.check(system);
  const std::uint64_t every = std::max<std::uint64_t>(1, check_every);
  for (std::uint64_t done = 0; done < steps && report.ok(); done += every) {
    system.run(std::min(every, steps - done));
    report = monitor.check(system);
  }
  return report;
}

}  // namespace pressrig::dem
