#include "sim/dem/damping_rate.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>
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
  explicit Modes(std::size_t n) : v(n, Vec3::Zero()), w(n, Vec3::Zero()) {}
  double dot(const Modes& o) const {
    double s = 0.0;
    for (std::size_t i = 0; i < v.size(); ++i) s += v[i].dot(o.v[i]) + w[i].dot(o.w[i]);
    return s;
  }
};

DampingCoefficients coefficients_of(const DemSystem& system, const ContactView& c) {
  const auto& p = system.particles();
  const bool wall = c.j < 0;
  const double mi = p.mass[c.i];
  const double mj = wall ? 0.0 : p.mass[static_cast<std::size_t>(c.j)];
  ContactGeometry g{};
  g.normal = c.normal;
  g.overlap = c.overlap;
  g.effective_mass = wall ? mi : mi * mj / (mi + mj);
  g.contact_radius = c.contact_radius;
  return (wall ? system.wall_law() : system.grain_law()).damping(g);
}

struct DragCoefficients {
  double translation, spin;  // [kg/s], [kg m^2/s]
};
DragCoefficients drag_of(const GlobalDrag& drag, double r) {
  const double stokes = 6.0 * std::numbers::pi * drag.viscosity;
  const double spin = drag.rotational && drag.viscosity > 0.0 ? 8.0 * std::numbers::pi * drag.viscosity : 0.0;
  return {drag.fixed_coefficient >= 0.0 ? drag.fixed_coefficient : stokes * r, spin * r * r * r};
}

class DampingOperator {
 public:
  explicit DampingOperator(const DemSystem& system) : p_(system.particles()) {
    const std::size_t n = p_.size();
    translational_.resize(n);
    rotational_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const DragCoefficients d = drag_of(system.drag(), p_.radius[i]);
      translational_[i] = d.translation;
      rotational_[i] = d.spin;
    }
    system.for_each_contact([&](const ContactView& c) {
      const DampingCoefficients k = coefficients_of(system, c);
      if (k.normal > 0.0 || k.tangential > 0.0)
        dampers_.push_back({c.i, c.j, c.normal, k.normal, k.tangential});
    });
  }

  std::size_t size() const { return p_.size(); }
  bool damped() const {
    return !dampers_.empty() ||
           std::any_of(translational_.begin(), translational_.end(), [](double c) { return c > 0.0; });
  }

  // The one-grain rates: each grain's own blocks of M^-1 C, every other grain at rest.
  DampingRate one_grain() const {
    const std::size_t n = size();
    std::vector<Eigen::Matrix3d> t(n, Eigen::Matrix3d::Zero()), s(n, Eigen::Matrix3d::Zero());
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
      const double ri = p_.radius[i];
      Vec3 u =
          std::sqrt(p_.inv_mass[i]) * x.v[i] - ri * std::sqrt(p_.inv_inertia[i]) * x.w[i].cross(d.normal);
      std::size_t j = 0;
      double rj = 0.0;
      if (d.j >= 0) {
        j = static_cast<std::size_t>(d.j);
        rj = p_.radius[j];
        u -= std::sqrt(p_.inv_mass[j]) * x.v[j] + rj * std::sqrt(p_.inv_inertia[j]) * x.w[j].cross(d.normal);
      }
      const double un = d.normal.dot(u);
      const Vec3 f = d.normal_coefficient * un * d.normal + d.tangential_coefficient * (u - un * d.normal);
      // the transpose of the velocity map (u's spin terms are r [n]x w, whose transpose is -r n x)
      y.v[i] += std::sqrt(p_.inv_mass[i]) * f;
      y.w[i] -= ri * std::sqrt(p_.inv_inertia[i]) * d.normal.cross(f);
      if (d.j >= 0) {
        y.v[j] -= std::sqrt(p_.inv_mass[j]) * f;
        y.w[j] -= rj * std::sqrt(p_.inv_inertia[j]) * d.normal.cross(f);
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
  std::vector<double> translational_, rotational_;  // drag coefficients [kg/s], [kg m^2/s]
  std::vector<Damper> dampers_;
};

}  // namespace

