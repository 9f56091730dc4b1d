#include "core/io/line_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sstream>

#include "tests/support/status_matchers.h"

namespace vantage::io {
namespace {

std::vector<std::string> ReadAll(const std::string& text, size_t limit) {
  std::istringstream in(text);
  LineReader r(in, limit);
  std::vector<std::string> out;
  std::string_view line;
  while (true) {
    auto more = r.Next(&line);
    EXPECT_OK(more);
    if (!more.ok() || !*more) break;
    out.emplace_back(line);
  }
  return out;
}

TEST(LineReader, SplitsOnLfAndCrLfAndKeepsLastLineWithoutTerminator) {
  EXPECT_THAT(ReadAll("a\r\nb\n\nc", 10),
              ::testing::ElementsAre("a", "b", "", "c"));
}

TEST(LineReader, HandlesLinesAcrossBufferBoundaries) {
  std::string big(100000, 'x');
  auto lines = ReadAll(big + "\n" + big + "y\n", 200000);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[1].size(), 100001u);
}

TEST(LineReader, ReportsLineNumbersAndOffsets) {
  std::istringstream in("ab\ncd\n");
  LineReader r(in, 10);
  std::string_view line;
  ASSERT_TRUE(*r.Next(&line));
  ASSERT_TRUE(*r.Next(&line));
  EXPECT_EQ(r.line_number(), 2);
  EXPECT_EQ(r.line_offset(), 3);
}

TEST(LineReader, RejectsOverlongLine) {
  std::istringstream in("short\n" + std::string(300, 'z') + "\n");
  LineReader r(in, 100);
  std::string_view line;
  ASSERT_TRUE(*r.Next(&line));
  EXPECT_THAT(r.Next(&line),
              ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                           ::testing::HasSubstr("line 2")));
}

}  // namespace
}  // namespace vantage::io
