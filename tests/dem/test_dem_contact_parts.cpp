// The contact-law parts in isolation: Hertz, Mindlin increment and rotation, Coulomb cap and sliding flag,
// mu = 0 and mu = infinity, the two damping forms and their conventions.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "sim/dem/contact_law.hpp"

namespace pressrig::dem {
namespace {

ContactGeometry geometry(double overlap, double r_eff, double m_eff, const Vec3& vt = Vec3::Zero(),
                         double vn = 0.0) {
  ContactGeometry g;
  g.normal = Vec3::UnitZ();
  g.overlap = overlap;
  g.effective_radius = r_eff;
  g.effective_mass = m_eff;
  g.contact_radius = std::sqrt(r_eff * overlap);
  g.normal_velocity = vn;
  g.tangential_velocity = vt;
  return g;
}

TEST(ContactParts, PairModuliOfGlassMatchTheClosedForms) {
  Material glass;
  const PairModuli m = pair_moduli(glass, glass);
  EXPECT_NEAR(m.e_star, glass.youngs_modulus() / (2.0 * (1.0 - 0.04)), 1e-6 * m.e_star);
  EXPECT_NEAR(m.g_star, glass.shear_modulus / (2.0 * (2.0 - 0.2)), 1e-6 * m.g_star);
  Material rigid;
  rigid.shear_modulus = std::numeric_limits<double>::infinity();
  EXPECT_NEAR(pair_moduli(glass, rigid).e_star, 2.0 * m.e_star, 1e-6 * m.e_star);
}

TEST(ContactParts, HertzForceAndEnergy) {
  HertzNormal hertz{4.0 / 3.0 * 1e10};
  const ContactGeometry g = geometry(1e-6, 5e-5, 1e-8);
  const double expected = 4.0 / 3.0 * 1e10 * std::sqrt(5e-5) * std::pow(1e-6, 1.5);
  EXPECT_NEAR(hertz.force(g), expected, 1e-12 * expected);
  // dE/dd = F
  const double h = 1e-10;
  const double de = (hertz.energy(1e-6 + h, std::sqrt(5e-5 * (1e-6 + h))) -
                     hertz.energy(1e-6 - h, std::sqrt(5e-5 * (1e-6 - h)))) / (2 * h);
  EXPECT_NEAR(de, expected, 1e-6 * expected);
}

TEST(ContactParts, MindlinIncrementIsMinusStiffnessTimesContactRadiusTimesDisplacement) {
  MindlinTangential t{8.0 * 1e10, std::numeric_limits<double>::infinity()};
  const ContactGeometry g = geometry(1e-6, 5e-5, 1e-8, Vec3(0.01, 0.0, 0.0));
  TangentialHistory h;
  std::uint8_t sliding = 7;
  const double dt = 1e-8;
  const Vec3 f1 = t.force(g, 0.0, 1.0, dt, h, sliding);
  const double k = 8.0 * 1e10 * g.contact_radius;
  EXPECT_NEAR(f1.x(), -k * 0.01 * dt, 1e-12 * k * 0.01 * dt);
  EXPECT_EQ(f1.y(), 0.0);
  EXPECT_EQ(sliding, 0);
  const Vec3 f2 = t.force(g, 0.0, 1.0, dt, h, sliding);
  EXPECT_NEAR(f2.x(), 2.0 * f1.x(), 1e-12 * std::abs(f1.x()));
}

TEST(ContactParts, StoredForceIsRotatedOntoTheNewTangentPlaneKeepingItsMagnitude) {
  MindlinTangential t{8.0e10, std::numeric_limits<double>::infinity()};
  TangentialHistory h;
  h.elastic_force = Vec3(3.0, 4.0, 0.0);
  for (double angle : {1e-6, 0.3}) {  // the series branch and the exact branch
    ContactGeometry g = geometry(1e-6, 5e-5, 1e-8);
    g.normal = Vec3(std::sin(angle), 0.0, std::cos(angle));
    TangentialHistory copy = h;
    std::uint8_t sliding = 0;
    const Vec3 f = t.force(g, 0.0, 1.0, 0.0, copy, sliding);
    EXPECT_NEAR(f.dot(g.normal), 0.0, 1e-14);
    EXPECT_NEAR(f.norm(), 5.0, 1e-13);
  }
}

TEST(ContactParts, CoulombCapSetsSlidingAndResetsTheSpring) {
  MindlinTangential t{8.0e10, 0.5};
  const ContactGeometry g = geometry(1e-6, 5e-5, 1e-8, Vec3(1.0, 0.0, 0.0));
  TangentialHistory h;
  std::uint8_t sliding = 0;
  const double fn = 1e-3;
  const double damping = 1e-5;
  Vec3 f;
  for (int s = 0; s < 1000 && !sliding; ++s) f = t.force(g, damping, fn, 1e-8, h, sliding);
  ASSERT_EQ(sliding, 1);
  EXPECT_NEAR(f.norm(), 0.5 * fn, 1e-15);
  EXPECT_LT(f.x(), 0.0);  // opposes the slip
  // spring + damping reproduces the capped force
  EXPECT_NEAR((h.elastic_force - damping * g.tangential_velocity - f).norm(), 0.0, 1e-18);
  // reversing the slip unloads elastically first: not sliding any more
  const ContactGeometry back = geometry(1e-6, 5e-5, 1e-8, Vec3(-1e-3, 0.0, 0.0));
  t.force(back, 0.0, fn, 1e-8, h, sliding);
  EXPECT_EQ(sliding, 0);
}

TEST(ContactParts, FrictionlessAndNoSlipLimits) {
  const ContactGeometry g = geometry(1e-6, 5e-5, 1e-8, Vec3(1.0, 0.0, 0.0));
  TangentialHistory h;
  std::uint8_t sliding = 0;
  MindlinTangential frictionless{8.0e10, 0.0};
  EXPECT_EQ(frictionless.force(g, 0.0, 1.0, 1e-8, h, sliding).norm(), 0.0);
  EXPECT_EQ(sliding, 1);
  // without any tangential motion (a head-on impact) the force is 0, not NaN from 0 / sqrt(0)
  const ContactGeometry head_on = geometry(1e-6, 5e-5, 1e-8, Vec3::Zero());
  TangentialHistory still;
  EXPECT_EQ(frictionless.force(head_on, 1e-3, 1.0, 1e-8, still, sliding).norm(), 0.0);
  MindlinTangential sticky{8.0e10, std::numeric_limits<double>::infinity()};
  TangentialHistory h2;
  Vec3 f;
  for (int s = 0; s < 100000; ++s) f = sticky.force(g, 0.0, 1.0, 1e-8, h2, sliding);
  EXPECT_EQ(sliding, 0);
  EXPECT_GT(f.norm(), 100.0);  // far beyond mu * F_n = 1 N for any mu of order one
}

// With no normal force (a damped collision's end, where the damping cancels the elastic force and the law
// clamps it at 0) there is no friction to hold a spring, whatever mu: mu = infinity is the limit of large mu.
TEST(ContactParts, NoNormalForceHoldsNoTangentialForceEvenWithoutSlipLimit) {
  const ContactGeometry g = geometry(1e-6, 5e-5, 1e-8, Vec3(1.0, 0.0, 0.0));
  for (const double mu : {1e12, std::numeric_limits<double>::infinity()}) {
    MindlinTangential t{8.0e10, mu};
    TangentialHistory h;
    h.elastic_force = Vec3(0.0, 2.0, 0.0);  // a spring loaded while the contact was pressed
    std::uint8_t sliding = 0;
    const Vec3 f = t.force(g, 1e-3, 0.0, 1e-8, h, sliding);
    EXPECT_EQ(f, Vec3::Zero()) << "mu " << mu;
    EXPECT_EQ(sliding, 1) << "mu " << mu;
    EXPECT_TRUE(h.elastic_force.allFinite()) << "mu " << mu;
  }
}

TEST(ContactParts, DampingConventions) {
  const ContactGeometry g = geometry(4e-6, 5e-5, 2e-8);
  // paper: f = -gamma xi^(1/2) xi_dot with xi = d/2  =>  c = gamma (d/2)^(1/2) / 2
  BrilliantovDamping paper{2e-3, 2e-4};
  const DampingCoefficients c = paper.coefficients(g);
  EXPECT_NEAR(c.normal, 2e-3 * std::sqrt(2e-6) / 2.0, 1e-18);
  EXPECT_NEAR(c.tangential, 2e-4 * std::sqrt(2e-6) / 2.0, 1e-19);
  // LAMMPS viscoelastic: c = eta_n0 m* a
  MassScaledDamping lammps{1e11, 0.5};
  const DampingCoefficients l = lammps.coefficients(g);
  EXPECT_NEAR(l.normal, 1e11 * 2e-8 * g.contact_radius, 1e-12 * l.normal);
  EXPECT_NEAR(l.tangential, 0.5 * l.normal, 1e-15 * l.normal);
}

TEST(ContactParts, LawClampsAttractionWhenAsked) {
  Material glass;
  ContactParameters p;
  p.eta_n0 = 1e13;
  ContactLaw law = make_contact_law(glass, glass, p, "test");
  const ContactGeometry g = geometry(1e-7, 5e-5, 1e-8, Vec3::Zero(), +5.0);  // separating fast
  TangentialHistory h;
  std::uint8_t sliding = 0;
  EXPECT_EQ(law.evaluate(g, 1e-8, h, sliding).normal_force, 0.0);
  law.forbid_attraction = false;
  EXPECT_LT(law.evaluate(g, 1e-8, h, sliding).normal_force, 0.0);
}

TEST(ContactParts, InvalidParametersAreRejectedWithContext) {
  Material glass;
  ContactParameters p;
  p.friction = -0.1;
  try {
    make_contact_law(glass, glass, p, "scene grains");
    FAIL() << "negative friction accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("scene grains"), std::string::npos);
  }
  p.friction = std::numeric_limits<double>::infinity();
  EXPECT_NO_THROW(make_contact_law(glass, glass, p, "x"));
  Material bad;
  bad.poisson_ratio = 0.7;
  EXPECT_THROW(make_contact_law(bad, glass, ContactParameters{}, "x"), std::invalid_argument);
}

}  // namespace
}  // namespace pressrig::dem
