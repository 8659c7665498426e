// What the fuzz targets share: a check that ends the process where a fuzzer (or the corpus replay under
// ctest) sees it, and edits of a shipped JSON file's values. Each target's LLVMFuzzerTestOneInput is called
// on one thread, once per input.
#pragma once

#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace pressrig::fuzz {

// An invariant of the code under test failed for this input: say which, and abort so that libFuzzer saves
// the input and the replay fails.
inline void require(bool holds, const char* invariant) {
  if (!holds) {
    std::fprintf(stderr, "fuzz invariant broken: %s\n", invariant);
    std::abort();
  }
}

inline nlohmann::json json_file(const std::string& path) {
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return nlohmann::json::parse(text);
}

// Edits a JSON document by lines "N=TEXT": the N-th of its values (strings and numbers, in document order,
// N modulo their count) becomes TEXT, as JSON when TEXT is a JSON value and as a string otherwise. Lines
// without '=' are skipped, and so is an edit inside a value an earlier line replaced. So a fuzzer reaches
// past a file's syntax to the strange values it can hold.
inline std::string edited_json(nlohmann::json document, std::string_view edits) {
  std::vector<nlohmann::json::json_pointer> keys;
  const nlohmann::json flat = document.flatten();
  for (const auto& [key, value] : flat.items())
    if (value.is_string() || value.is_number()) keys.emplace_back(key);
  std::size_t begin = 0;
  while (begin < edits.size() && !keys.empty()) {
    std::size_t end = edits.find('\n', begin);
    if (end == std::string_view::npos) end = edits.size();
    const std::string_view line = edits.substr(begin, end - begin);
    begin = end + 1;
    const std::size_t equals = line.find('=');
    if (equals == std::string_view::npos) continue;
    std::size_t index = 0;
    for (const char digit : line.substr(0, equals))
      if (digit >= '0' && digit <= '9')
        index = (index * 10 + static_cast<std::size_t>(digit - '0')) % 1000003;
    const std::string value_text(line.substr(equals + 1));
    nlohmann::json value = nlohmann::json::parse(value_text, nullptr, false);
    if (value.is_discarded()) value = value_text;
    try {
      document[keys[index % keys.size()]] = value;
    } catch (const nlohmann::json::exception&) {
      // the place is inside a value an earlier edit replaced
    }
  }
  // Bytes that are not UTF-8 reach the loaders through the targets' raw inputs; here they become U+FFFD.
  return document.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace pressrig::fuzz
