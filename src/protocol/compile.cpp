#include "protocol/compile.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "protocol/display.hpp"
#include "protocol/field_reader.hpp"
#include "protocol/sha256.hpp"
#include "protocol/stage_compiler.hpp"

namespace pressrig::protocol {

using nlohmann::json;
namespace dims = units::dims;

namespace {

constexpr const char* format_version = "pressrig-protocol/1";
constexpr std::size_t max_stages = 100000;  // guards against a sweep typo expanding without bound
constexpr std::size_t max_stage_name_bytes = 128;

// A top-level member after the extends chain is merged, with the file it came from.
struct Member {
  const SourceFile* file = nullptr;
  const json* value = nullptr;
};

class Compiler {
 public:
  Compiler(const std::vector<SourceFile>& chain, const LoadOptions& options) : chain_(chain), options_(options) {}

  StagePlan run() {
    for (const SourceFile& file : chain_) check_file_header(file);
    merge_members();
    bind_parameters();
    check_parameters_are_used();
    read_name();
    read_sample();
    read_limits();
    read_default_acquisition();
    read_stages();
    if (!sink_.empty()) throw ProtocolError(sink_.take());

    const SourceFile& top = chain_.front();
    plan_.source_path = top.path;
    plan_.source_text = top.text;
    plan_.source_sha256 = sha256_hex(top.text);
    for (std::size_t i = 1; i < chain_.size(); ++i)
      plan_.base_sources.push_back({chain_[i].path, chain_[i].text, sha256_hex(chain_[i].text)});
    plan_.parameter_overrides = options_.parameters;
    plan_.peak_load = peak_load_;
    plan_.estimated_duration = 0.0;
    for (const auto& stage : plan_.stages) {
      if (std::isfinite(stage.estimated_duration)) plan_.estimated_duration += stage.estimated_duration;
    }
    return plan_;
  }

 private:
  void check_file_header(const SourceFile& file) {
    FieldReader reader(file, "", file.document, no_scope_, sink_);
    if (!reader.check_object({"format", "name", "description", "extends", "parameters", "sample", "limits",
                              "acquisition", "stages", "comment"})) {
      return;
    }
    const json* format = reader.raw("format");
    if (!format) {
      reader.error("", std::string("missing required key \"format\" (expected \"") + format_version + "\")");
    } else if (!format->is_string() || format->get<std::string>() != format_version) {
      reader.error("format", "unsupported format " + quoted(*format) + "; this pressrig reads \"" +
                                 format_version + "\"");
    }
  }

  // A later file in the chain is a base; the named file's members override its bases', except `parameters`,
  // which merge by name.
  void merge_members() {
    for (auto file = chain_.rbegin(); file != chain_.rend(); ++file) {
      if (!file->document.is_object()) continue;
      for (const auto& [key, value] : file->document.items()) {
        if (key == "parameters" || key == "extends" || key == "format") continue;
        members_[key] = {&*file, &value};
      }
    }
  }

  const Member* member(const std::string& key) const {
    const auto found = members_.find(key);
    return found == members_.end() ? nullptr : &found->second;
  }

  void bind_parameters() {
    for (auto file = chain_.rbegin(); file != chain_.rend(); ++file) {
      if (!file->document.is_object() || !file->document.contains("parameters")) continue;
      const json& parameters = file->document.at("parameters");
      if (!parameters.is_object()) {
        sink_.error(*file, "/parameters", "expected an object of name: value, got " + quoted(parameters));
        continue;
      }
      for (const auto& [name, value] : parameters.items()) {
        const std::string pointer = "/parameters/" + pointer_token(name);
        if (!valid_identifier(name)) {
          sink_.error(*file, pointer,
                      "parameter name " + quoted_text(name) + " must be letters, digits and _");
        } else if (!value.is_string() && !value.is_number()) {
          sink_.error(*file, pointer, "expected a quantity string or a number, got " + quoted(value));
        } else if (value.is_string() && value.get<std::string>().find('$') != std::string::npos) {
          sink_.error(*file, pointer, "a parameter's value cannot reference another parameter");
        } else {
          scope_[name] = {value, "parameter of " + file->path};
        }
      }
    }
    for (const auto& [name, text] : options_.parameters) {
      if (!scope_.contains(name)) {
        std::string known;
        for (const auto& [declared, binding] : scope_) known += (known.empty() ? "" : ", ") + declared;
        sink_.error_without_place("--set " + name, "no such parameter in " + chain_.front().path + " (known: " +
                                                       (known.empty() ? "none" : known) + ")");
        continue;
      }
      scope_[name] = {json(text), "set on the command line", false, true};
    }
  }

