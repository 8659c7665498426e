#include "sim/dem/damping_rate.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <span>
#include <vector>

namespace pressrig::dem {
namespace {

// One damper: f = c_n (n . u) n + c_t (u - (n . u) n) against the relative velocity u of i's contact point
// over j's, u = v_i - v_j - r_i w_i x n - r_j w_j x n (n from j to i; a wall is j = -1, at rest).
struct Damper {
  std::size_t i;
  std::int64_t j;
  Vec3 normal;
  double normal_coefficient;
  double tangential_coefficient;
};

// The grains' velocities and spins, scaled by sqrt(mass) and sqrt(inertia): M^-1/2 C M^-1/2 is symmetric,
// and its Ritz values lie within its spectrum.
struct Modes {
  std::vector<Vec3> v, w;
  void resize(std::size_t n) {
    v.assign(n, Vec3::Zero());
    w.assign(n, Vec3::Zero());
  }
  double dot(const Modes& o) const {
    double s = 0.0;
    for (std::size_t i = 0; i < v.size(); ++i) s += v[i].dot(o.v[i]) + w[i].dot(o.w[i]);
    return s;
  }
};

// A contact the caller's edits have opened since its evaluation has overlap <= 0: no damping, not sqrt(-d).
DampingCoefficients coefficients_of(const DemSystem& system, const ContactView& c) {
  const auto& p = system.particles();
  const bool wall = c.j < 0;
  const double mi = p.mass[c.i];
  const double mj = wall ? 0.0 : p.mass[static_cast<std::size_t>(c.j)];
  ContactGeometry g{};
  g.normal = c.normal;
  g.overlap = std::max(c.overlap, 0.0);
  g.effective_mass = wall ? mi : mi * mj / (mi + mj);
  g.contact_radius = c.contact_radius;
  return (wall ? system.wall_law() : system.grain_law()).damping(g);
}

// What an operator is built into; kept by a DampingRateFinder so that its capacity outlives each call.
struct OperatorBuffers {
  std::vector<double> translational, rotational, move, turn;
  std::vector<Damper> dampers;
  std::vector<Eigen::Matrix3d> own_translation, own_spin;  // the one-grain blocks
};

class DampingOperator {
 public:
  DampingOperator(const DemSystem& system, OperatorBuffers& buffers)
      : p_(system.particles()),
        translational_(buffers.translational),
        rotational_(buffers.rotational),
        move_(buffers.move),
        turn_(buffers.turn),
        dampers_(buffers.dampers),
        own_translation_(buffers.own_translation),
        own_spin_(buffers.own_spin) {
    const std::size_t n = p_.size();
    const GlobalDrag::Coefficients drag = system.drag().coefficients();
    translational_.resize(n);
    rotational_.resize(n);
    move_.resize(n);
    turn_.resize(n);
    dampers_.clear();
    for (std::size_t i = 0; i < n; ++i) {
      translational_[i] = drag.translation(p_.radius[i]);
      rotational_[i] = drag.spin(p_.radius[i]);
      move_[i] = std::sqrt(p_.inv_mass[i]);
      turn_[i] = p_.radius[i] * std::sqrt(p_.inv_inertia[i]);
    }
    system.for_each_contact([&](const ContactView& c) {
      const DampingCoefficients k = coefficients_of(system, c);
      if (k.normal > 0.0 || k.tangential > 0.0)
        dampers_.push_back({c.i, c.j, c.normal, k.normal, k.tangential});
    });
  }

  std::size_t size() const { return p_.size(); }
  bool damped() const {
    auto positive = [](double c) { return c > 0.0; };
    return !dampers_.empty() || std::any_of(translational_.begin(), translational_.end(), positive) ||
           std::any_of(rotational_.begin(), rotational_.end(), positive);
  }

