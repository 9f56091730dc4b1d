#include "core/routing/cost_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

#include "tests/support/status_matchers.h"

namespace vantage::routing {
namespace {

using ::vantage::testing::StatusIs;

TEST(EuclideanCost, Is3dDistance) {
  EuclideanCost c({{0, 0, 0}, {3, 4, 12}});
  EXPECT_DOUBLE_EQ(c.Cost(0, 1), 13.0);
  EXPECT_DOUBLE_EQ(c.Cost(1, 1), 0.0);
}

TEST(MatrixCost, ValidatesItsInput) {
  EXPECT_OK(MatrixCost::Create(2, {0, 1, 1, 0}));
  EXPECT_THAT(MatrixCost::Create(2, {0, 1, 1}),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  EXPECT_THAT(MatrixCost::Create(2, {0, 1, 2, 0}),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       ::testing::HasSubstr("symmetric")));
  EXPECT_THAT(MatrixCost::Create(2, {1, 1, 1, 0}),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       ::testing::HasSubstr("must be 0")));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(MatrixCost::Create(2, {0, nan, nan, 0}),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       ::testing::HasSubstr("finite")));
  EXPECT_THAT(MatrixCost::Create(2, {0, -1, -1, 0}),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       ::testing::HasSubstr("non-negative")));
}

TEST(TourLengths, ClosedAddsTheReturnEdge) {
  auto m = MatrixCost::Create(3, {0, 1, 5, 1, 0, 2, 5, 2, 0});
  ASSERT_OK(m);
  std::vector<int> t = {0, 1, 2};
  EXPECT_DOUBLE_EQ(PathLength(*m, t), 3.0);
  EXPECT_DOUBLE_EQ(ClosedTourLength(*m, t), 8.0);
}

TEST(ValidatePermutation, CatchesDuplicatesAndGaps) {
  EXPECT_OK(ValidatePermutation(3, std::vector<int>{2, 0, 1}));
  EXPECT_THAT(ValidatePermutation(3, std::vector<int>{0, 0, 1}),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       ::testing::HasSubstr("twice")));
  EXPECT_THAT(ValidatePermutation(3, std::vector<int>{0, 1}),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  EXPECT_THAT(ValidatePermutation(3, std::vector<int>{0, 1, 3}),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       ::testing::HasSubstr("range")));
}

}  // namespace
}  // namespace vantage::routing
