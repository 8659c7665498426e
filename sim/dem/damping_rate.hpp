// How fast the system's viscous damping acts, against the time step's limit on it. Pure functions of a
// system between steps; called by the driving thread (the stability monitor), never by the force loop.
//
// Why: velocity-Verlet evaluates velocity-dependent forces with the half-step velocity, so over one step a
// damped mode's velocity is multiplied by (1 - lambda dt), lambda being the mode's damping rate (an
// eigenvalue of M^-1 C, C the damping matrix of the contacts and the drag). A mode with lambda dt > 2 grows
// by |1 - lambda dt| a step, whatever the elastic stiffness: with a spring as well, the step is stable only
// while (omega dt)^2 + 2 lambda dt < 4. The contact damping's coefficient grows with sqrt(overlap) and the
// modes of a dense packing add the dampers of all of a grain's contacts, so a scene can pass that limit at a
// time step chosen safely from the Rayleigh time: its kinetic energy then grows from the elastic energy, the
// packing unjams, and the total energy falls, so no energy check sees it.
#pragma once

#include <cstddef>
#include <vector>

#include "sim/dem/dem_system.hpp"

namespace pressrig::dem {

struct DampingRate {
  // The largest damping rate of one grain with every other grain held still: the largest eigenvalue of its
  // own 3 x 3 translational or rotational block of M^-1 C. A lower bound of the fastest rate [1/s].
  double one_grain = 0.0;
  std::size_t grain = 0;  // the grain that has it (index)
  // The fastest rate of all, lambda_max(M^-1 C), by Lanczos iteration on M^-1/2 C M^-1/2 (its estimates
  // rise to it from below, so each is a lower bound too) [1/s]; 0 when not iterated.
  double fastest = 0.0;
  int iterations = 0;
  bool iterated() const { return iterations > 0; }
};

// A cheap upper bound of the one-grain rate, summed while the caller visits the contacts anyway (the
// stability monitor's overlap pass): each grain's dampers taken at their larger coefficient, with its drag.
// Built, fed and read by one thread between steps.
class DampingScreen {
 public:
  explicit DampingScreen(const DemSystem& system);
  void add(const ContactView& contact);
  double bound() const;  // [1/s]; 0 without damping

 private:
  const DemSystem& system_;
  std::vector<double> translation_, spin_;  // summed coefficients [kg/s], [kg m^2/s]
  bool damped_ = false;
};

// The rates of `system`'s contacts as they were at its last force evaluation, and its drag. Iterates only
// when the one-grain rate reaches `iterate_from` [1/s] (pass 0 to always iterate), and stops early once a
// estimate reaches `stop_at` [1/s] (the limit: the verdict is then certain) or the estimates settle to
// 1e-7. At most `max_iterations` passes over the contacts.
DampingRate damping_rate(const DemSystem& system, double iterate_from, double stop_at,
                         int max_iterations = 200);

}  // namespace pressrig::dem