  // The one-grain rates: each grain's own blocks of M^-1 C, every other grain at rest.
  DampingRate one_grain() const {
    const std::size_t n = size();
    std::vector<Eigen::Matrix3d>&t = own_translation_, &s = own_spin_;
    t.assign(n, Eigen::Matrix3d::Zero());
    s.assign(n, Eigen::Matrix3d::Zero());
    for (const Damper& d : dampers_) {
      const Eigen::Matrix3d nn = d.normal * d.normal.transpose();
      const Eigen::Matrix3d tangent = Eigen::Matrix3d::Identity() - nn;
      const Eigen::Matrix3d block = d.normal_coefficient * nn + d.tangential_coefficient * tangent;
      // a spin w moves the contact point by r [n]x w: its block is r^2 c_t (1 - n n)
      add(t, s, d.i, block, (d.tangential_coefficient * p_.radius[d.i] * p_.radius[d.i]) * tangent);
      if (d.j >= 0) {
        const double rj = p_.radius[static_cast<std::size_t>(d.j)];
        add(t, s, static_cast<std::size_t>(d.j), block, (d.tangential_coefficient * rj * rj) * tangent);
      }
    }
    DampingRate rate;
    for (std::size_t i = 0; i < n; ++i) {
      t[i].diagonal().array() += translational_[i];
      s[i].diagonal().array() += rotational_[i];
      const double own = std::max(largest(t[i]) * p_.inv_mass[i], largest(s[i]) * p_.inv_inertia[i]);
      if (own > rate.one_grain) {
        rate.one_grain = own;
        rate.grain = i;
      }
    }
    return rate;
  }

  // y = M^-1/2 C M^-1/2 x
  void apply(const Modes& x, Modes& y) const {
    const std::size_t n = size();
    for (std::size_t i = 0; i < n; ++i) {
      y.v[i] = translational_[i] * p_.inv_mass[i] * x.v[i];
      y.w[i] = rotational_[i] * p_.inv_inertia[i] * x.w[i];
    }
    for (const Damper& d : dampers_) {
      const std::size_t i = d.i;
      Vec3 u = move_[i] * x.v[i] - turn_[i] * x.w[i].cross(d.normal);
      const bool pair = d.j >= 0;
      const std::size_t j = pair ? static_cast<std::size_t>(d.j) : 0;
      if (pair) u -= move_[j] * x.v[j] + turn_[j] * x.w[j].cross(d.normal);
      const double un = d.normal.dot(u);
      const Vec3 f = d.normal_coefficient * un * d.normal + d.tangential_coefficient * (u - un * d.normal);
      // the transpose of the velocity map (u's spin terms are r [n]x w, whose transpose is -r n x)
      const Vec3 torque = d.normal.cross(f);
      y.v[i] += move_[i] * f;
      y.w[i] -= turn_[i] * torque;
      if (pair) {
        y.v[j] -= move_[j] * f;
        y.w[j] -= turn_[j] * torque;
      }
    }
  }

 private:
  static double largest(const Eigen::Matrix3d& m) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
    solver.computeDirect(m, Eigen::EigenvaluesOnly);
    return solver.eigenvalues()[2];
  }
  static void add(std::vector<Eigen::Matrix3d>& t, std::vector<Eigen::Matrix3d>& s, std::size_t i,
                  const Eigen::Matrix3d& translation, const Eigen::Matrix3d& spin) {
    t[i] += translation;
    s[i] += spin;
  }

  const ParticleSystem& p_;
  std::vector<double>&translational_, &rotational_;  // drag coefficients [kg/s], [kg m^2/s]
  std::vector<double>&move_, &turn_;                 // per grain: m^-1/2, and r I^-1/2 (a spin's lever)
  std::vector<Damper>& dampers_;
  std::vector<Eigen::Matrix3d>&own_translation_, &own_spin_;
};

}  // namespace

struct DampingRateFinder::Buffers {
  OperatorBuffers op;
  Modes previous, q, w;
  std::vector<double> alpha, beta;
};

DampingRateFinder::DampingRateFinder() : buffers_(std::make_unique<Buffers>()) {}
DampingRateFinder::~DampingRateFinder() = default;
DampingRateFinder::DampingRateFinder(DampingRateFinder&&) noexcept = default;
DampingRateFinder& DampingRateFinder::operator=(DampingRateFinder&&) noexcept = default;

DampingScreen::DampingScreen(const DemSystem& system)
    : system_(system), translation_(system.particles().size()), spin_(system.particles().size()) {}

void DampingScreen::add(const ContactView& c) {
  const DampingCoefficients k = coefficients_of(system_, c);
  if (!(k.normal > 0.0 || k.tangential > 0.0)) return;
  const auto& r = system_.particles().radius;
  const double larger = std::max(k.normal, k.tangential);
  translation_[c.i] += larger;
  spin_[c.i] += k.tangential * r[c.i] * r[c.i];
  if (c.j >= 0) {
    const auto j = static_cast<std::size_t>(c.j);
    translation_[j] += larger;
    spin_[j] += k.tangential * r[j] * r[j];
  }
}

