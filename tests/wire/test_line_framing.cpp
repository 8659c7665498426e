// Framing: seal/unseal round trips, checksum catches corruption, the splitter survives any byte stream.
#include <gtest/gtest.h>

#include <string>

#include "drivers/wire/line_framing.hpp"

namespace pressrig::wire {
namespace {

TEST(LineFraming, SealedLineUnsealsToItsBody) {
  const std::string line = seal("7 PING");
  ASSERT_EQ(line.back(), '\n');
  std::string_view body;
  EXPECT_EQ(unseal(std::string_view(line).substr(0, line.size() - 1), body), LineStatus::ok);
  EXPECT_EQ(body, "7 PING");
}

TEST(LineFraming, Crc16MatchesTheCcittFalseCheckValue) {
  EXPECT_EQ(crc16("123456789"), 0x29B1);
}

TEST(LineFraming, EveryFlippedCharacterIsCaught) {
  const std::string line = seal("S 12 0.5 0.001 100 0.0001 0.001 position 3");
  const std::string bare = line.substr(0, line.size() - 1);
  for (std::size_t i = 0; i < bare.size(); ++i) {
    std::string corrupted = bare;
    corrupted[i] = corrupted[i] == '7' ? '8' : '7';
    std::string_view body;
    EXPECT_NE(unseal(corrupted, body), LineStatus::ok) << "position " << i;
  }
}

TEST(LineFraming, RejectsNulControlAndEightBitBytes) {
  std::string_view body;
  for (const char bad : {'\0', '\x01', '\t', '\x7F', '\x80', '\xFF'}) {
    std::string line = seal(std::string("1 PI") + bad + "NG");
    line.pop_back();
    EXPECT_EQ(unseal(line, body), LineStatus::bad_character);
  }
}

TEST(LineFraming, RejectsMissingChecksum) {
  std::string_view body;
  EXPECT_EQ(unseal("1 PING", body), LineStatus::missing_checksum);
  EXPECT_EQ(unseal("1 PING*12G4", body), LineStatus::missing_checksum);
  EXPECT_EQ(unseal("", body), LineStatus::missing_checksum);
}

TEST(LineSplitter, ReassemblesLinesCutAnywhere) {
  const std::string stream = seal("1 PING") + seal("2 START") + "3 HB\r\n";
  for (std::size_t cut = 0; cut <= stream.size(); ++cut) {
    LineSplitter splitter;
    splitter.feed(stream.substr(0, cut));
    splitter.feed(stream.substr(cut));
    std::string line;
    bool overflowed = true;
    std::vector<std::string> lines;
    while (splitter.next(line, overflowed)) {
      EXPECT_FALSE(overflowed);
      lines.push_back(line);
    }
    ASSERT_EQ(lines.size(), 3u) << "cut at " << cut;
    EXPECT_EQ(lines[2], "3 HB");
  }
}

// Reported as soon as it is too long, not when its LF comes: a peer streaming bytes with no LF at all read
// as a silent link until the stall timeout.
TEST(LineSplitter, OverlongLineIsReportedOnceAtOnceAndMemoryStaysBounded) {
  LineSplitter splitter;
  const std::string chunk(4096, 'x');
  std::string line = "left over";
  bool overflowed = false;
  splitter.feed(chunk);
  ASSERT_TRUE(splitter.next(line, overflowed));
  EXPECT_TRUE(overflowed);
  EXPECT_TRUE(line.empty());
  for (int i = 0; i < 1000; ++i) {  // 4 MB more without a LF
    EXPECT_FALSE(splitter.next(line, overflowed));
    splitter.feed(chunk);
    EXPECT_LE(splitter.buffered(), 2 * max_line_length + chunk.size());
  }
  EXPECT_FALSE(splitter.next(line, overflowed));
  splitter.feed(std::string("tail\n") + seal("1 PING"));
  ASSERT_TRUE(splitter.next(line, overflowed));  // the tail is skipped, not reported again
  EXPECT_FALSE(overflowed);
  std::string_view body;
  EXPECT_EQ(unseal(line, body), LineStatus::ok);
  EXPECT_EQ(body, "1 PING");
}

TEST(LineSplitter, LineOfExactlyTheMaximumIsAccepted) {
  LineSplitter splitter;
  splitter.feed(std::string(max_line_length, 'a') + "\n" + std::string(max_line_length + 1, 'b') + "\n");
  std::string line;
  bool overflowed = true;
  ASSERT_TRUE(splitter.next(line, overflowed));
  EXPECT_FALSE(overflowed);
  EXPECT_EQ(line.size(), max_line_length);
  ASSERT_TRUE(splitter.next(line, overflowed));
  EXPECT_TRUE(overflowed);
}

}  // namespace
}  // namespace pressrig::wire
