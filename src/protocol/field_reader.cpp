#include "protocol/field_reader.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>

namespace pressrig::protocol {

using nlohmann::json;

void DiagnosticSink::error(const SourceFile& file, const std::string& pointer, std::string message) {
  const TextLocation where = file.locator.find(pointer);
  diagnostics_.push_back({file.path, where.line, where.column, pointer, std::move(message)});
}

void DiagnosticSink::drop_repeats(std::size_t from, std::size_t since) {
  const auto same = [](const Diagnostic& a, const Diagnostic& b) {
    return a.file == b.file && a.pointer == b.pointer && a.message == b.message;
  };
  const auto earlier_begin = diagnostics_.begin() + static_cast<std::ptrdiff_t>(from);
  const auto earlier_end = diagnostics_.begin() + static_cast<std::ptrdiff_t>(since);
  const auto kept = std::remove_if(earlier_end, diagnostics_.end(), [&](const Diagnostic& d) {
    return std::any_of(earlier_begin, earlier_end, [&](const Diagnostic& e) { return same(d, e); });
  });
  diagnostics_.erase(kept, diagnostics_.end());
}

void DiagnosticSink::error_without_place(std::string file, std::string message) {
  diagnostics_.push_back({std::move(file), 0, 0, "", std::move(message)});
}

FieldReader::FieldReader(const SourceFile& file, std::string pointer, const json& object, const Scope& scope,
                         DiagnosticSink& sink)
    : file_(file), pointer_(std::move(pointer)), object_(object), scope_(scope), sink_(sink) {}

namespace {

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> previous(b.size() + 1), current(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) previous[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    current[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t substitution = previous[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      current[j] = std::min({previous[j] + 1, current[j - 1] + 1, substitution});
    }
    std::swap(previous, current);
  }
  return previous[b.size()];
}

}  // namespace

bool FieldReader::check_object(std::initializer_list<std::string_view> allowed) {
  if (!object_.is_object()) {
    sink_.error(file_, pointer_, "expected an object, got " + quoted(object_));
    return false;
  }
  for (const auto& [key, value] : object_.items()) {
    bool known = false;
    for (const auto candidate : allowed) known = known || candidate == key;
    if (known) continue;
    std::string expected;
    std::string_view closest;
    std::size_t closest_distance = 3;  // suggest only near misses: typos, not different words
    for (const auto candidate : allowed) {
      expected += (expected.empty() ? "" : ", ") + std::string(candidate);
      if (const auto distance = edit_distance(key, candidate); distance < closest_distance) {
        closest = candidate;
        closest_distance = distance;
      }
    }
    std::string message = "unknown key " + quoted_text(key);
    if (!closest.empty()) message += " (did you mean \"" + std::string(closest) + "\"?)";
    sink_.error(file_, pointer_of(key), message + "; expected one of: " + expected);
  }
  return true;
}

bool FieldReader::has(const std::string& key) const { return object_.is_object() && object_.contains(key); }

std::string FieldReader::pointer_of(const std::string& key) const { return pointer_ + "/" + pointer_token(key); }

const json* FieldReader::raw(const std::string& key) const {
  if (!has(key)) return nullptr;
  return &object_.at(key);
}

void FieldReader::error(const std::string& key, std::string message) {
  sink_.error(file_, key.empty() ? pointer_ : pointer_of(key), std::move(message));
}

void FieldReader::require(const std::string& key) {
  if (!has(key)) sink_.error(file_, pointer_, "missing required key \"" + key + "\"");
}

namespace {

bool starts_identifier(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; }
bool continues_identifier(char c) { return starts_identifier(c) || (c >= '0' && c <= '9'); }

}  // namespace

bool is_free_text(const std::string& key) {
  return key == "comment" || key == "description";
}

void collect_references(const json& value, std::set<std::string>& names) {
  if (value.is_object()) {
    for (const auto& [key, item] : value.items())
      if (!is_free_text(key)) collect_references(item, names);
    return;
  }
  if (value.is_array()) {
    for (const auto& item : value) collect_references(item, names);
    return;
  }
  if (!value.is_string()) return;
  const auto& text = value.get_ref<const std::string&>();
  for (std::size_t i = text.find('$'); i != std::string::npos; i = text.find('$', i + 1)) {
    std::size_t end = i + 1;
    if (end < text.size() && starts_identifier(text[end]))
      while (end < text.size() && continues_identifier(text[end])) ++end;
    if (end > i + 1) names.insert(text.substr(i + 1, end - i - 1));
  }
}

namespace {

std::string known_names(const Scope& scope) {
  if (scope.empty()) return "none declared";
  std::string names;
  for (const auto& [name, binding] : scope) names += (names.empty() ? "$" : ", $") + name;
  return names;
}

std::string as_text(const json& value) { return value.is_string() ? value.get<std::string>() : value.dump(); }

}  // namespace

std::optional<json> FieldReader::substitute(const json& value, const std::string& pointer, std::string& note) {
  if (!value.is_string()) return value;
  const auto& text = value.get_ref<const std::string&>();
  if (text.find('$') == std::string::npos) return value;
  std::string result;
  bool ok = true;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '$') {
      result += text[i];
      continue;
    }
    std::size_t end = i + 1;
    if (end < text.size() && starts_identifier(text[end])) {
      while (end < text.size() && continues_identifier(text[end])) ++end;
    }
    const std::string name = text.substr(i + 1, end - i - 1);
    if (name.empty()) {
      sink_.error(file_, pointer, "'$' must be followed by a parameter name in " + quoted(value));
      return std::nullopt;
    }
    const auto found = scope_.find(name);
    if (found == scope_.end()) {
      sink_.error(file_, pointer, "unknown parameter $" + name + " (known: " + known_names(scope_) + ")");
      ok = false;
    } else {
      if (i == 0 && end == text.size()) {
        note = " (from $" + name + " = " + quoted(found->second.value) + ", " + found->second.origin + ")";
        return found->second.value;
      }
      note += " (from $" + name + " = " + quoted(found->second.value) + ", " + found->second.origin + ")";
      result += as_text(found->second.value);
    }
    i = end - 1;
  }
  if (!ok) return std::nullopt;
  return json(result);
}

