// The sliding correlation of a DEM run (Brujic et al. 2005): at each contact snapshot the state vector s has
// one component per contact, +1 when it slides (|F_t| at mu F_n) and -1 when it sticks, and
// C(t, t_w) = <s(t + t_w) . s(t_w)> is taken over the contacts present at both times (matched by their pair
// of grain ids). t_w is the waiting time since the perturbation (the step strain), t the lag.
//
// Two forms of it: the plain mean of the products (1 at t = 0; it tends to <s>^2, not 0, when the contacts
// decorrelate, so a packing where few contacts slide keeps it near 1), and the normalised one, the products'
// correlation coefficient (C - <s(t + t_w)><s(t_w)>) / (sd(t + t_w) sd(t_w)), which decays from 1 to 0
// whatever the sliding fraction, and to which the paper's stretched exponential exp(-(t / tau_f)^beta) is
// fitted.
//
// Lifecycle: stateless; pure functions on columns the caller read (the DEM run file's /contacts table), safe
// from any thread; they keep no reference. Never throw on bad data: a correlation that is undefined is NaN,
// and a fit that cannot be made says why.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace pressrig::analysis {

// The contact table as recorded: one row per contact per snapshot, snapshots in step order.
struct ContactColumns {
  std::span<const std::uint64_t> step;
  std::span<const double> time;        // s
  std::span<const std::int64_t> i, j;  // grain ids (j < 0: a wall)
  std::span<const std::uint8_t> sliding;
};

struct CorrelationPoint {
  double lag = 0.0;    // t [s]
  double plain = 0.0;  // <s(t + t_w) . s(t_w)>
  double normalized =
      0.0;  // correlation coefficient; NaN when no contact, or every contact, slides at either time
  std::size_t contacts = 0;  // present at both times
};

// exp(-(t / tau)^beta) fitted to the normalised correlation at the lags t > 0 where it is defined.
struct StretchedExponentialFit {
  bool fitted = false;
  std::string message;                // why not, when not
  double tau = 0.0, tau_error = 0.0;  // s, standard error
  double beta = 0.0, beta_error = 0.0;
  std::size_t points = 0;  // lags fitted
  double rms_residual = 0.0;
};

struct SlidingCorrelation {
  double waiting_time = 0.0;             // t_w [s], since `perturbation_time`
  std::uint64_t step = 0;                // the snapshot's at t_w
  std::size_t contacts = 0;              // in that snapshot
  double sliding_fraction = 0.0;         // of them
  std::vector<CorrelationPoint> points;  // one per later snapshot, the first at t = 0
  StretchedExponentialFit fit;
};

// A correlation coefficient of rare events is as noisy as their count is small (about 1 / sqrt(count)): below
// this many contacts sliding at t_w the points are given but no stretched exponential is fitted to them.
inline constexpr std::size_t min_sliding_contacts_to_fit = 100;

// One correlation per snapshot but the last, as its t_w; `perturbation_time` [s] is t_w = 0 (for a hold that
// continues a step strain, the hold's first row). Rows out of step order, or columns of different lengths,
// give no correlations (an empty result).
std::vector<SlidingCorrelation> sliding_correlations(const ContactColumns& contacts,
                                                     double perturbation_time);

// Fits exp(-(t / tau)^beta) to (lag, c) over the points with lag > 0 and a finite c; needs three of them,
// and c that falls below 1 somewhere.
StretchedExponentialFit fit_stretched_exponential(std::span<const double> lag, std::span<const double> c);

}  // namespace pressrig::analysis