double DampingScreen::bound() const {
  const auto& p = system_.particles();
  const GlobalDrag::Coefficients drag = system_.drag().coefficients();
  double worst = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    // the drag is each grain's own (diagonal), so it is not doubled, and its translation and spin parts
    // are separate modes
    const double own_drag =
        std::max(drag.translation(p.radius[i]) * p.inv_mass[i], drag.spin(p.radius[i]) * p.inv_inertia[i]);
    worst = std::max(worst, own_drag + 2.0 * (translation_[i] * p.inv_mass[i] + spin_[i] * p.inv_inertia[i]));
  }
  return worst;
}

DampingReach damping_reach(const DemSystem& system, double overlap) {
  const auto& p = system.particles();
  const GlobalDrag::Coefficients drag = system.drag().coefficients();
  DampingReach reach;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = p.radius[i];
    // a damper's share of its grain's own block, as DampingScreen::add books it
    auto own = [&](const DampingCoefficients& k) {
      return std::max(k.normal, k.tangential) * p.inv_mass[i] + k.tangential * r * r * p.inv_inertia[i];
    };
    ContactGeometry g{};
    g.overlap = overlap * r;
    g.effective_mass = 0.5 * p.mass[i];  // a partner like itself: m* = m / 2, R* = r / 2
    g.contact_radius = std::sqrt(0.5 * r * g.overlap);
    // a damper between two grains counts twice (DampingScreen's bound), one on a wall once
    double contact = 2.0 * own(system.grain_law().damping(g));
    if (!system.walls().empty()) {
      g.effective_mass = p.mass[i];
      g.contact_radius = std::sqrt(r * g.overlap);
      contact = std::max(contact, own(system.wall_law().damping(g)));
    }
    const double own_drag = std::max(drag.translation(r) * p.inv_mass[i], drag.spin(r) * p.inv_inertia[i]);
    if (own_drag + contact > reach.one_contact) {
      reach.one_contact = own_drag + contact;
      reach.grain = i;
    }
  }
  return reach;
}

namespace {

// log p_k(lambda) for lambda above every root of p_k (where p_k > 0), from the three-term recurrence; the
// pair is rescaled as it grows, since p_k reaches 1/gamma (about 1e11) and its lower terms can pass 1e300
// on the way to a bracket.
// (p_k does not change when the matrix and lambda are scaled together, so all are taken in `unit`s: a power
// of two near the largest entry.)
double log_lanczos_polynomial(std::span<const double> alpha, std::span<const double> beta, double lambda,
                              double unit) {
  double before = 0.0, current = 1.0, log_scale = 0.0;  // p_{j-2}, p_{j-1}
  lambda /= unit;
  for (std::size_t j = 0; j < alpha.size(); ++j) {
    const double next = ((lambda - alpha[j] / unit) * current - (j > 0 ? beta[j - 1] / unit : 0.0) * before) /
                        (beta[j] / unit);
    before = current;
    current = next;
    if (std::abs(current) > 1e100) {
      before *= 1e-100;
      current *= 1e-100;
      log_scale += 100.0 * std::log(10.0);
    }
  }
  return current > 0.0 ? log_scale + std::log(current) : -std::numeric_limits<double>::infinity();
}

}  // namespace

double lanczos_polynomial_bound(std::span<const double> alpha, std::span<const double> beta, double theta,
                                double log_inverse_gamma) {
  // p_k is monic in lambda up to the positive factor 1 / (beta_1 ... beta_k), with every root at or below
  // theta, so above theta it rises from 0 without bound and crosses 1/gamma once.
  double magnitude = std::abs(theta);
  for (const double a : alpha) magnitude = std::max(magnitude, std::abs(a));
  for (const double b : beta) magnitude = std::max(magnitude, b);
  if (!std::isfinite(magnitude) || !(magnitude > 0.0)) return std::numeric_limits<double>::infinity();
  const double unit = std::ldexp(1.0, std::ilogb(magnitude));
  auto below = [&](double lambda) {
    return log_lanczos_polynomial(alpha, beta, lambda, unit) < log_inverse_gamma;
  };
  double span = std::max(std::abs(theta), std::numeric_limits<double>::min()) * 1e-9;
  while (below(theta + span)) {
    span *= 2.0;
    if (!std::isfinite(theta + span)) return std::numeric_limits<double>::infinity();  // no crossing found
  }
  double lo = theta, hi = theta + span;
  for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (below(mid) ? lo : hi) = mid;
  }
  return hi;
}

