#include <gtest/gtest.h>

#include <cmath>

#include "sim/specimen/elastic_specimen.hpp"
#include "sim/specimen/specimen_factory.hpp"

namespace pressrig::sim {
namespace {

const frame::SpecimenGeometry cup{0.0762, 2.027e-3, 355e-6};

TEST(ElasticSpecimen, ModulusFromEffectiveMediumTheory) {
  // k_n = 4 G / (1 - nu) = 1.45e11 Pa; Y = k_n phi Z / (6 pi) = 2.77e10 Pa for phi = 0.6, Z = 6.
  const double expected = 4.0 * 29e9 / 0.8 * 0.6 * 6.0 / (6.0 * 3.141592653589793);
  EXPECT_NEAR(effective_medium_modulus(29e9, 0.2, 0.6, 6.0), expected, 1.0);
  EXPECT_NEAR(expected, 2.77e10, 0.01e10);
}

TEST(ElasticSpecimen, ForceFollowsStrainToTheThreeHalves) {
  auto specimen = make_specimen("elastic", cup);
  const double modulus = effective_medium_modulus(29e9, 0.2, 0.6, 6.0);
  for (double strain : {1e-5, 1e-4, 1e-3, 4e-3}) {
    const double force = specimen->step(strain * cup.height, 1e-3);
    EXPECT_NEAR(force, modulus * std::pow(strain, 1.5) * cup.area, 1e-9 * force) << strain;
  }
  const double f1 = specimen->step(1e-3 * cup.height, 1e-3);
  const double f2 = specimen->step(2e-3 * cup.height, 1e-3);
  EXPECT_NEAR(f2 / f1, std::pow(2.0, 1.5), 1e-12);
}

TEST(ElasticSpecimen, NoForceOutOfContact) {
  auto specimen = make_specimen("elastic", cup);
  EXPECT_EQ(specimen->step(-1e-4, 1e-3), 0.0);
  EXPECT_EQ(specimen->tangent_stiffness(), 0.0);
}

TEST(ElasticSpecimen, TangentStiffnessIsTheDerivative) {
  auto specimen = make_specimen("elastic", cup);
  const double c = 2e-4;
  const double h = 1e-9;
  const double below = specimen->step(c - h, 1e-3);
  const double above = specimen->step(c + h, 1e-3);
  specimen->step(c, 1e-3);
  EXPECT_NEAR(specimen->tangent_stiffness(), (above - below) / (2 * h), 1e-5 * specimen->tangent_stiffness());
}

TEST(ElasticSpecimen, ReversibleWithoutMemory) {
  auto specimen = make_specimen("elastic", cup);
  const double before = specimen->step(1e-4, 1e-3);
  for (int i = 0; i < 1000; ++i) specimen->step(1e-4 + 1e-4 * std::sin(i * 0.01), 1e-3);
  EXPECT_EQ(specimen->step(1e-4, 1e-3), before);
  EXPECT_DOUBLE_EQ(specimen->rest_height(), cup.height);
  EXPECT_NEAR(specimen->volume_fraction(), 0.6 * cup.height / (cup.height - 1e-4), 1e-12);
}

TEST(ElasticSpecimen, BreaksAboveTheBreakStress) {
  auto specimen = make_specimen("elastic", cup, {{"break_stress", 1e6}});
  EXPECT_GT(specimen->step(1e-5, 1e-3), 0.0);  // 0.04 MPa
  EXPECT_FALSE(specimen->broken());
  EXPECT_EQ(specimen->step(2e-3 * cup.height, 1e-3), 0.0);
  EXPECT_TRUE(specimen->broken());
}

}  // namespace
}  // namespace pressrig::sim
