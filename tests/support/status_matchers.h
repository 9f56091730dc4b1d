#pragma once

// gtest helpers for absl::Status (Debian's abseil ships no status_matchers).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace vantage::testing {

inline const absl::Status& GetStatus(const absl::Status& s) { return s; }
template <typename T>
const absl::Status& GetStatus(const absl::StatusOr<T>& s) {
  return s.status();
}

// EXPECT_THAT(Foo(), StatusIs(absl::StatusCode::kInvalidArgument,
//                              HasSubstr("line 3")));
MATCHER_P2(StatusIs, code, message_matcher, "") {
  const absl::Status& s = GetStatus(arg);
  if (s.code() != code) {
    *result_listener << "status is " << s.ToString();
    return false;
  }
  return ::testing::ExplainMatchResult(
      message_matcher, std::string(s.message()), result_listener);
}

MATCHER(IsOk, "") {
  const absl::Status& s = GetStatus(arg);
  if (!s.ok()) *result_listener << "status is " << s.ToString();
  return s.ok();
}

}  // namespace vantage::testing

#define ASSERT_OK(expr) ASSERT_THAT(expr, ::vantage::testing::IsOk())
#define EXPECT_OK(expr) EXPECT_THAT(expr, ::vantage::testing::IsOk())
