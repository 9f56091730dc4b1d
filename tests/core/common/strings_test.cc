#include "core/common/strings.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace vantage {
namespace {

TEST(StrCat, ConcatenatesMixedArguments) {
  std::string_view sv = "view";
  EXPECT_EQ(StrCat("a", 1, std::string("b"), sv, 2.5), "a1bview2.5");
  EXPECT_EQ(StrCat(absl::InvalidArgumentError("x").message()), "x");
}

TEST(Split, KeepsEmptyFields) {
  EXPECT_THAT(Split("a,,b", ','), ::testing::ElementsAre("a", "", "b"));
  EXPECT_THAT(Split("", ','), ::testing::ElementsAre(""));
}

TEST(Case, LowerUpperAndComparisons) {
  EXPECT_EQ(ToLower("EpSg"), "epsg");
  EXPECT_EQ(ToUpper("epsg:1"), "EPSG:1");
  EXPECT_TRUE(EqualsIgnoreCase("LOCAL", "local"));
  EXPECT_FALSE(EqualsIgnoreCase("LOCAL", "locale"));
  EXPECT_TRUE(StartsWithIgnoreCase("epsg:28992", "EPSG:"));
  EXPECT_EQ(StripWhitespace("  a b \t\r\n"), "a b");
}

TEST(ParseNumbers, AcceptOnlyWholeFiniteValues) {
  EXPECT_EQ(ParseInt(" 42 "), 42);
  EXPECT_EQ(ParseInt("+7"), 7);
  EXPECT_FALSE(ParseInt("4x").has_value());
  EXPECT_FALSE(ParseInt("").has_value());
  EXPECT_DOUBLE_EQ(*ParseFiniteDouble("-1.5e3"), -1500.0);
  EXPECT_FALSE(ParseFiniteDouble("nan").has_value());
  EXPECT_FALSE(ParseFiniteDouble("-inf").has_value());
  EXPECT_FALSE(ParseFiniteDouble("1.0.0").has_value());
}

}  // namespace
}  // namespace vantage

namespace vantage {
namespace {

TEST(SplitWhitespace, SplitsOnRunsOfSpacesAndTabs) {
  EXPECT_THAT(SplitWhitespace("  v 1.5\t\t2  3 "),
              ::testing::ElementsAre("v", "1.5", "2", "3"));
  EXPECT_TRUE(SplitWhitespace(" \t ").empty());
  EXPECT_TRUE(SplitWhitespace("").empty());
}

TEST(EscapeForLog, EscapesControlBytesQuotesAndCutsLongInput) {
  EXPECT_EQ(EscapeForLog("a\"b\\c\n\x01\xff"), "a\\\"b\\\\c\\x0a\\x01\\xff");
  EXPECT_EQ(EscapeForLog(std::string(300, 'x'), 10),
            std::string(10, 'x') + "...");
}

}  // namespace
}  // namespace vantage