  // A parameter nothing refers to is most likely misspelt, and in a file that extends another it leaves the
  // base's value in force without a word. Only the file loaded is judged, and only for the parameters no base
  // declares: an extending file may replace the members that used a base's, which it cannot edit.
  void check_parameters_are_used() {
    const SourceFile& loaded = chain_.front();
    if (!loaded.document.is_object() || !loaded.document.contains("parameters")) return;
    const json& parameters = loaded.document.at("parameters");
    if (!parameters.is_object()) return;
    std::set<std::string> referenced, declared_by_bases;
    for (const auto& [key, member] : members_)
      if (!is_free_text(key)) collect_references(*member.value, referenced);
    for (std::size_t i = 1; i < chain_.size(); ++i)
      if (chain_[i].document.is_object() && chain_[i].document.contains("parameters") &&
          chain_[i].document.at("parameters").is_object())
        for (const auto& [name, value] : chain_[i].document.at("parameters").items())
          declared_by_bases.insert(name);
    for (const auto& [name, value] : parameters.items()) {
      if (referenced.contains(name) || declared_by_bases.contains(name) || !scope_.contains(name)) continue;
      std::string in_use;
      for (const auto& [declared, binding] : scope_)
        if (referenced.contains(declared)) in_use += (in_use.empty() ? "$" : ", $") + declared;
      sink_.error(loaded, "/parameters/" + pointer_token(name),
                  "parameter \"" + name + "\" is not used: nothing in the protocol refers to $" + name +
                      " (the parameters in use: " + (in_use.empty() ? "none" : in_use) + ")");
    }
  }

  static bool valid_identifier(const std::string& name) {
    if (name.empty() || std::isdigit(static_cast<unsigned char>(name.front()))) return false;
    for (const char c : name) {
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
    }
    return true;
  }

  void read_name() {
    const Member* name = member("name");
    if (!name) {
      sink_.error(chain_.front(), "", "missing required key \"name\"");
    } else if (!name->value->is_string() ||
               name->value->get<std::string>().find_first_not_of(" \t") == std::string::npos) {
      sink_.error(*name->file, "/name", "expected a non-blank string, got " + quoted(*name->value));
    } else if (const std::string bad = control_character_problem(name->value->get<std::string>());
               !bad.empty()) {
      sink_.error(*name->file, "/name", bad);
    } else {
      plan_.name = name->value->get<std::string>();
    }
    if (const Member* description = member("description")) {
      if (!description->value->is_string()) {
        sink_.error(*description->file, "/description", "expected a string, got " + quoted(*description->value));
      } else if (const std::string bad =
                     control_character_problem(description->value->get<std::string>(), true);
                 !bad.empty()) {
        sink_.error(*description->file, "/description", bad);
      } else {
        plan_.description = description->value->get<std::string>();
      }
    }
  }

  std::optional<double> positive(FieldReader& reader, const std::string& key, const Expectation& expected,
                                 bool required) {
    if (required) reader.require(key);
    const auto value = reader.quantity(key, expected);
    if (value && *value <= 0.0) {
      reader.error(key,
                   expected.noun + " must be positive, got " + quoted(*reader.raw(key)) + reader.origin(key));
      return std::nullopt;
    }
    return value;
  }