std::string FieldReader::origin(const std::string& key) {
  const json* value = raw(key);
  if (!value || !value->is_string() || value->get_ref<const std::string&>().find('$') == std::string::npos)
    return "";
  std::string note;
  substitute(*value, pointer_of(key), note);
  return note;
}

std::optional<std::string> FieldReader::text(const std::string& key) {
  const json* value = raw(key);
  if (!value) return std::nullopt;
  std::string note;
  const auto resolved = substitute(*value, pointer_of(key), note);
  if (!resolved) return std::nullopt;
  if (!resolved->is_string()) {
    error(key, "expected a string, got " + quoted(*resolved) + note);
    return std::nullopt;
  }
  if (const std::string bad = control_character_problem(resolved->get<std::string>()); !bad.empty()) {
    error(key, bad + note);
    return std::nullopt;
  }
  return resolved->get<std::string>();
}

std::optional<double> FieldReader::quantity(const std::string& key, const Expectation& expected) {
  const json* value = raw(key);
  if (!value) return std::nullopt;
  std::string note;
  const auto resolved = substitute(*value, pointer_of(key), note);
  if (!resolved) return std::nullopt;
  const std::string wanted = expected.noun + " (" + units::si_unit(expected.dimension) + ")";
  if (resolved->is_number()) {
    if (expected.dimension != units::dims::dimensionless) {
      error(key, "expected " + wanted + " with a unit, as a string like \"1 " +
                     units::si_unit(expected.dimension) + "\", got " + quoted(*resolved) + note);
      return std::nullopt;
    }
    const double number = resolved->get<double>();
    if (!std::isfinite(number)) {
      error(key, "expected a finite number, got " + quoted(*resolved) + note);
      return std::nullopt;
    }
    return number;
  }
  if (!resolved->is_string()) {
    error(key, "expected " + wanted + " as a string, got " + quoted(*resolved) + note);
    return std::nullopt;
  }
  try {
    const units::Quantity parsed = units::parse_quantity(resolved->get<std::string>());
    if (parsed.dimension != expected.dimension) {
      error(key, "expected " + wanted + ", got " + quoted(*resolved) + ", which is " +
                     units::describe(parsed.dimension) + note);
      return std::nullopt;
    }
    return parsed.value;
  } catch (const units::UnitError& problem) {
    // this message already shows the quoted text: the unit parser's reason alone (when it has one)
    // (displayable: the reason repeats the unit as written, which may hold an escape sequence)
    const std::string reason = displayable(problem.reason().empty() ? problem.what() : problem.reason());
    error(key, "expected " + wanted + ", got " + quoted(*resolved) + ": " + reason + note);
    return std::nullopt;
  }
}

std::optional<std::uint64_t> FieldReader::count(const std::string& key) {
  const json* value = raw(key);
  if (!value) return std::nullopt;
  std::string note;
  auto resolved = substitute(*value, pointer_of(key), note);
  if (!resolved) return std::nullopt;
  // Counts are JSON integers. A --set value is text by nature, so one of digits only is a count
  // (--set cycles=3600); a string in the file is not ("3600", "$n" with "n": "3600"), nor text with a space
  // or a sign (stoll had taken " 3600" and "+3600").
  const auto& written = value->is_string() ? value->get_ref<const std::string&>() : std::string();
  const auto binding = written.starts_with("$") ? scope_.find(written.substr(1)) : scope_.end();
  const bool set_as_text = binding != scope_.end() && binding->second.from_command_line;
  if (resolved->is_string() && set_as_text) {
    const auto& text = resolved->get_ref<const std::string&>();
    long long parsed = 0;
    const auto [end, problem] = std::from_chars(text.data(), text.data() + text.size(), parsed);
    if (!text.empty() && std::isdigit(static_cast<unsigned char>(text.front())) && problem == std::errc{} &&
        end == text.data() + text.size())
      resolved = json(parsed);
  }
  if (!resolved->is_number_integer() || resolved->get<long long>() <= 0) {
    const std::string hint = !resolved->is_string() ? ""
                             : set_as_text          ? "; a count given with --set is digits only"
                                                    : "; a count is a JSON integer (3600, not \"3600\")";
    error(key, "expected a positive whole number, got " + quoted(*resolved) + note + hint);
    return std::nullopt;
  }
  return resolved->get<std::uint64_t>();
}

std::optional<bool> FieldReader::flag(const std::string& key) {
  const json* value = raw(key);
  if (!value) return std::nullopt;
  if (!value->is_boolean()) {
    error(key, "expected true or false, got " + quoted(*value));
    return std::nullopt;
  }
  return value->get<bool>();
}

}  // namespace pressrig::protocol
