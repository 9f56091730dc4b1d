#include "core/geo/crs_transformer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numbers>

#include "tests/support/status_matchers.h"

namespace vantage::geo {
namespace {

using ::vantage::testing::StatusIs;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

TEST(ValidateCrs, AcceptsKnownEpsgAndLocal) {
  EXPECT_OK(ValidateCrs("EPSG:28992"));
  EXPECT_OK(ValidateCrs("epsg:7415"));
  EXPECT_OK(ValidateCrs("LOCAL"));
}

TEST(ValidateCrs, RejectsUnknownOrMalformed) {
  EXPECT_THAT(ValidateCrs("EPSG:999999"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       ::testing::HasSubstr("unknown CRS")));
  EXPECT_THAT(ValidateCrs("WGS84"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       ::testing::HasSubstr("EPSG:<code>")));
  EXPECT_THAT(ValidateCrs("EPSG:abc"),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

// Amersfoort, the origin of the Dutch RD grid: (155000, 463000) is
// 52.15517 N, 5.38721 E (Kadaster's published value, to 1e-5 deg).
TEST(CrsTransformer, ConvertsRdNewToWgs84) {
  for (const char* crs : {"EPSG:28992", "EPSG:7415"}) {
    auto t = CrsTransformer::ToWgs84(crs);
    ASSERT_OK(t);
    auto g = (*t)->Forward({155000, 463000, 0});
    ASSERT_OK(g);
    EXPECT_NEAR(g->latitude_rad * kRadToDeg, 52.15517, 2e-5) << crs;
    EXPECT_NEAR(g->longitude_rad * kRadToDeg, 5.38721, 2e-5) << crs;
  }
}

TEST(CrsTransformer, RefusesLocalFrames) {
  EXPECT_THAT(CrsTransformer::ToWgs84("LOCAL"),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

}  // namespace
}  // namespace vantage::geo