  void read_sample() {
    const Member* sample = member("sample");
    if (!sample) {
      sink_.error(chain_.front(), "", "missing required key \"sample\"");
      return;
    }
    FieldReader reader(*sample->file, "/sample", *sample->value, scope_, sink_);
    if (!reader.check_object({"cup_diameter", "height", "grain_diameter", "mass", "material", "comment"})) return;
    Sample& out = plan_.sample;
    out.cup_diameter = positive(reader, "cup_diameter", {dims::length, "the cup diameter"}, true).value_or(0.0);
    // Every stress becomes a load through the area: a diameter whose area is no finite number (1e200 m) would
    // turn up later as "target ? MPa (inf kN)" at some stage, and one whose area is 0 in a double (1e-170 m)
    // left every stage unchecked in a "valid" plan.
    if (out.cup_diameter > 0.0 && !std::isfinite(out.area())) {
      reader.error("cup_diameter", "the cup's area (pi d^2 / 4) is not a finite number");
      out.cup_diameter = 0.0;
    } else if (out.cup_diameter > 0.0 && out.area() <= 0.0) {
      reader.error("cup_diameter", "the cup's area (pi d^2 / 4) of " + quoted(*reader.raw("cup_diameter")) +
                                       reader.origin("cup_diameter") +
                                       " is too small for a double (0 m^2); it must be positive");
      out.cup_diameter = 0.0;
    }
    out.height = positive(reader, "height", {dims::length, "the fill height"}, true).value_or(0.0);
    out.grain_diameter = positive(reader, "grain_diameter", {dims::length, "the grain diameter"}, false).value_or(0.0);
    out.mass = positive(reader, "mass", {dims::mass, "the sample mass"}, false).value_or(0.0);
    if (const json* material = reader.raw("material")) {
      FieldReader nested(*sample->file, "/sample/material", *material, scope_, sink_);
      if (nested.check_object({"name", "density", "comment"})) {
        out.material = nested.text("name").value_or("");
        out.density = positive(nested, "density", {dims::density, "the material density"}, false).value_or(0.0);
      }
    }
    if (out.mass > 0.0 && out.density > 0.0 && out.cup_diameter > 0.0 && out.height > 0.0) {
      const double phi = out.volume_fraction(out.height);
      if (phi >= 1.0) {
        reader.error("mass", "the volume fraction at the fill height would be " + show_number(phi) +
                                 " (mass / (density * area * height)); it must be below 1");
      }
    }
  }

  void read_limits() {
    const Member* limits = member("limits");
    if (!limits) {
      sink_.error(chain_.front(), "", "missing required key \"limits\"");
      return;
    }
    FieldReader reader(*limits->file, "/limits", *limits->value, scope_, sink_);
    if (!reader.check_object({"max_load", "max_stress", "max_stroke", "max_rate", "max_speed", "comment"}))
      return;
    const auto max_load = positive(reader, "max_load", {dims::force, "the maximum load"}, false);
    const auto max_stress = positive(reader, "max_stress", {dims::stress, "the maximum stress"}, false);
    if (!reader.has("max_load") && !reader.has("max_stress")) {
      reader.error("", "give \"max_load\" or \"max_stress\" (or both: the tighter applies)");
    }
    double load = std::numeric_limits<double>::infinity();
    if (max_load) load = *max_load;
    if (max_stress && plan_.sample.area() > 0.0) {
      const double stress_load = *max_stress * plan_.sample.area();
      if (stress_load <= 0.0)  // (5e-324 Pa): a limit of 0 N would leave no stage that the limits allow
        reader.error("max_stress", "the maximum stress " + quoted(*reader.raw("max_stress")) +
                                       reader.origin("max_stress") +
                                       " times the sample area is 0 N in a double");
      else
        load = std::min(load, stress_load);
    }
    plan_.limits.max_load = std::isfinite(load) ? load : 0.0;
    plan_.limits.max_stroke = positive(reader, "max_stroke", {dims::length, "the maximum stroke"}, true).value_or(0.0);
    plan_.limits.max_rate = positive(reader, "max_rate", {dims::velocity, "the maximum crosshead speed"}, true)
                                .value_or(0.0);
    plan_.limits.max_speed =
        positive(reader, "max_speed", {dims::velocity, "the crosshead speed the run trips above"}, false)
            .value_or(0.0);
    if (plan_.limits.max_speed > 0.0 && plan_.limits.max_speed < plan_.limits.max_rate)
      reader.error("max_speed", "below max_rate (" + show_speed(plan_.limits.max_rate) +
                                    "): a stage at its largest allowed rate would trip it");
  }

