#include <gtest/gtest.h>
#include <sys/resource.h>

#include <string>

#include "protocol/json_locator.hpp"

namespace {

using pressrig::protocol::JsonLocator;
using pressrig::protocol::location_of_offset;
using pressrig::protocol::pointer_token;

constexpr const char* text =
    "{\n"
    "  \"a\": 1,\n"
    "  \"list\": [10, {\"x/y\": \"v\", \"t~\": true}],\n"
    "  \"nested\": {\n"
    "    \"deep\": [\n"
    "      null\n"
    "    ]\n"
    "  },\n"
    "  \"esc\\\"aped\": \"\\u00e9\\\"\", \"after\": -2.5e3\n"
    "}\n";

TEST(JsonLocator, FindsEveryValue) {
  const auto locator = JsonLocator::scan(text);
  EXPECT_EQ(locator.find("").line, 1);
  EXPECT_EQ(locator.find("").column, 1);
  EXPECT_EQ(locator.find("/a").line, 2);
  EXPECT_EQ(locator.find("/a").column, 8);
  EXPECT_EQ(locator.find("/list").column, 11);
  EXPECT_EQ(locator.find("/list/0").column, 12);
  EXPECT_EQ(locator.find("/list/1").column, 16);
  EXPECT_EQ(locator.find("/list/1/x~1y").column, 24);
  EXPECT_EQ(locator.find("/list/1/t~0").column, 35);
  EXPECT_EQ(locator.find("/nested/deep/0").line, 6);
  EXPECT_EQ(locator.find("/nested/deep/0").column, 7);
  EXPECT_EQ(locator.find("/esc\"aped").line, 9);
  EXPECT_EQ(locator.find("/esc\"aped").column, 16);
  EXPECT_EQ(locator.find("/after").column, 37);
}

TEST(JsonLocator, FallsBackToNearestAncestor) {
  const auto locator = JsonLocator::scan(text);
  EXPECT_EQ(locator.find("/nested/missing/7").line, 4);
  EXPECT_EQ(locator.find("/nested/missing/7").column, 13);
}

TEST(JsonLocator, CountsCharactersNotBytes) {
  const auto locator = JsonLocator::scan("{\"\xC2\xB5\": \"\xC2\xB5m\", \"b\": 2}");
  EXPECT_EQ(locator.find("/b").column, 18);
}

TEST(JsonLocator, AByteOrderMarkTakesNoColumn) {
  const std::string with_mark = std::string("\xEF\xBB\xBF") + text;
  const auto locator = JsonLocator::scan(with_mark);
  EXPECT_EQ(locator.find("/a").line, 2);
  EXPECT_EQ(locator.find("/a").column, 8);
  EXPECT_EQ(locator.find("/nested/deep/0").line, 6);
  EXPECT_EQ(location_of_offset(with_mark, 4).column, 2);  // the '\n' after the opening brace
  EXPECT_EQ(location_of_offset(with_mark, 3).column, 1);
}

TEST(JsonLocator, ReportsDuplicateKeys) {
  const auto locator = JsonLocator::scan("{\"a\": 1, \"b\": {\"c\": 1, \"c\": 2}, \"a\": 3}");
  ASSERT_EQ(locator.duplicate_keys().size(), 2u);
  EXPECT_EQ(locator.duplicate_keys()[0], "/b/c");
  EXPECT_EQ(locator.duplicate_keys()[1], "/a");
}

// Every non-ASCII \u escape had become '?': "\u00e9" and "\u00e8" were one key twice (a duplicate), and the
// pointer the compiler builds from the parsed key ("/\u00e9" as UTF-8) was not found.
TEST(JsonLocator, DecodesUnicodeEscapesInKeysAsTheParserDoes) {
  const auto locator = JsonLocator::scan(
      R"({"\u00e9": 1, "\u00e8": 2, "\ud83d\udd29": 3, "\u20AC\u0041": 4, "\u00e9x": {"\u00E9": 5}})");
  EXPECT_TRUE(locator.duplicate_keys().empty());
  EXPECT_EQ(locator.find("/\xC3\xA9").column, 12);
  EXPECT_EQ(locator.find("/\xC3\xA8").column, 25);
  EXPECT_EQ(locator.find("/\xF0\x9F\x94\xA9").column, 44);  // a surrogate pair: one character, U+1F529
  EXPECT_EQ(locator
                .find("/\xE2\x82\xAC"
                      "A")
                .column,
            63);
  EXPECT_EQ(locator.find("/\xC3\xA9x/\xC3\xA9").column, 88);
  const auto twice = JsonLocator::scan(R"({"\u00e9": 1, "\u00E9": 2, "\ud83d\udd29": 3, "\uD83D\uDD29": 4})");
  ASSERT_EQ(twice.duplicate_keys().size(), 2u);
  EXPECT_EQ(twice.duplicate_keys()[0], "/\xC3\xA9");
  EXPECT_EQ(twice.duplicate_keys()[1], "/\xF0\x9F\x94\xA9");
}

// Every value's location was kept under its whole pointer string: a 15.8 MB comment of 7.9 million zeros in
// 60 nested arrays took 1.94 GB. Locations are a tree now, a few bytes a value.
TEST(JsonLocator, KeepsLocationsCompactlyAndFindsThemInLargeContainers) {
  std::string text = "{\"comment\": " + std::string(60, '[');
  for (int i = 0; i < 2'000'000; ++i) text += i ? ",0" : "0";
  text += std::string(60, ']') + ", \"keys\": {";
  for (int i = 0; i < 1000; ++i)
    text += (i ? ", \"k" : "\"k") + std::to_string(i) + "\": " + std::to_string(i);
  text += ", \"k7\": \"again\"}}";
  rusage before{};
  getrusage(RUSAGE_SELF, &before);
  const auto locator = JsonLocator::scan(text);
  rusage after{};
  getrusage(RUSAGE_SELF, &after);
  EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 120 * 1024) << "kB more at the peak";  // 500 MB as strings

  std::string deep = "/comment";
  for (int i = 0; i < 59; ++i) deep += "/0";
  EXPECT_EQ(locator.find(deep + "/1999999").column, 13 + 60 + 2 * 1999999);  // of the innermost array
  EXPECT_EQ(locator.find(deep + "/2000000").column, 13 + 59);  // no such element: its array
  EXPECT_EQ(locator.find(deep + "/x").column, 13 + 59);
  const std::size_t k500 = text.find("\"k500\": ") + 8;
  EXPECT_EQ(locator.find("/keys/k500").column, static_cast<int>(k500) + 1);
  EXPECT_EQ(locator.find("/keys/k7").column, static_cast<int>(text.find("\"again\"")) + 1);  // the last kept
  ASSERT_EQ(locator.duplicate_keys().size(), 1u);
  EXPECT_EQ(locator.duplicate_keys()[0], "/keys/k7");
  EXPECT_EQ(locator.find("/keys/nothing").column, static_cast<int>(text.find("{\"k0")) + 1);
}

TEST(JsonLocator, SurvivesTruncatedText) {
  const auto locator = JsonLocator::scan("{\"a\": [1, 2");
  EXPECT_EQ(locator.find("/a/1").column, 11);
}

TEST(LocationOfOffset, CountsLinesAndColumns) {
  EXPECT_EQ(location_of_offset("ab\ncd", 4).line, 2);
  EXPECT_EQ(location_of_offset("ab\ncd", 4).column, 2);
}

TEST(PointerToken, EscapesTildeAndSlash) { EXPECT_EQ(pointer_token("a/b~c"), "a~1b~0c"); }

}  // namespace
