#include "sim/specimen/specimen_factory.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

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

// Values each in its old range that made no specimen (until 2026-12-25): a Poisson ratio towards 1 (a 7.5 MN
// load at the first tick), a volume fraction past the densest packing, more compaction than any packing
// allows, a shear modulus whose skeleton modulus overflows (a load of inf N).
TEST(SpecimenFactory, ValuesThatMakeNoPackingAreRefused) {
  const std::vector<std::tuple<std::string, std::map<std::string, double>, std::string>> cases = {
      {"elastic", {{"poisson_ratio", 0.9999999}}, "'poisson_ratio' = 0.9999999 must be in (0, 0.5)"},
      {"granular", {{"poisson_ratio", 0.5}}, "must be in (0, 0.5)"},
      {"granular", {{"volume_fraction", 0.99}}, "the densest packing of spheres"},
      {"elastic", {{"volume_fraction", 0.75}}, "the densest packing of spheres"},
      {"granular", {{"irreversible_strain", 1.5}}, "would compact the packing past the densest one"},
      {"granular", {{"shear_modulus", 1e13}}, "above any grain material's"},
      {"elastic", {{"shear_modulus", 1e308}}, "above any grain material's"},
      {"elastic",
       {{"coordination_number", 1e300}, {"volume_fraction", 0.7}, {"shear_modulus", 1e12}},
       "give a skeleton modulus Y = inf Pa, above 4e+12 Pa"},
      {"granular", {{"coordination_number", 1e5}}, "above 4e+12 Pa"},
      {"granular", {{"volume_fraction", 0.7405}}, "'volume_fraction' = 0.7405 must be in (0, 0.74048]"},
  };
  for (const auto& [model, overrides, fragment] : cases) {
    const auto message = message_of([&] { make_specimen(model, cup, overrides); });
    EXPECT_NE(message.find(fragment), std::string::npos) << model << ": " << message;
  }
  // the defaults, and the shipped ladder's, are well inside
  EXPECT_EQ(message_of([] { make_specimen("granular", cup, {{"volume_fraction", 0.64}}); }), "");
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
