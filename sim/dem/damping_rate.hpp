// How fast the system's viscous damping acts, against the time step's limit on it. Functions of a system
// between steps; called by the driving thread (the stability monitor), never during a run.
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
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "sim/dem/dem_system.hpp"

namespace pressrig::dem {

struct DampingRate {
  // The largest damping rate of one grain with every other grain held still: the largest eigenvalue of its
  // own 3 x 3 translational or rotational block of M^-1 C. A lower bound of the fastest rate [1/s].
  double one_grain = 0.0;
  std::size_t grain = 0;  // the grain that has it (index)
  // The fastest rate of all, lambda_max(M^-1 C), by Lanczos iteration on M^-1/2 C M^-1/2 [1/s]. Its
  // estimates rise to it from below, so it is a lower bound even when not converged.
  double fastest = 0.0;
  // An upper bound of the fastest rate that fails with a chance below kUpperBoundFailure over the random
  // start vector [1/s]: the lower of the two below (infinite when neither has one yet).
  double upper = std::numeric_limits<double>::infinity();
  // Its two parts, each failing with half that chance: the bound for any spectrum (Kuczynski-Wozniakowski)
  // and the one from this iteration's own Lanczos polynomial, far lower where the top modes are resolved.
  double upper_any_spectrum = std::numeric_limits<double>::infinity();
  double upper_polynomial = std::numeric_limits<double>::infinity();
  int iterations = 0;
  // The top Ritz pair's residual is 1e-6 of its value, or the subspace was invariant: `fastest` is then near
  // an eigenvalue, which is the largest unless the start missed that mode; only `upper` says how unlikely.
  bool converged = true;
};

// The chance that DampingRate::upper is below the true fastest rate, for one call.
inline constexpr double kUpperBoundFailure = 1e-9;

struct DampingRateOptions {
  // A limit to decide against: the iteration stops as soon as `upper` is below it (the rate is then below
  // it but for kUpperBoundFailure), and a rate that settles below it goes on until then. Without one, it
  // stops when the rate settles.
  std::optional<double> decide_below = std::nullopt;
  int max_iterations = 300;
};

// The rates of `system`'s contacts as they were at its last force evaluation, and of its drag, by at most
// `max_iterations` passes over the contacts. A caller that only asks whether the fastest rate is below a
// limit (the stability monitor, at 2/dt) gets its answer in 20 passes for a rate 1.5 times below it, where
// settling the rate takes 48-56 in a dense packing of 4000 grains; near the limit it takes more (60 for a
// rate 2 % below). The start vector is random, seeded from the system's step count, so a result is
// reproducible and two checks of a run do not share their start. Single-threaded; about 330 B a grain and
// 56 B a contact while it runs.
DampingRate damping_rate(const DemSystem& system, const DampingRateOptions& options = {});

// The Lanczos polynomial's upper bound of the largest eigenvalue: the lambda above `theta` (the top Ritz
// value) where p_k(lambda) = 1/gamma, p_k the characteristic polynomial of the tridiagonal matrix
// (`alpha`: its k diagonal entries; `beta`: the k norms beta_1 ... beta_k, the last being the one that would
// start step k + 1) over beta_1 ... beta_k. Holds when the start's component along the top mode is at least
// gamma. Exposed for tests.
double lanczos_polynomial_bound(std::span<const double> alpha, std::span<const double> beta, double theta,
                                double log_inverse_gamma);

// damping_rate for a caller that asks again and again (the stability monitor at each check): it keeps its
// buffers' capacity from one call to the next (about 330 B a grain and 56 B a contact of the largest system
// it was asked about, for its lifetime), none of their contents: each call builds everything from the
// system as it is then, and does not pay for fresh pages (a third of a 4000-grain check). One thread at a
// time.
class DampingRateFinder {
 public:
  DampingRateFinder();
  ~DampingRateFinder();
  DampingRateFinder(DampingRateFinder&&) noexcept;
  DampingRateFinder& operator=(DampingRateFinder&&) noexcept;
  DampingRate operator()(const DemSystem& system, const DampingRateOptions& options = {});

 private:
  struct Buffers;
  std::unique_ptr<Buffers> buffers_;
};

// An upper bound of the fastest rate, summed while the caller visits the contacts anyway (the stability
// monitor's overlap pass). C is the drag D plus the dampers; a damper between two grains is at most twice the
// dampers each would have alone ((a - b)^T c (a - b) <= 2 a^T c a + 2 b^T c b), so C <= D + 2 diag(each
// grain's own damper block), and the largest eigenvalue of a grain's own 6 x 6 block is at most the sum of
// its translational and spin blocks', each at most the sum of its dampers' larger coefficients (on the spin,
// r^2 c_t). Below the time step's limit it proves the step stable without iterating. Built, fed and read by
// one thread between steps.
class DampingScreen {
 public:
  explicit DampingScreen(const DemSystem& system);
  void add(const ContactView& contact);
  double bound() const;  // [1/s]; 0 without damping

 private:
  const DemSystem& system_;
  std::vector<double> translation_, spin_;  // the dampers' summed coefficients [kg/s], [kg m^2/s]
};

// How fast the damping can act, from its laws and the grains alone, for a check that cannot measure it: a
// system gone non-finite, or one whose instability came and went between two checks (contacts that formed
// and broke in a gas). Each grain is taken with one contact at `overlap`, as a fraction of its radius
// (the stability monitor's limit: the deepest a contact may go), with a partner like itself or a wall, and
// its rate bounded as DampingScreen bounds it. [1/s]
struct DampingReach {
  double one_contact = 0.0;  // the largest grain's rate with its drag and one such contact
  std::size_t grain = 0;     // the grain that has it (index)
};
DampingReach damping_reach(const DemSystem& system, double overlap);

}  // namespace pressrig::dem