  void read_default_acquisition() {
    const Member* acquisition = member("acquisition");
    if (!acquisition) return;
    FieldReader reader(*acquisition->file, "/acquisition", *acquisition->value, scope_, sink_);
    default_acquisition_ = read_acquisition(reader, Acquisition{}).value_or(Acquisition{});
  }

  void read_stages() {
    const Member* stages = member("stages");
    if (!stages) {
      sink_.error(chain_.front(), "", "missing required key \"stages\"");
      return;
    }
    if (!limits_usable()) {
      // Every stage check needs the sample and the limits. A plan whose stages went unchecked must not pass
      // for valid: had the sample or the limits been refused without a word, this says so.
      if (sink_.empty())
        sink_.error(*stages->file, "/stages",
                    "the stages cannot be checked: the sample's area and height and the limits max_load, "
                    "max_stroke and max_rate must all be positive");
      return;
    }
    read_stage_list(*stages->file, "/stages", *stages->value, scope_, "");
    if (plan_.stages.empty() && sink_.empty()) sink_.error(*stages->file, "/stages", "the protocol has no stages");
  }

  bool limits_usable() const {
    return plan_.sample.area() > 0.0 && plan_.sample.height > 0.0 && plan_.limits.max_load > 0.0 &&
           plan_.limits.max_stroke > 0.0 && plan_.limits.max_rate > 0.0;
  }

  void read_stage_list(const SourceFile& file, const std::string& pointer, const json& list, const Scope& scope,
                       const std::string& prefix) {
    if (!list.is_array()) {
      sink_.error(file, pointer, "expected an array of stages, got " + quoted(list));
      return;
    }
    if (list.empty()) sink_.error(file, pointer, "expected at least one stage");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string item_pointer = pointer + "/" + std::to_string(i);
      const json& item = list[i];
      if (item.is_object() && item.contains("sweep")) {
        read_sweep(file, item_pointer, item, scope, prefix);
        continue;
      }
      if (plan_.stages.size() >= max_stages) {
        sink_.error(file, item_pointer, "the plan has more than " + std::to_string(max_stages) + " stages");
        return;
      }
      FieldReader reader(file, item_pointer, item, scope, sink_);
      StageContext context{plan_.sample, plan_.limits, default_acquisition_};
      const auto index = static_cast<std::uint32_t>(plan_.stages.size());
      if (auto stage = compile_stage(reader, prefix, index, context, state_, peak_load_)) {
        const std::string name_pointer = item_pointer + (item.contains("name") ? "/name" : "");
        if (stage->name.size() > max_stage_name_bytes) {
          // The run file keeps a name in 255 bytes and an event ("NAME ended: why") in 255: two long names
          // that differ only at their ends were one name in /plan, and the events lost their reasons.
          std::size_t shown = 40;  // at a character's start
          while (shown > 0 && (static_cast<unsigned char>(stage->name[shown]) & 0xC0) == 0x80) --shown;
          sink_.error(file, name_pointer,
                      "the stage name \"" + stage->name.substr(0, shown) + "...\" is " +
                          std::to_string(stage->name.size()) +
                          " bytes long, sweep prefixes included; at most " +
                          std::to_string(max_stage_name_bytes) + " are kept whole in the run file");
        } else if (!stage_names_.insert(stage->name).second) {
          sink_.error(file, name_pointer,
                      "duplicate stage name \"" + stage->name + "\"; give each stage its own \"name\"");
        }
        plan_.stages.push_back(std::move(*stage));
      }
    }
  }

