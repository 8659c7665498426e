// Oblique sphere-wall impacts (Chung & Ooi 2011, tests 5 and 6: aluminium oxide, R = 2.5 mm, mu = 0.092).
// In gross sliding (tan theta > 3.5 mu (1+e)) rigid-body impulse theory is exact:
//   e_t = V_t'/V_t = 1 - mu (1+e) / tan theta,  R omega' = 2.5 mu (1+e) V_n  (sense: rolling with V_t),
//   tan theta' = V_t' / (e V_n).
// Below the transition, Mindlin micro-slip carries less than the full Coulomb impulse.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tests/dem/impact_runner.hpp"

namespace pressrig::dem {
namespace {

using namespace testing;

constexpr double kRadius = 2.5e-3;
constexpr double kFriction = 0.092;

struct Rebound {
  double e;         // normal restitution (centre)
  double e_t;       // tangential restitution (centre)
  double r_omega;   // R omega_y after
  double tan_after; // tan of the rebound angle
};

const Material alumina = material_from_young(3.8e11, 0.23, 4000.0);

double max_overlap(double v_n) {
  return HertzImpact{pair_moduli(alumina, alumina).e_star, kRadius, sphere_mass(kRadius, 4000.0), v_n}.max_overlap();
}

Rebound oblique_impact(double v_n, double v_t) {
  ContactParameters p;
  p.friction = kFriction;
  const ContactLaw law = law_for(alumina, alumina, p);
  ParticleSystem grains;
  grains.add(Vec3(0, 0, kRadius * (1.0 + 1e-4)), kRadius, alumina.density, Vec3(v_t, 0, -v_n));
  FlatWall floor;
  floor.name = "plate";
  DemSettings s;
  const HertzImpact theory{pair_moduli(alumina, alumina).e_star, kRadius, sphere_mass(kRadius, 4000.0), v_n};
  s.time_step = theory.contact_time() / 2000.0;
  s.skin = 0.1 * kRadius;
  DemSystem system(std::move(grains), open_box(1.0), {floor}, law, law, GlobalDrag{}, s);
  const ImpactRecord rec = run_impact(system, 0.0, 1000000);
  return {rec.velocity_after.z() / v_n, rec.velocity_after.x() / v_t, kRadius * rec.spin_after.y(),
          rec.velocity_after.x() / rec.velocity_after.z()};
}

class ObliqueImpact : public ::testing::TestWithParam<int> {};

TEST_P(ObliqueImpact, ChungOoiTest6At3_9MetresPerSecond) {
  const double theta = GetParam() * std::numbers::pi / 180.0;
  const double v = 3.9, v_n = v * std::cos(theta), v_t = v * std::sin(theta);
  const Rebound r = oblique_impact(v_n, v_t);
  EXPECT_NEAR(r.e, 1.0, 1e-3);  // no damping: elastic in the normal direction
  const double full_slip_spin = 2.5 * kFriction * (1.0 + r.e) * v_n;
  if (std::tan(theta) > 1.1 * 3.5 * kFriction * (1.0 + r.e)) {
    const double e_t = 1.0 - kFriction * (1.0 + r.e) / std::tan(theta);
    EXPECT_NEAR(r.e_t, e_t, 2e-3) << "theta " << GetParam();
    // the torque acts at the contact plane, a lever R - d: the spin falls short of the rigid-body value by
    // the impulse-weighted overlap, at most d_max / R
    EXPECT_LE(r.r_omega / full_slip_spin, 1.0) << "theta " << GetParam();
    EXPECT_GT(r.r_omega / full_slip_spin, 1.0 - max_overlap(v_n) / kRadius) << "theta " << GetParam();
    EXPECT_NEAR(r.tan_after, e_t * v_t / (r.e * v_n), 2e-3 * std::abs(r.tan_after)) << "theta " << GetParam();
  } else {
    // micro-slip: tangential impulse below mu (1+e) m V_n, spin below the full-slip value
    EXPECT_GT(r.e_t, 1.0 - kFriction * (1.0 + r.e) / std::tan(theta) - 1e-3) << "theta " << GetParam();
    EXPECT_LT(r.r_omega, full_slip_spin * (1.0 + 1e-3)) << "theta " << GetParam();
    EXPECT_GT(r.r_omega, 0.0) << "theta " << GetParam();
  }
}

INSTANTIATE_TEST_SUITE_P(IncidentAngles, ObliqueImpact, ::testing::Range(5, 90, 5));

// The stick limit of the micro-slip regime, integrated on its own (RK4, none of the DEM code): a Hertzian
// normal impact, and the contact point's tangential velocity u driven by the incremental Mindlin spring,
// dF_t/dt = -8 G* a u with a = sqrt(R d), and u' = F_t (1/m + R^2/I). Linear in u, so u_after / u_before is
// one number: 1.0136 for this alumina at 3.9 m/s (a spring of 4 G* a would give -0.46, one 10 % stiffer
// 1.051). Until 2026-12-24 the micro-slip branch asked only for bounds that a
// wrong stiffness or history would meet.
double stick_limit_contact_velocity_ratio(double v_n) {
  const double E = 3.8e11, nu = 0.23, G = E / (2.0 * (1.0 + nu));
  const double e_star = E / (2.0 * (1.0 - nu * nu)),
               g_star = G / (2.0 * (2.0 - nu));  // sphere on a like wall
  const double m = 4000.0 * 4.0 / 3.0 * std::numbers::pi * std::pow(kRadius, 3);
  const double inverse_mass = 1.0 / m + kRadius * kRadius / (0.4 * m * kRadius * kRadius);
  const double k_n = 4.0 / 3.0 * e_star * std::sqrt(kRadius);
  const double t_c = 2.87 * std::pow(m * m / (kRadius * e_star * e_star * v_n), 0.2);
  const double dt = 1e-4 * t_c;
  struct State {
    double d, v, f, u;  // overlap, its rate, tangential force, contact point's tangential velocity
  };
  auto rate = [&](const State& s) {
    const double d = std::max(s.d, 0.0);
    return State{s.v, -k_n * std::pow(d, 1.5) / m, -8.0 * g_star * std::sqrt(kRadius * d) * s.u,
                 s.f * inverse_mass};
  };
  auto step = [](const State& s, const State& k, double h) {
    return State{s.d + h * k.d, s.v + h * k.v, s.f + h * k.f, s.u + h * k.u};
  };
  State s{0.0, v_n, 0.0, 1.0};
  while (!(s.d < 0.0 && s.v < 0.0)) {
    const State k1 = rate(s), k2 = rate(step(s, k1, dt / 2)), k3 = rate(step(s, k2, dt / 2)),
                k4 = rate(step(s, k3, dt));
    s = {s.d + dt / 6 * (k1.d + 2 * k2.d + 2 * k3.d + k4.d),
         s.v + dt / 6 * (k1.v + 2 * k2.v + 2 * k3.v + k4.v),
         s.f + dt / 6 * (k1.f + 2 * k2.f + 2 * k3.f + k4.f),
         s.u + dt / 6 * (k1.u + 2 * k2.u + 2 * k3.u + k4.u)};
  }
  return s.u;
}

TEST(ObliqueImpact, NearNormalIncidenceApproachesTheStickLimitOfTheMindlinSpring) {
  const double v = 3.9;
  const double stick = stick_limit_contact_velocity_ratio(v);
  ASSERT_NEAR(stick, 1.0136, 1e-3) << "the reference integration itself";
  // At 0.05 degrees the spring hardly ever reaches mu F_n (only as F_n vanishes at separation): the contact
  // point leaves as the stick limit says, within 1.5 % (measured 1.0033, 1.0 % below), where a 10 % error in
  // the stiffness moves it 3.7 %.
  const double theta = 0.05 * std::numbers::pi / 180.0;
  const double v_n = v * std::cos(theta), v_t = v * std::sin(theta);
  const Rebound r = oblique_impact(v_n, v_t);
  const double contact_ratio = (r.e_t * v_t - r.r_omega) / v_t;
  EXPECT_NEAR(contact_ratio, stick, 0.015 * stick);
  // and slip, growing with the angle, lowers it: 0.94 at 1 degree, 0.64 at 5
  const double theta_5 = 5.0 * std::numbers::pi / 180.0;
  const Rebound r5 = oblique_impact(v * std::cos(theta_5), v * std::sin(theta_5));
  EXPECT_LT((r5.e_t * v * std::sin(theta_5) - r5.r_omega) / (v * std::sin(theta_5)), contact_ratio - 0.2);
}

TEST(ObliqueImpact, FixedNormalVaryingTangentialVelocity) {  // Chung & Ooi test 5 style
  const double v_n = 2.0;
  double previous_spin = 0.0;
  for (double ratio : {0.05, 0.1, 0.2, 0.4, 0.8, 1.6, 3.2}) {
    const Rebound r = oblique_impact(v_n, ratio * v_n);
    EXPECT_NEAR(r.e, 1.0, 1e-3) << "V_t/V_n " << ratio;  // tangential load does not change the normal law
    EXPECT_GE(r.r_omega, previous_spin * (1.0 - 1e-6)) << "spin grows with V_t until full slip";
    previous_spin = r.r_omega;
    if (ratio > 1.1 * 3.5 * kFriction * 2.0) {
      const double spin_ratio = r.r_omega / (2.5 * kFriction * (1.0 + r.e) * v_n);
      EXPECT_LE(spin_ratio, 1.0) << "V_t/V_n " << ratio;
      EXPECT_GT(spin_ratio, 1.0 - max_overlap(v_n) / kRadius) << "V_t/V_n " << ratio;
      EXPECT_NEAR(r.e_t, 1.0 - kFriction * (1.0 + r.e) / ratio, 2e-3) << "V_t/V_n " << ratio;
    }
  }
}

}  // namespace
}  // namespace pressrig::dem
