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
