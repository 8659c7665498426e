// Normal impacts against Hertz theory (Chung & Ooi 2011, tests 1 and 2) and restitution against the
// Brilliantov / Schwager-Poeschel series for the viscoelastic damping law.
#include <gtest/gtest.h>

#include <limits>

#include "sim/dem/measurements.hpp"
#include "tests/dem/impact_runner.hpp"

namespace pressrig::dem {
namespace {

using namespace testing;

DemSettings settings_for(double dt, double radius) {
  DemSettings s;
  s.time_step = dt;
  s.skin = 0.1 * radius;
  return s;
}

// Two equal spheres approaching along x with relative speed v; returns the system, ready to step.
DemSystem sphere_sphere(const Material& m, double radius, double v, const ContactParameters& p, double dt) {
  ParticleSystem grains;
  const double gap = 1e-3 * radius;
  grains.add(Vec3(-radius - gap, 0, 0), radius, m.density, Vec3(0.5 * v, 0, 0));
  grains.add(Vec3(radius + gap, 0, 0), radius, m.density, Vec3(-0.5 * v, 0, 0));
  const ContactLaw law = law_for(m, m, p);
  return DemSystem(std::move(grains), open_box(10 * radius), {}, law, law, GlobalDrag{}, settings_for(dt, radius));
}

DemSystem sphere_wall(const Material& m, const Material& wall_material, double radius, double v,
                      const ContactParameters& p, double dt) {
  ParticleSystem grains;
  grains.add(Vec3(0, 0, radius * (1.0 + 1e-3)), radius, m.density, Vec3(0, 0, -v));
  FlatWall floor;
  floor.name = "floor";
  return DemSystem(std::move(grains), open_box(10 * radius), {floor}, law_for(m, m, p),
                   law_for(m, wall_material, p), GlobalDrag{}, settings_for(dt, radius));
}

ContactParameters frictionless_elastic() {
  ContactParameters p;
  p.friction = 0.0;
  return p;
}

TEST(NormalImpact, SphereSphereGlassMatchesHertz) {  // Chung & Ooi test 1
  const Material glass = material_from_young(4.8e10, 0.20, 2800.0);
  const double r = 0.010, v = 20.0;  // each sphere at 10 m/s
  const HertzImpact theory{pair_moduli(glass, glass).e_star, r / 2, sphere_mass(r, 2800.0) / 2, v};
  const double dt = theory.contact_time() / 2000.0;
  DemSystem system = sphere_sphere(glass, r, v, frictionless_elastic(), dt);
  const ImpactRecord rec = run_impact(system, 4.0 / 3.0 * theory.e_star * std::sqrt(theory.r_eff), 100000);
  EXPECT_NEAR(rec.max_overlap / theory.max_overlap(), 1.0, 1e-3);
  EXPECT_NEAR(rec.max_normal_force / theory.max_force(), 1.0, 2e-3);
  EXPECT_NEAR(rec.contact_time / theory.contact_time(), 1.0, 5e-3);
  EXPECT_LT(rec.worst_hertz_deviation, 1e-9);
  // elastic: both spheres rebound at their incoming speed
  EXPECT_NEAR(rec.velocity_after.x(), -0.5 * v, 1e-4 * v);
  EXPECT_NEAR(rec.partner_velocity_after.x(), 0.5 * v, 1e-4 * v);
}

struct WallCase {
  const char* name;
  double young, nu, rho;
};

class SphereRigidWall : public ::testing::TestWithParam<WallCase> {};

TEST_P(SphereRigidWall, MatchesHertz) {  // Chung & Ooi test 2: R = 0.1 m at 0.2 m/s on a rigid plane
  const WallCase c = GetParam();
  const Material m = material_from_young(c.young, c.nu, c.rho);
  const double r = 0.1, v = 0.2;
  const HertzImpact theory{pair_moduli(m, rigid_material()).e_star, r, sphere_mass(r, c.rho), v};
  const double dt = theory.contact_time() / 2000.0;
  DemSystem system = sphere_wall(m, rigid_material(), r, v, frictionless_elastic(), dt);
  const ImpactRecord rec = run_impact(system, 4.0 / 3.0 * theory.e_star * std::sqrt(r), 100000);
  EXPECT_NEAR(rec.max_overlap / theory.max_overlap(), 1.0, 1e-3) << c.name;
  EXPECT_NEAR(rec.max_normal_force / theory.max_force(), 1.0, 2e-3) << c.name;
  EXPECT_NEAR(rec.contact_time / theory.contact_time(), 1.0, 5e-3) << c.name;
  EXPECT_LT(rec.worst_hertz_deviation, 1e-9) << c.name;
  EXPECT_NEAR(rec.velocity_after.z(), v, 1e-4 * v) << c.name;
}

INSTANTIATE_TEST_SUITE_P(ChungOoi, SphereRigidWall,
                         ::testing::Values(WallCase{"aluminium alloy", 7.0e10, 0.33, 2699.0},
                                           WallCase{"magnesium alloy", 4.0e10, 0.35, 1800.0}));

TEST(NormalImpact, GrainInsideACylinderWallReboundsRadially) {
  // The cup: a grain moving radially out inside a vertical cylinder of radius 100 r hits the wall like a plane.
  const Material glass;
  const double r = 1e-4, v = 1.0, cylinder = 100 * r;
  const Vec3 direction = Vec3(1.0, 1.0, 0.0).normalized();
  ParticleSystem grains;
  grains.add((cylinder - r * (1.0 + 1e-3)) * direction + Vec3(0, 0, 0.3 * r), r, glass.density, v * direction);
  Wall cup;
  cup.shape = WallShape::cylinder;
  cup.name = "cup";
  cup.normal = Vec3::UnitZ();
  cup.radius = cylinder;
  const HertzImpact theory{pair_moduli(glass, glass).e_star, r, sphere_mass(r, glass.density), v};
  DemSystem system(std::move(grains), open_box(2 * cylinder), {cup}, law_for(glass, glass, frictionless_elastic()),
                   law_for(glass, glass, frictionless_elastic()), GlobalDrag{},
                   settings_for(theory.contact_time() / 2000.0, r));
  Vec3 normal_seen = Vec3::Zero();
  for (int s = 0; s < 100000 && normal_seen.isZero(); ++s) {
    system.step();
    system.for_each_contact([&](const ContactView& c) { normal_seen = c.normal; });
  }
  EXPECT_NEAR(normal_seen.dot(-direction), 1.0, 1e-6);  // from the wall towards the axis
  const ImpactRecord rec = run_impact(system, 4.0 / 3.0 * theory.e_star * std::sqrt(r), 100000);
  EXPECT_NEAR(rec.max_overlap / theory.max_overlap(), 1.0, 2e-3);
  EXPECT_NEAR(rec.velocity_after.dot(direction), -v, 1e-4 * v);
  EXPECT_NEAR(rec.velocity_after.z(), 0.0, 1e-9);
}

// Schwager & Poeschel (1998) / Ramirez et al. (1999): for m* d'' = -rho d^1.5 - c d^0.5 d', with
// b = (c / rho) (rho / m*)^(2/5) v^(1/5), e = 1 - 1.15344 b + 0.79826 b^2 - ...
double restitution_series(double c, double rho, double m_eff, double v) {
  const double b = c / rho * std::pow(rho / m_eff, 0.4) * std::pow(v, 0.2);
  return 1.0 - 1.15344 * b + 0.79826 * b * b;
}

struct RestitutionCase {
  double b;  // target damping strength
  double v;  // approach speed [m/s]
  bool paper_form;
};

class Restitution : public ::testing::TestWithParam<RestitutionCase> {};

TEST_P(Restitution, FollowsTheBrilliantovSeries) {
  const RestitutionCase rc = GetParam();
  const Material glass;  // the project's glass
  const double r = 1e-4;
  const double m_eff = sphere_mass(r, glass.density) / 2;
  const double r_eff = r / 2;
  const double rho = 4.0 / 3.0 * pair_moduli(glass, glass).e_star * std::sqrt(r_eff);
  // choose c for the wanted b at 1 m/s, then impact at rc.v
  const double c = rc.b * rho / (std::pow(rho / m_eff, 0.4));
  ContactParameters p;
  p.friction = 0.0;
  p.forbid_attraction = false;  // the series is derived for the unclamped force
  if (rc.paper_form)
    p.gamma_n = c * std::pow(2.0, 1.5);  // c = gamma_n 2^(-3/2)
  else
    p.eta_n0 = c / (m_eff * std::sqrt(r_eff));  // c = eta_n0 m* sqrt(R*)
  const HertzImpact theory{pair_moduli(glass, glass).e_star, r_eff, m_eff, rc.v};
  DemSystem system = sphere_sphere(glass, r, rc.v, p, theory.contact_time() / 4000.0);
  const ImpactRecord rec = run_impact(system, 0.0, 100000);
  const double e = (rec.partner_velocity_after.x() - rec.velocity_after.x()) / rc.v;
  const double expected = restitution_series(c, rho, m_eff, rc.v);
  EXPECT_NEAR((1.0 - e) / (1.0 - expected), 1.0, 0.01) << "e = " << e << " series " << expected;
  // the first-order term alone is measurably worse at the stronger dampings: the test resolves the b^2 term
  if (rc.b >= 0.1) {
    const double first_order = 1.15344 * c / rho * std::pow(rho / m_eff, 0.4) * std::pow(rc.v, 0.2);
    EXPECT_GT(std::abs((1.0 - e) / first_order - 1.0), 0.03);
  }
  std::printf("b=%.2f v=%.1f: 1-e = %.6f, series %.6f\n", rc.b, rc.v, 1.0 - e, 1.0 - expected);
}

INSTANTIATE_TEST_SUITE_P(DampingAndSpeed, Restitution,
                         ::testing::Values(RestitutionCase{0.02, 1.0, true}, RestitutionCase{0.05, 1.0, true},
                                           RestitutionCase{0.1, 1.0, true}, RestitutionCase{0.05, 0.1, true},
                                           RestitutionCase{0.05, 10.0, true}, RestitutionCase{0.05, 1.0, false}));

TEST(Restitution, ClampedDampingLosesLessThanUnclamped) {
  const Material glass;
  const double r = 1e-4;
  const double m_eff = sphere_mass(r, glass.density) / 2;
  const double rho = 4.0 / 3.0 * pair_moduli(glass, glass).e_star * std::sqrt(r / 2);
  auto restitution = [&](bool clamp) {
    ContactParameters p;
    p.friction = 0.0;
    p.gamma_n = 0.3 * rho / std::pow(rho / m_eff, 0.4) * std::pow(2.0, 1.5);  // b = 0.3: strong damping
    p.forbid_attraction = clamp;
    DemSystem system = sphere_sphere(glass, r, 1.0, p, 1e-9);
    const ImpactRecord rec = run_impact(system, 0.0, 100000);
    return rec.partner_velocity_after.x() - rec.velocity_after.x();
  };
  const double clamped = restitution(true), free = restitution(false);
  EXPECT_LT(free, clamped);
  EXPECT_LT(clamped, 1.0);
}

}  // namespace
}  // namespace pressrig::dem
