// Reading typed fields of one JSON object of a protocol file, with parameter substitution, reporting every
// problem to a DiagnosticSink at the field's JSON pointer and file position.
//
// Internal to the compiler; short-lived objects used on the loading thread.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <map>
#include <set>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/compile.hpp"
#include "protocol/diagnostic.hpp"
#include "protocol/json_text.hpp"  // quoted()
#include "units/units.hpp"

namespace pressrig::protocol {

class DiagnosticSink {
 public:
  void error(const SourceFile& file, const std::string& pointer, std::string message);
  void error_without_place(std::string file, std::string message);
  void add(Diagnostic diagnostic) { diagnostics_.push_back(std::move(diagnostic)); }
  bool empty() const { return diagnostics_.empty(); }
  std::size_t count() const { return diagnostics_.size(); }
  std::vector<Diagnostic> take() { return std::move(diagnostics_); }
  // Drops every diagnostic from `since` on that says what one from `from` to `since` says at the same place:
  // a sweep's stages are compiled once per value, and a mistake that is not the value's would repeat.
  void drop_repeats(std::size_t from, std::size_t since);

 private:
  std::vector<Diagnostic> diagnostics_;
};

// A named value a protocol can reference as "$name": a parameter or a sweep variable.
struct Binding {
  nlohmann::json value;  // a string (usually a quantity) or a number
  std::string origin;    // for messages: "parameter confining", "--set confining", "sweep ladder"
  bool of_a_sweep = false;  // a sweep's variable, not a parameter
  bool from_command_line = false;  // a --set value: text by nature
};
using Scope = std::map<std::string, Binding>;

// Adds to `names` every name a "$name" in `value`'s strings refers to, at any depth, except in the members
// that are never substituted (`comment`, `description`): a misspelt parameter mentioned in a comment is
// still not used.
void collect_references(const nlohmann::json& value, std::set<std::string>& names);
bool is_free_text(const std::string& key);  // `comment` or `description`

// What a quantity field means to the operator: "a stress", shown with its SI unit in messages.
struct Expectation {
  units::Dimension dimension;
  std::string noun;
};

class FieldReader {
 public:
  FieldReader(const SourceFile& file, std::string pointer, const nlohmann::json& object, const Scope& scope,
              DiagnosticSink& sink);

  // Reports every member not in `allowed`; returns false when the value is not an object at all.
  bool check_object(std::initializer_list<std::string_view> allowed);
  bool has(const std::string& key) const;
  bool is_object() const { return object_.is_object(); }
  const nlohmann::json& value() const { return object_; }
  const std::string& pointer() const { return pointer_; }
  const SourceFile& file() const { return file_; }
  const Scope& scope() const { return scope_; }
  DiagnosticSink& sink() const { return sink_; }
  std::string pointer_of(const std::string& key) const;
  const nlohmann::json* raw(const std::string& key) const;

  void error(const std::string& key, std::string message);
  void require(const std::string& key);

  std::optional<std::string> text(const std::string& key);  // a string after substitution
  std::optional<double> quantity(const std::string& key, const Expectation& expected);
  std::optional<std::uint64_t> count(const std::string& key);  // a positive integer
  std::optional<bool> flag(const std::string& key);

  // For a message about `key`'s value once it has been read without error: " (from $name = ..., origin)" when
  // the value came through a parameter or a sweep variable, else "".
  std::string origin(const std::string& key);

  // Substitutes "$name" references in a string value (whole-string references keep the bound value's type).
  // Reports unknown names at `pointer` and returns nullopt. `note` gets " (from $name = ...)" for messages.
  std::optional<nlohmann::json> substitute(const nlohmann::json& value, const std::string& pointer,
                                           std::string& note);

 private:
  const SourceFile& file_;
  std::string pointer_;
  const nlohmann::json& object_;
  const Scope& scope_;
  DiagnosticSink& sink_;
};

}  // namespace pressrig::protocol