  // {"sweep": "ladder", "for": "mean", "values": [...], "stages": [...]}: the stages once per value, with
  // $mean bound to it and names prefixed "ladder[i]/".
  void read_sweep(const SourceFile& file, const std::string& pointer, const json& block, const Scope& scope,
                  const std::string& prefix) {
    FieldReader reader(file, pointer, block, scope, sink_);
    reader.check_object({"sweep", "for", "values", "stages", "comment"});
    const std::size_t errors_before = sink_.count();
    const auto name = reader.text("sweep");
    reader.require("for");
    reader.require("values");
    reader.require("stages");
    const json* variable = reader.raw("for");
    if (variable && (!variable->is_string() || !valid_identifier(variable->get<std::string>()))) {
      reader.error("for", "expected the name the values are bound to (letters, digits, _), got " + quoted(*variable));
    } else if (variable && scope.contains(variable->get<std::string>())) {
      reader.error("for", "sweep variable \"" + variable->get<std::string>() + "\" would hide the " +
                              (scope.at(variable->get<std::string>()).of_a_sweep
                                   ? "variable of the same name of an enclosing sweep"
                                   : "parameter of the same name") +
                              "; choose another name");
    }
    const json* values = reader.raw("values");
    if (values && (!values->is_array() || values->empty())) {
      reader.error("values", "expected a non-empty array of values, got " + quoted(*values));
    }
    if (name && name->empty()) reader.error("sweep", "the sweep needs a name");
    if (sink_.count() != errors_before || !name || !variable || !values) return;

    const std::size_t sweep_errors = sink_.count();
    for (std::size_t i = 0; i < values->size(); ++i) {
      const std::string value_pointer = reader.pointer_of("values") + "/" + std::to_string(i);
      std::string note;
      const auto value = reader.substitute((*values)[i], value_pointer, note);
      if (!value) continue;
      if (!value->is_string() && !value->is_number()) {
        sink_.error(file, value_pointer, "expected a quantity string or a number, got " + quoted(*value));
        continue;
      }
      Scope inner = scope;
      inner[variable->get<std::string>()] = {*value, "value " + std::to_string(i) + " of sweep " + *name,
                                             true};
      // Every value is compiled, so that each bad one is reported (the first had ended the sweep); what
      // does not depend on the value is said once.
      const std::size_t before = sink_.count();
      read_stage_list(file, reader.pointer_of("stages"), *reader.raw("stages"), inner,
                      prefix + *name + "[" + std::to_string(i) + "]/");
      sink_.drop_repeats(sweep_errors, before);
    }
  }

  const std::vector<SourceFile>& chain_;
  const LoadOptions& options_;
  DiagnosticSink sink_;
  std::map<std::string, Member> members_;
  Scope scope_;
  const Scope no_scope_;
  StagePlan plan_;
  Acquisition default_acquisition_;
  // The sample starts unloaded, at zero strain and so at position 0, the zero the stroke limits and the
  // engine's supervision measure from (a position ramp at -60 mm/min for 20 s under a 10 mm stroke went
  // unchecked until the supervisor tripped it 10 s in).
  FrameState state_{0.0, 0.0, 0.0};
  double peak_load_ = 0.0;
  std::set<std::string> stage_names_;
};

}  // namespace

StagePlan compile_protocol(const std::vector<SourceFile>& chain, const LoadOptions& options) {
  return Compiler(chain, options).run();
}

}  // namespace pressrig::protocol
