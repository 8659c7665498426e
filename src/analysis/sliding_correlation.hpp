// The sliding correlation of a DEM run (Brujic et al. 2005): at each contact snapshot the state vector s has
// one component per contact, +1 when it slides (|F_t| at mu F_n) and -1 when it sticks, and
// C(t, t_w) = <s(t + t_w) . s(t_w)> is taken over the contacts present at both times (matched by their pair
// of grain ids). t_w is the waiting time since the perturbation (the step strain), t the lag.
//
// Three forms of it: the plain mean of the products (1 at t = 0; it tends to <s>^2, not 0, when the contacts
// decorrelate, so a packing where few contacts slide keeps it near 1); the normalised one, the products'
// correlation coefficient (C - <s(t + t_w)><s(t_w)>) / (sd(t + t_w) sd(t_w)), which is 1 at t = 0 and 0 for
// independent states, and to which the paper's stretched exponential exp(-(t / tau_f)^beta) is fitted; and
// the persistence, the share of the contacts sliding at t_w that still slide at t + t_w. When the sliding
// fraction changes between the two times the coefficient cannot reach 1 (for fractions p at t_w and q < p
// later, at most sqrt(q (1 - p) / (p (1 - q)))): after a step strain whose sliding dies out it falls with
// the sliding fraction as much as with lost memory, and the persistence and the fractions tell them apart.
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
  // correlation coefficient; NaN when no contact, or every contact, slides at either time
  double normalized = 0.0;
  // of the matched contacts sliding at t_w, the share sliding at t + t_w; NaN when none slides at t_w
  double persistence = 0.0;
  double sliding_fraction = 0.0;  // of the matched contacts, at t + t_w
  std::size_t contacts = 0;       // present at both times
};

// exp(-(t / tau)^beta) fitted to the normalised correlation at the lags t > 0 where it is defined.
struct StretchedExponentialFit {
  bool fitted = false;
  std::string message;                // why not, when not
  double tau = 0.0, tau_error = 0.0;  // s, standard error
  double beta = 0.0, beta_error = 0.0;
  std::size_t points = 0;  // lags fitted
  double rms_residual = 0.0;
  // tau_f lies beyond the last lag fitted: the curve has not fallen to 1/e within the run, so tau_f and beta
  // extrapolate its start (an overdamped hold's, say) rather than measure its decay
  bool beyond_lags = false;
};

struct SlidingCorrelation {
  double waiting_time = 0.0;             // t_w [s], since `perturbation_time`
  std::uint64_t step = 0;                // the snapshot's at t_w
  std::size_t contacts = 0;              // in that snapshot, but for the ambiguous ones
  // Contacts of that snapshot named by the same grain pair more than once (a pair touching through two
  // periodic images of a small box): the table does not say which is which, so they are left out.
  std::size_t ambiguous = 0;
  double sliding_fraction = 0.0;         // of them
  std::size_t sliding = 0;               // how many of them slide
  // one per later snapshot, the first at t = 0; empty when fewer than the minimum slide at t_w (see below)
  std::vector<CorrelationPoint> points;
  StretchedExponentialFit fit;
};

// A correlation coefficient of rare events is as noisy as their count is small (about 1 / sqrt(count)): below
// this many contacts sliding at t_w no stretched exponential is fitted, and no points are computed either.
inline constexpr std::size_t min_sliding_contacts_to_fit = 100;

// One correlation per snapshot but the last, as its t_w; `perturbation_time` [s] is t_w = 0 (for a hold that
// continues a step strain, the hold's first row). Rows out of step order, or columns of different lengths,
// give no correlations (an empty result). A t_w at which fewer than `min_sliding` contacts slide gets its
// count, sliding fraction and the fit's reason, but no points: comparing every snapshot with every later one
// is quadratic, and a run of thousands of snapshots of a few contacts (an impact's) made hundreds of
// megabytes of points that nothing could be fitted to. `min_sliding` = 0 computes every point (the tests'
// small tables).
std::vector<SlidingCorrelation> sliding_correlations(const ContactColumns& contacts, double perturbation_time,
                                                     std::size_t min_sliding = min_sliding_contacts_to_fit);

// Fits exp(-(t / tau)^beta) to (lag, c) over the points with lag > 0 and a finite c; needs three of them,
// and c below 1 at the last of them (or below 1/e somewhere). A fit that has decayed below 1 % by the first
// lag, or whose beta is below 0.2, is not resolved by the points (a plateau fitted as a decay): it is
// refused, saying so. Its standard errors take the residuals as independent, which the lags of one t_w are
// not (they share s(t_w)): read them as a lower bound.
StretchedExponentialFit fit_stretched_exponential(std::span<const double> lag, std::span<const double> c);

// Why a t_w with `sliding` contacts sliding (fewer than min_sliding_contacts_to_fit) is not fitted.
std::string too_few_sliding_message(std::size_t sliding);

}  // namespace pressrig::analysis
