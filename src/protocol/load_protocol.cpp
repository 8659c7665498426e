#include "protocol/load_protocol.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "protocol/compile.hpp"
#include "protocol/field_reader.hpp"
#include "protocol/json_text.hpp"
#include "protocol/text_file.hpp"

namespace pressrig::protocol {

using nlohmann::json;

namespace {

constexpr std::size_t max_extends_depth = 8;

// A protocol is a few kB of text; the cap keeps a wrong path (a device, a data file) from filling memory.
constexpr std::size_t max_protocol_bytes = std::size_t{16} << 20;

TextFile read_protocol_text(const std::string& path) {
  return read_text_file(path, max_protocol_bytes);
}

bool is_literal_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '+' || c == '-' || c == '.';
}

// nlohmann reports the position of the last character it read; an operator wants the start of the token
// that was wrong ("bad" in `"name" "bad"`, `ten` in `"count": ten`).
std::size_t start_of_bad_token(const std::string& text, std::size_t last_read) {
  if (text.empty()) return 0;
  std::size_t last = std::min(last_read, text.size() - 1);
  if (text[last] == '"' && last > 0) {
    for (std::size_t i = last; i-- > 0;) {
      if (text[i] == '"' && (i == 0 || text[i - 1] != '\\')) return i;
      if (text[i] == '\n') break;
    }
    return last;
  }
  while (last > 0 && is_literal_char(text[last]) && is_literal_char(text[last - 1])) --last;
  return last;
}

// Parses one file; syntax errors and duplicate keys go to `sink` with their line and column.
bool parse_source(SourceFile& file, DiagnosticSink& sink) {
  if (const auto problem = parse_json_text(file.text, file.document)) {
    const bool syntax = problem->kind == JsonTextProblem::Kind::syntax;
    const TextLocation where = location_of_offset(
        file.text, syntax ? start_of_bad_token(file.text, problem->offset) : problem->offset);
    sink.add({file.path, where.line, where.column, "", problem->message});
    return false;
  }
  file.locator = JsonLocator::scan(file.text);
  for (const auto& pointer : file.locator.duplicate_keys()) {
    sink.error(file, pointer, "duplicate key; each key may appear once in an object");
  }
  return true;
}

// Follows `extends` from chain.back(), appending each base file; returns false after reporting a problem.
bool follow_extends(std::vector<SourceFile>& chain, DiagnosticSink& sink) {
  while (true) {
    const SourceFile& current = chain.back();
    if (!current.document.is_object() || !current.document.contains("extends")) return true;
    const json& extends = current.document.at("extends");
    if (!extends.is_string() || extends.get<std::string>().empty()) {
      sink.error(current, "/extends",
                 "expected the path of the protocol file this one extends, got " + quoted(extends));
      return false;
    }
    const auto base_path =
        (std::filesystem::path(current.path).parent_path() / extends.get<std::string>()).lexically_normal();
    for (const SourceFile& earlier : chain) {
      if (std::filesystem::path(earlier.path).lexically_normal() == base_path) {
        sink.error(current, "/extends",
                   std::string("\"")
                       .append(base_path.string())
                       .append("\" is already in the extends chain (a cycle)"));
        return false;
      }
    }
    if (chain.size() > max_extends_depth) {
      sink.error(current, "/extends",
                 "more than " + std::to_string(max_extends_depth) + " levels of extends");
      return false;
    }
    TextFile text = read_protocol_text(base_path.string());
    if (text.problem != TextFileProblem::none) {
      sink.error(current, "/extends",
                 "cannot read \"" + base_path.string() + "\": " + describe(text.problem, max_protocol_bytes));
      return false;
    }
    SourceFile base{base_path.string(), std::move(text.text), {}, {}};
    const bool parsed = parse_source(base, sink);
    chain.push_back(std::move(base));
    if (!parsed) return false;
  }
}

}  // namespace

StagePlan load_protocol_text(const std::string& text, const std::string& path, const LoadOptions& options) {
  DiagnosticSink sink;
  std::vector<SourceFile> chain;
  chain.push_back({path, text, {}, {}});
  if (!parse_source(chain.back(), sink) || !follow_extends(chain, sink)) throw ProtocolError(sink.take());
  try {
    auto plan = compile_protocol(chain, options);
    if (!sink.empty()) throw ProtocolError(sink.take());  // duplicate keys
    return plan;
  } catch (const ProtocolError& compile_problems) {
    auto all = sink.take();
    all.insert(all.end(), compile_problems.diagnostics().begin(), compile_problems.diagnostics().end());
    throw ProtocolError(std::move(all));
  }
}

StagePlan load_protocol(const std::string& path, const LoadOptions& options) {
  TextFile text = read_protocol_text(path);
  if (text.problem != TextFileProblem::none)
    throw ProtocolIoError("cannot read protocol file \"" + path +
                          "\": " + describe(text.problem, max_protocol_bytes));
  return load_protocol_text(text.text, path, options);
}

}  // namespace pressrig::protocol