DampingRate damping_rate(const DemSystem& system, const DampingRateOptions& options) {
  return DampingRateFinder()(system, options);
}

DampingRate DampingRateFinder::operator()(const DemSystem& system, const DampingRateOptions& options) {
  if (!buffers_) buffers_ = std::make_unique<Buffers>();  // moved from
  const DampingOperator op(system, buffers_->op);
  if (op.size() == 0 || !op.damped()) return {};
  DampingRate rate = op.one_grain();
  rate.converged = false;
  // The one-grain rate is a lower bound of the fastest: at or above the limit it decides alone, and spares a
  // damping so strong that its tridiagonal entries overflow (1e150 and more) an iteration that cannot end.
  if (options.decide_below && rate.one_grain >= *options.decide_below) {
    rate.fastest = rate.one_grain;
    rate.upper = std::numeric_limits<double>::infinity();
    return rate;
  }
  // Lanczos on M^-1/2 C M^-1/2: the largest eigenvalue of its tridiagonal matrix after k steps is the largest
  // of k Ritz values, each within the spectrum, so it rises to lambda_max from below, and far faster than a
  // power iteration (on the 4000-grain hold at 0.1 t_R, which had crept to a rate x dt of 2.59 where Lanczos
  // reaches 2.70).
  // The start is uniform on the unit sphere (normalised Gaussian components), which is what makes the upper
  // bound below hold; seeded from the step count, so that a check can be repeated.
  const std::size_t n = op.size();
  Modes &previous = buffers_->previous, &q = buffers_->q, &w = buffers_->w;
  previous.resize(n);
  q.resize(n);
  w.resize(n);
  std::mt19937_64 random(0x5eed'da3b'1e55'0001ULL ^ system.step_count());
  std::normal_distribution<double> gaussian;
  for (std::size_t i = 0; i < n; ++i) {
    q.v[i] = Vec3(gaussian(random), gaussian(random), gaussian(random));
    q.w[i] = Vec3(gaussian(random), gaussian(random), gaussian(random));
  }
  // Two upper bounds, each given half of the failure chance, the lower taken.
  // Kuczynski and Wozniakowski (SIAM J. Matrix Anal. Appl. 13, 1992): from such a start, the top Ritz value
  // after k steps on a positive semi-definite matrix of dimension 6n is below (1 - eps) lambda_max with a
  // probability of at most 1.648 sqrt(6n) exp(-sqrt(eps) (2k - 1)). Each step's bound gets an equal share of
  // its half, so all of them hold at once (the union bound), and the lowest can be taken. It holds for any
  // spectrum, so it is slow where the top modes bunch.
  const double dimension = 6.0 * static_cast<double>(n), share = 0.5 * kUpperBoundFailure;
  const double log_odds = std::log(1.648 * std::sqrt(dimension) *
                                   static_cast<double>(std::max(options.max_iterations, 1)) / share);
  // The Lanczos polynomial's (van Dorsselaer, Hochstenbach and van der Vorst, SIAM J. Matrix Anal. Appl. 22,
  // 2000): the next Lanczos vector is p_k(A) q_1, p_k the characteristic polynomial of the tridiagonal matrix
  // over beta_1 ... beta_k, and it has unit length, so |c_1| |p_k(lambda_max)| <= 1 for the start's
  // component c_1 along the top mode. For a start uniform on the sphere |c_1| >= gamma = share
  // sqrt(pi / (2 dimension)) but for the chance `share` (c_1's density is at most sqrt(dimension / (2 pi))),
  // one event for every k at once: lambda_max lies below where p_k reaches 1/gamma.
  const double log_inverse_gamma = -std::log(share * std::sqrt(std::numbers::pi / (2.0 * dimension)));
  auto scale = [](Modes& m, double factor) {
    for (std::size_t i = 0; i < m.v.size(); ++i) {
      m.v[i] *= factor;
      m.w[i] *= factor;
    }
  };
  scale(q, 1.0 / std::sqrt(q.dot(q)));
  std::vector<double>&alpha = buffers_->alpha, &beta = buffers_->beta;
  alpha.clear();
  beta.clear();
  double magnitude = 0.0;  // of the tridiagonal matrix's largest entry
  for (int k = 1; k <= options.max_iterations; ++k) {
    op.apply(q, w);
    const double a = q.dot(w);
    if (!std::isfinite(a)) break;  // a damping beyond double range: the one-grain rate is all there is
    const double b = beta.empty() ? 0.0 : beta.back();
    for (std::size_t i = 0; i < n; ++i) {
      w.v[i] -= a * q.v[i] + b * previous.v[i];
      w.w[i] -= a * q.w[i] + b * previous.w[i];
    }
    alpha.push_back(a);
    magnitude = std::max({magnitude, std::abs(a), beta.empty() ? 0.0 : beta.back()});
    // solved in units of a power of two near the largest entry: the same bits, and no overflow of the
    // solver's squares however strong the damping
    const double unit = magnitude > 0.0 ? std::ldexp(1.0, std::ilogb(magnitude)) : 1.0;
    const Eigen::VectorXd sub =
        Eigen::Map<const Eigen::VectorXd>(beta.data(), static_cast<Eigen::Index>(beta.size())) / unit;
    const Eigen::VectorXd diagonal =
        Eigen::Map<const Eigen::VectorXd>(alpha.data(), static_cast<Eigen::Index>(alpha.size())) / unit;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ritz;
    ritz.computeFromTridiagonal(diagonal, sub, Eigen::EigenvaluesOnly);
    const double theta = ritz.eigenvalues()[ritz.eigenvalues().size() - 1] * unit;
    const double rise = theta - rate.fastest;
    rate.fastest = std::max(rate.fastest, theta);
    rate.iterations = k;
    if (const double root_eps = log_odds / (2.0 * k - 1.0); root_eps < 1.0)
      rate.upper_any_spectrum =
          std::min(rate.upper_any_spectrum, std::max(theta, rate.one_grain) / (1.0 - root_eps * root_eps));
    const double next = std::sqrt(w.dot(w));
    if (next > 0.0) {
      beta.push_back(next);  // beta_k, the last the polynomial needs (and the next step's off-diagonal)
      rate.upper_polynomial =
          std::min(rate.upper_polynomial,
                   std::max(rate.one_grain, lanczos_polynomial_bound(alpha, beta, theta, log_inverse_gamma)));
      beta.pop_back();
    }
    rate.upper = std::min(rate.upper_any_spectrum, rate.upper_polynomial);
    if (options.decide_below && rate.upper < *options.decide_below) break;
    if (next <= 1e-12 * theta) {
      // The Krylov space is (nearly) invariant: theta is settled, and the polynomial's bound, taken with this
      // tiny beta_k, lies just above it. The iteration cannot go on (it would divide by beta_k).
      rate.converged = true;
      if (next == 0.0) rate.upper = theta;  // exactly invariant, and a random start has a part in every mode
      break;
    }
    // Settled when the top Ritz pair's residual, |A y - theta y| = next |last component of its vector|, is
    // 1e-6 of theta: the estimate's own increments can stall for a while (at 1e-5 an iteration, 4 % below the
    // limit it later reached, on the 4000-grain hold) and are no test. The vectors cost k^3 a solve, so the
    // residual is looked at every 10th step, or when the estimate hardly rises. A settled pair is near an
    // eigenvalue, not certainly the largest: with a limit to decide against, a settled rate below it goes on
    // until the upper bound decides.
    if (!rate.converged && (k % 10 == 0 || rise <= 1e-6 * theta)) {
      ritz.computeFromTridiagonal(diagonal, sub, Eigen::ComputeEigenvectors);
      const Eigen::Index top = ritz.eigenvalues().size() - 1;
      rate.converged = next * std::abs(ritz.eigenvectors()(top, top)) <= 1e-6 * theta;
    }
    if (rate.converged && (!options.decide_below || rate.fastest >= *options.decide_below)) break;
    beta.push_back(next);
    std::swap(previous, q);
    std::swap(q, w);
    scale(q, 1.0 / next);
  }
  rate.fastest = std::max(rate.fastest, rate.one_grain);
  rate.upper = std::max(rate.upper, rate.fastest);
  return rate;
}

}  // namespace pressrig::dem
