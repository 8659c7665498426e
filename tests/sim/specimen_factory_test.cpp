#include <gtest/gtest.h>

#include <functional>
#include <stdexcept>
#include <string>

#include "sim/specimen/specimen_factory.hpp"

namespace pressrig::sim {
namespace {

const frame::SpecimenGeometry cup{0.0762, 2.027e-3, 355e-6};

std::string message_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "";
}

TEST(SpecimenFactory, BuildsEveryListedModelWithItsName) {
  for (const auto& name : specimen_model_names()) {
    const auto specimen = make_specimen(name, cup);
    ASSERT_NE(specimen, nullptr);
    EXPECT_EQ(specimen->name(), name);
    EXPECT_DOUBLE_EQ(specimen->height(), cup.height);
    EXPECT_FALSE(specimen->broken());
  }
}

TEST(SpecimenFactory, UnknownModelIsNamedInTheError) {
  const auto message = message_of([] { make_specimen("jelly", cup); });
  EXPECT_NE(message.find("jelly"), std::string::npos) << message;
  EXPECT_NE(message.find("granular"), std::string::npos) << "should list the known models: " << message;
}

TEST(SpecimenFactory, UnknownParameterNamesModelAndKey) {
  const auto message = message_of([] { make_specimen("granular", cup, {{"tau2", 3.0}}); });
  EXPECT_NE(message.find("granular"), std::string::npos) << message;
  EXPECT_NE(message.find("tau2"), std::string::npos) << message;
}

TEST(SpecimenFactory, BadValueNamesTheKey) {
  const auto message = message_of([] { make_specimen("elastic", cup, {{"poisson_ratio", 1.5}}); });
  EXPECT_NE(message.find("poisson_ratio"), std::string::npos) << message;
  EXPECT_NE(message_of([] { make_specimen("granular", cup, {{"A", 0.95}, {"B", 0.09}}); }), "")
      << "A + B >= 1 leaves no logarithmic part and must be refused";
}

TEST(SpecimenFactory, BadGeometryIsRefused) {
  const auto message = message_of([] { make_specimen("elastic", {0.0, 2e-3, 0.0}); });
  EXPECT_NE(message.find("height"), std::string::npos) << message;
}

TEST(SpecimenFactory, ListsParametersWithDefaultsAndUnits) {
  const auto& specs = specimen_parameters("granular");
  bool found_tau1 = false;
  for (const auto& spec : specs) {
    EXPECT_FALSE(spec.unit.empty()) << spec.name;
    EXPECT_FALSE(spec.description.empty()) << spec.name;
    if (spec.name == "tau1") {
      found_tau1 = true;
      EXPECT_DOUBLE_EQ(spec.default_value, 1.4);
      EXPECT_EQ(spec.unit, "s");
    }
  }
  EXPECT_TRUE(found_tau1);
  EXPECT_THROW(specimen_parameters("nope"), std::invalid_argument);
}

TEST(SpecimenFactory, OverridesChangeTheModel) {
  auto soft = make_specimen("elastic", cup, {{"shear_modulus", 1e9}});
  auto stiff = make_specimen("elastic", cup);
  EXPECT_LT(soft->step(1e-4, 1e-3), stiff->step(1e-4, 1e-3));
}

}  // namespace
}  // namespace pressrig::sim