DampingScreen::DampingScreen(const DemSystem& system)
    : system_(system), translation_(system.particles().size()), spin_(system.particles().size()) {
  const auto& p = system.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const DragCoefficients d = drag_of(system.drag(), p.radius[i]);
    translation_[i] = d.translation;
    spin_[i] = d.spin;
    damped_ = damped_ || d.translation > 0.0 || d.spin > 0.0;
  }
  const ContactLaw& a = system.grain_law();
  const ContactLaw& b = system.wall_law();
  damped_ = damped_ || a.contact_damping.active() || a.mass_scaled_damping.eta_n0 != 0.0 ||
            b.contact_damping.active() || b.mass_scaled_damping.eta_n0 != 0.0;
}

void DampingScreen::add(const ContactView& c) {
  if (!damped_) return;
  const DampingCoefficients k = coefficients_of(system_, c);
  const auto& r = system_.particles().radius;
  // a sum of dampers bounds the largest eigenvalue of their sum: each block's is c_n or c_t (r^2 c_t
  // spinning)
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
  if (!damped_) return 0.0;
  const auto& p = system_.particles();
  double worst = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    worst = std::max({worst, translation_[i] * p.inv_mass[i], spin_[i] * p.inv_inertia[i]});
  return worst;
}

DampingRate damping_rate(const DemSystem& system, double iterate_from, double stop_at, int max_iterations) {
  const DampingOperator op(system);
  if (op.size() == 0 || !op.damped()) return {};
  DampingRate rate = op.one_grain();
  if (rate.one_grain < iterate_from || max_iterations <= 0) return rate;
  // Lanczos on M^-1/2 C M^-1/2: the largest eigenvalue of its tridiagonal matrix after k steps is the largest
  // of k Ritz values, each within the spectrum, so it rises to lambda_max from below, and far faster than a
  // power iteration (which had crept to 2.59e8 1/s where Lanczos reaches 2.70e8 on the 4000-grain hold).
  // It starts from every grain moving a little (a fixed pattern, so the estimate is reproducible), the
  // one-grain mode's grain most: the fastest mode is found near it.
  const std::size_t n = op.size();
  Modes previous(n), q(n), w(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double a = static_cast<double>(i);
    q.v[i] = Vec3(std::sin(1.3 * a + 0.1), std::sin(2.9 * a + 0.7), std::sin(4.1 * a + 1.3));
    q.w[i] = Vec3(std::sin(5.3 * a + 1.9), std::sin(6.7 * a + 2.3), std::sin(7.9 * a + 2.9));
  }
  q.v[rate.grain] *= 100.0;
  q.w[rate.grain] *= 100.0;
  auto scale = [](Modes& m, double factor) {
    for (std::size_t i = 0; i < m.v.size(); ++i) {
      m.v[i] *= factor;
      m.w[i] *= factor;
    }
  };
  scale(q, 1.0 / std::sqrt(q.dot(q)));
  std::vector<double> alpha, beta;
  double last = 0.0;
  for (int k = 1; k <= max_iterations; ++k) {
    op.apply(q, w);
    const double a = q.dot(w);
    const double b = beta.empty() ? 0.0 : beta.back();
    for (std::size_t i = 0; i < n; ++i) {
      w.v[i] -= a * q.v[i] + b * previous.v[i];
      w.w[i] -= a * q.w[i] + b * previous.w[i];
    }
    alpha.push_back(a);
    Eigen::VectorXd sub =
        Eigen::Map<const Eigen::VectorXd>(beta.data(), static_cast<Eigen::Index>(beta.size()));
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ritz;
    ritz.computeFromTridiagonal(
        Eigen::Map<const Eigen::VectorXd>(alpha.data(), static_cast<Eigen::Index>(alpha.size())), sub,
        Eigen::EigenvaluesOnly);
    rate.fastest = std::max(rate.fastest, ritz.eigenvalues()[ritz.eigenvalues().size() - 1]);
    rate.iterations = k;
    const double next = std::sqrt(w.dot(w));
    if (rate.fastest >= stop_at || next <= 1e-12 * rate.fastest) break;  // certain, or the space is spanned
    if (k > 5 && rate.fastest - last <= 1e-7 * rate.fastest) break;
    last = rate.fastest;
    beta.push_back(next);
    std::swap(previous, q);
    std::swap(q, w);
    scale(q, 1.0 / next);
  }
  rate.fastest = std::max(rate.fastest, rate.one_grain);
  return rate;
}

}  // namespace pressrig::dem
