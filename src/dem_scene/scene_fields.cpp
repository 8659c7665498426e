#include "dem_scene/scene_fields.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

namespace pressrig::dem_scene {

using nlohmann::json;

void DiagnosticContext::error(const std::string& pointer, std::string message) const {
  const protocol::TextLocation where = locator ? locator->find(pointer) : protocol::TextLocation{};
  diagnostics->push_back({file, where.line, where.column, pointer, std::move(message)});
}

SceneFields::SceneFields(const DiagnosticContext& context, std::string pointer, const json& object)
    : context_(context), pointer_(std::move(pointer)), object_(object) {}

bool SceneFields::check_object(std::initializer_list<std::string_view> allowed) {
  if (!object_.is_object()) {
    context_.error(pointer_, "expected an object, got " + quoted(object_));
    return false;
  }
  for (const auto& [key, value] : object_.items()) {
    bool known = false;
    for (std::string_view name : allowed) known = known || name == key;
    if (known) continue;
    std::string list;
    for (std::string_view name : allowed) list += (list.empty() ? "" : ", ") + std::string(name);
    context_.error(pointer_of(key), "unknown key \"" + key + "\" (allowed here: " + list + ")");
  }
  return true;
}

bool SceneFields::has(const std::string& key) const {
  return object_.is_object() && object_.contains(key);
}

const json* SceneFields::raw(const std::string& key) const {
  if (!has(key)) return nullptr;
  return &object_.at(key);
}

std::string SceneFields::pointer_of(const std::string& key) const {
  return pointer_ + "/" + protocol::pointer_token(key);
}

void SceneFields::error(const std::string& key, std::string message) const {
  context_.error(pointer_of(key), std::move(message));
}

std::optional<double> SceneFields::quantity_value(const json& value, const std::string& pointer,
                                                  units::Dimension dimension, bool allow_infinity) const {
  if (value.is_number()) return value.get<double>();
  if (value.is_string()) {
    const std::string text = value.get<std::string>();
    if (text == "infinity" || text == "inf") {
      if (allow_infinity) return std::numeric_limits<double>::infinity();
      context_.error(pointer,
                     "\"infinity\" is accepted only for friction and a wall material's shear_modulus or "
                     "young_modulus (a rigid wall); expected " +
                         units::describe(dimension) + " here");
      return std::nullopt;
    }
    try {
      // An angular velocity may be written in rad/s or, SI counting the radian as 1, in 1/s; not in Hz, a
      // cycle frequency, 2 pi rad/s each ("1 Hz" had been read as 1 rad/s).
      if (dimension == units::dims::angular_velocity) {
        const units::Quantity parsed = units::parse_quantity(text);
        if (parsed.dimension == units::dims::frequency) {
          if (text.find("Hz") != std::string::npos)
            throw units::UnitError(text,
                                   "Hz is a cycle frequency: give an angular velocity in rad/s "
                                   "(1 Hz is 2 pi rad/s)");
          return parsed.value;
        }
      }
      return units::parse_as(text, dimension);
    } catch (const units::UnitError& problem) {
      // "Infinity", "INF": the spelling, not the idea, is what is wrong
      std::string lower = text;
      std::transform(lower.begin(), lower.end(), lower.begin(),
                     [](unsigned char c) { return std::tolower(c); });
      const bool misspelt_infinity = allow_infinity && (lower == "infinity" || lower == "inf");
      context_.error(pointer,
                     std::string(problem.what()) + (misspelt_infinity ? " (write \"infinity\")" : ""));
      return std::nullopt;
    }
  }
  context_.error(
      pointer,
      "expected " + units::describe(dimension) + " as a number in SI units or text such as \"" +
          (dimension == units::dims::dimensionless ? std::string("0.5") : "1 " + units::si_unit(dimension)) +
          "\"" + (allow_infinity ? " or \"infinity\"" : "") + ", got " + quoted(value));
  return std::nullopt;
}

std::optional<double> SceneFields::quantity(const std::string& key, units::Dimension dimension,
                                            bool allow_infinity) {
  const json* value = raw(key);
  if (!value) return std::nullopt;
  return quantity_value(*value, pointer_of(key), dimension, allow_infinity);
}

std::optional<double> SceneFields::number(const std::string& key) {
  const json* value = raw(key);
  if (!value) return std::nullopt;
  if (value->is_number()) return value->get<double>();
  error(key, "expected a number in SI units, got " + quoted(*value));
  return std::nullopt;
}

std::optional<std::int64_t> SceneFields::integer(const std::string& key) {
  const json* value = raw(key);
  if (!value) return std::nullopt;
  if (value->is_number_integer()) return value->get<std::int64_t>();
  // 3e5 is an integer written the short way
  if (value->is_number_float()) {
    const double x = value->get<double>();
    if (std::isfinite(x) && x == std::floor(x) && std::abs(x) < 9.0e15) return static_cast<std::int64_t>(x);
  }
  error(key, "expected an integer, got " + quoted(*value));
  return std::nullopt;
}

std::optional<std::uint64_t> SceneFields::count(const std::string& key) {
  const json* value = raw(key);
  if (!value) return std::nullopt;
  if (value->is_number_unsigned()) return value->get<std::uint64_t>();
  const std::optional<std::int64_t> n = integer(key);
  if (!n) return std::nullopt;
  if (*n < 0) {
    error(key, "cannot be negative, got " + quoted(*value));
    return std::nullopt;
  }
  return static_cast<std::uint64_t>(*n);
}

std::optional<bool> SceneFields::flag(const std::string& key) {
  const json* value = raw(key);
  if (!value) return std::nullopt;
  if (value->is_boolean()) return value->get<bool>();
  error(key, "expected true or false, got " + quoted(*value));
  return std::nullopt;
}

std::optional<std::string> SceneFields::text(const std::string& key) {
  const json* value = raw(key);
  if (!value) return std::nullopt;
  if (!value->is_string()) {
    error(key, "expected a string, got " + quoted(*value));
    return std::nullopt;
  }
  if (const std::string bad = protocol::control_character_problem(value->get<std::string>()); !bad.empty()) {
    error(key, bad);
    return std::nullopt;
  }
  return value->get<std::string>();
}

std::optional<dem::Vec3> SceneFields::vector(const std::string& key, units::Dimension dimension) {
  const json* value = raw(key);
  if (!value) return std::nullopt;
  if (!value->is_array() || value->size() != 3) {
    error(key,
          "expected [x, y, z] (three values, " + units::describe(dimension) + "), got " + quoted(*value));
    return std::nullopt;
  }
  dem::Vec3 v;
  bool ok = true;
  for (std::size_t k = 0; k < 3; ++k) {
    const auto component =
        quantity_value((*value)[k], pointer_of(key) + "/" + std::to_string(k), dimension, false);
    ok = ok && component.has_value();
    if (component) v[static_cast<Eigen::Index>(k)] = *component;
  }
  if (!ok) return std::nullopt;
  return v;
}

void SceneFields::read(const std::string& key, double& target, units::Dimension dimension,
                       bool allow_infinity) {
  if (auto v = quantity(key, dimension, allow_infinity)) target = *v;
}

void SceneFields::read(const std::string& key, std::uint64_t& target) {
  if (auto v = count(key)) target = *v;
}

void SceneFields::read(const std::string& key, bool& target) {
  if (auto v = flag(key)) target = *v;
}

void SceneFields::require(const std::string& key, bool satisfied, const std::string& requirement) const {
  if (satisfied || !has(key)) return;
  error(key, key + " " + requirement + ", got " + quoted(object_.at(key)));
}

}  // namespace pressrig::dem_scene
