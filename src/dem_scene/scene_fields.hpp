// Reading the typed members of one JSON object of a scene file, collecting every problem as a Diagnostic at
// the member's JSON pointer and line:column instead of stopping at the first.
//
// Internal to pressrig_dem_scene. Short-lived: a SceneFields lives while one object is read, on the loading
// thread; it refers to the document, the locator and the diagnostics list, which outlive it.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/diagnostic.hpp"
#include "protocol/json_locator.hpp"
#include "protocol/json_text.hpp"
#include "sim/dem/vec3.hpp"
#include "units/units.hpp"

namespace pressrig::dem_scene {

// Where diagnostics go and how pointers become positions: one per scene file.
struct DiagnosticContext {
  std::string file;
  const protocol::JsonLocator* locator = nullptr;
  std::vector<protocol::Diagnostic>* diagnostics = nullptr;

  void error(const std::string& pointer, std::string message) const;
};

class SceneFields {
 public:
  SceneFields(const DiagnosticContext& context, std::string pointer, const nlohmann::json& object);

  // Reports every member not in `allowed`; false (and reported) when the value is not an object.
  bool check_object(std::initializer_list<std::string_view> allowed);
  bool has(const std::string& key) const;
  const nlohmann::json* raw(const std::string& key) const;
  std::string pointer_of(const std::string& key) const;
  void error(const std::string& key, std::string message) const;

  // A number is taken as SI; a string is parsed with its unit and checked against `dimension`.
  // `allow_infinity` accepts the string "infinity" (friction, a rigid wall's modulus).
  std::optional<double> quantity(const std::string& key, units::Dimension dimension,
                                 bool allow_infinity = false);
  // A plain number (for coefficients whose unit has fractional exponents, e.g. kg/(s m^(1/2))).
  std::optional<double> number(const std::string& key);
  std::optional<std::uint64_t> count(const std::string& key);  // integer >= 0
  std::optional<std::int64_t> integer(const std::string& key);
  std::optional<bool> flag(const std::string& key);
  std::optional<std::string> text(const std::string& key);
  std::optional<dem::Vec3> vector(const std::string& key, units::Dimension dimension);

  // Reads `key` into `target` when present; leaves the default otherwise.
  void read(const std::string& key, double& target, units::Dimension dimension, bool allow_infinity = false);
  void read(const std::string& key, std::uint64_t& target);
  void read(const std::string& key, bool& target);

  // Reports a value outside its physical range: `requirement` reads "must be > 0", "must lie in [0, 1)".
  void require(const std::string& key, bool satisfied, const std::string& requirement) const;

 private:
  std::optional<double> quantity_value(const nlohmann::json& value, const std::string& pointer,
                                       units::Dimension dimension, bool allow_infinity) const;

  const DiagnosticContext& context_;
  std::string pointer_;
  const nlohmann::json& object_;
};

using protocol::quoted;  // JSON text of a value, shortened for messages

}  // namespace pressrig::dem_scene
