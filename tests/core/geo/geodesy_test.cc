#include "core/geo/geodesy.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "core/geo/crs_transformer.h"
#include "tests/support/status_matchers.h"

namespace vantage::geo {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::StatusIs;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kDegToRad = std::numbers::pi / 180.0;

// Delft, in RD New (EPSG:28992) metres.
const Eigen::Vector3d kDelftRd(85000, 447000, 12.5);

TEST(UtmCrsFor, PicksTheStandardZoneAndHemisphere) {
  EXPECT_EQ(*UtmCrsFor(4.37, 52.0), "EPSG:32631");     // Delft
  EXPECT_EQ(*UtmCrsFor(-122.1, 47.66), "EPSG:32610");  // Redmond
  EXPECT_EQ(*UtmCrsFor(151.2, -33.9), "EPSG:32756");   // Sydney
  EXPECT_EQ(*UtmCrsFor(0.0, 0.0), "EPSG:32631");       // zone 31 from 0 E
  EXPECT_EQ(*UtmCrsFor(-0.0001, -0.0001), "EPSG:32730");
  EXPECT_EQ(*UtmCrsFor(180.0, 10), "EPSG:32601");  // 180 E is 180 W
  EXPECT_EQ(*UtmCrsFor(-180.0, 10), "EPSG:32601");
  EXPECT_EQ(*UtmCrsFor(179.999, 10), "EPSG:32660");
  EXPECT_EQ(*UtmCrsFor(364.37, 52.0), "EPSG:32631");  // wrapped
  // No Norway exception (documented): 5 E, 60 N stays in zone 31.
  EXPECT_EQ(*UtmCrsFor(5.0, 60.0), "EPSG:32631");
}

TEST(UtmCrsFor, RefusesPolarAndNonFiniteInput) {
  EXPECT_THAT(UtmCrsFor(10, 84.5),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("84 N")));
  EXPECT_THAT(UtmCrsFor(10, -80.5),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  EXPECT_THAT(UtmCrsFor(std::nan(""), 10),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  EXPECT_THAT(UtmCrsFor(10, std::numeric_limits<double>::infinity()),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

TEST(UtmCrsFor, TheZoneProjectsThePointNearItsCentralMeridian) {
  const auto crs = UtmCrsFor(4.37, 52.0);
  ASSERT_OK(crs);
  auto t = CrsTransformer::Horizontal("EPSG:4326", *crs);
  ASSERT_OK(t);
  auto p = (*t)->Transform({4.37, 52.0, 0});
  ASSERT_OK(p);
  // 1.37 deg east of 3 E at 52 N: about 94 km east of the false easting.
  EXPECT_NEAR(p->x(), 500000 + 94000, 1500);
  EXPECT_NEAR(p->y(), 5762000, 3000);
}

TEST(IsGeographicCrs, TellsDegreesFromMetres) {
  EXPECT_TRUE(*IsGeographicCrs("EPSG:4326"));
  EXPECT_TRUE(*IsGeographicCrs("EPSG:4979"));
  EXPECT_TRUE(*IsGeographicCrs("EPSG:4326+5773"));
  EXPECT_FALSE(*IsGeographicCrs("EPSG:28992"));
  EXPECT_FALSE(*IsGeographicCrs("EPSG:7415"));
  EXPECT_FALSE(*IsGeographicCrs("EPSG:32631"));
  EXPECT_THAT(IsGeographicCrs("LOCAL"),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  EXPECT_THAT(IsGeographicCrs("EPSG:999999"),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

TEST(GridNorth, UtmEastOfTheCentralMeridianHasPositiveConvergence) {
  auto to_utm = CrsTransformer::Horizontal("EPSG:4326", "EPSG:32631");
  ASSERT_OK(to_utm);
  const Eigen::Vector3d p = *(*to_utm)->Transform({4.37, 52.0, 0});
  auto north = GridNorth::Create("EPSG:32631");
  ASSERT_OK(north);
  auto g = (*north)->ConvergenceRad(p);
  ASSERT_OK(g);
  // Spherical approximation atan(tan(lon - lon0) sin(lat)): 1.0797 deg.
  const double expected =
      std::atan(std::tan(1.37 * kDegToRad) * std::sin(52 * kDegToRad));
  EXPECT_NEAR(*g * kRadToDeg, expected * kRadToDeg, 0.005);
  // West of the central meridian it changes sign.
  const Eigen::Vector3d w = *(*to_utm)->Transform({1.63, 52.0, 0});
  EXPECT_NEAR(*(*north)->ConvergenceRad(w) * kRadToDeg, -expected * kRadToDeg,
              0.005);
}

TEST(GridNorth, RdNewInDelftIsAboutMinusPointEightDegrees) {
  auto north = GridNorth::Create("EPSG:7415");  // RD New + NAP: same grid
  ASSERT_OK(north);
  auto g = (*north)->ConvergenceRad(kDelftRd);
  ASSERT_OK(g);
  EXPECT_NEAR(*g * kRadToDeg, -0.80, 0.03);
}

// The oracle: a point true north of another (same WGS84 longitude, higher
// latitude), projected independently, lies at grid azimuth -convergence;
// i.e. its true heading grid + convergence is 0.
TEST(GridNorth, TrueHeadingOfATrueNorthStepIsZero) {
  for (const char* crs : {"EPSG:28992", "EPSG:32631"}) {
    SCOPED_TRACE(crs);
    auto to_wgs = CrsTransformer::ToWgs84("EPSG:28992");
    ASSERT_OK(to_wgs);
    const Geodetic ll = *(*to_wgs)->Forward(kDelftRd);
    auto to_grid = CrsTransformer::Horizontal("EPSG:4326", crs);
    ASSERT_OK(to_grid);
    const double lon = ll.longitude_rad * kRadToDeg;
    const double lat = ll.latitude_rad * kRadToDeg;
    const Eigen::Vector3d a = *(*to_grid)->Transform({lon, lat, 0});
    // 100 m north along the meridian (1 deg of latitude ~ 111.25 km).
    const Eigen::Vector3d b =
        *(*to_grid)->Transform({lon, lat + 100.0 / 111250.0, 0});
    EXPECT_NEAR((b - a).norm(), 100, 0.5);
    const double grid_heading = std::atan2(b.x() - a.x(), b.y() - a.y());
    auto north = GridNorth::Create(crs);
    ASSERT_OK(north);
    const double gamma = *(*north)->ConvergenceRad(a);
    EXPECT_GT(std::abs(gamma), 0.01);  // not trivially zero
    EXPECT_NEAR(grid_heading + gamma, 0.0, 2e-5);
  }
}

TEST(GridNorth, GeographicCrsHasNoConvergenceAndLocalIsRefused) {
  auto north = GridNorth::Create("EPSG:4326");
  ASSERT_OK(north);
  EXPECT_EQ(*(*north)->ConvergenceRad({4.37, 52, 0}), 0.0);
  EXPECT_THAT(GridNorth::Create("LOCAL"),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

TEST(GridNorth, OutsideTheDomainIsAnError) {
  auto north = GridNorth::Create("EPSG:32631");
  ASSERT_OK(north);
  EXPECT_THAT((*north)->ConvergenceRad({1e30, 1e30, 0}),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

// NGA's published EGM96 test values (spherical harmonic evaluation); the
// 15' grid interpolates them to a few centimetres. A ballpark (N = 0)
// would fail every one.
TEST(Egm96UndulationM, MatchesNgaTestValues) {
  EXPECT_NEAR(*Egm96UndulationM(269.7791550 - 360, 38.6281550), -31.628, 0.1);
  EXPECT_NEAR(*Egm96UndulationM(305.0211140 - 360, -14.6212170), -2.969, 0.1);
  EXPECT_NEAR(*Egm96UndulationM(102.4487290, 46.8743190), -43.575, 0.1);
  EXPECT_NEAR(*Egm96UndulationM(133.8747120, -23.6174460), 15.871, 0.1);
  EXPECT_NEAR(*Egm96UndulationM(0.0023000, -0.4667440), 17.329, 0.1);
}

TEST(HeightConverter, NapIsTakenAsMslAndEllipsoidalAddsEgm96) {
  auto hc = HeightConverter::Create("EPSG:7415");
  ASSERT_OK(hc);
  auto h = (*hc)->Convert(kDelftRd);
  ASSERT_OK(h);
  ASSERT_TRUE(h->amsl_m.has_value());
  EXPECT_DOUBLE_EQ(*h->amsl_m, 12.5);
  EXPECT_THAT((*hc)->amsl_datum(), HasSubstr("NAP"));
  EXPECT_THAT((*hc)->amsl_datum(), HasSubstr("taken as mean sea level"));
  ASSERT_TRUE(h->ellipsoidal_m.has_value());
  // No NAP grid in proj-data: NAP height + N(EGM96), stated as such.
  EXPECT_THAT((*hc)->ellipsoidal_method(), HasSubstr("approximation"));
  auto to_wgs = CrsTransformer::ToWgs84("EPSG:28992");
  ASSERT_OK(to_wgs);
  const Geodetic ll = *(*to_wgs)->Forward(kDelftRd);
  const double n = *Egm96UndulationM(ll.longitude_rad * kRadToDeg,
                                     ll.latitude_rad * kRadToDeg);
  EXPECT_GT(n, 35);  // the geoid is ~40-47 m above the ellipsoid here
  EXPECT_LT(n, 50);
  EXPECT_NEAR(*h->ellipsoidal_m, 12.5 + n, 1e-6);
}

TEST(HeightConverter, Egm96HeightsGoToTheEllipsoidThroughTheGrid) {
  auto hc = HeightConverter::Create("EPSG:4326+5773");
  ASSERT_OK(hc);
  auto h = (*hc)->Convert({102.4487290, 46.8743190, 100});
  ASSERT_OK(h);
  EXPECT_DOUBLE_EQ(*h->amsl_m, 100);
  EXPECT_NEAR(*h->ellipsoidal_m, 100 - 43.575, 0.1);
  EXPECT_THAT((*hc)->amsl_datum(), HasSubstr("EGM96"));
  EXPECT_THAT((*hc)->ellipsoidal_method(), HasSubstr("PROJ"));
  EXPECT_THAT((*hc)->ellipsoidal_method(),
              ::testing::Not(HasSubstr("approximation")));
}

TEST(HeightConverter, EllipsoidalSceneGivesAmslByEgm96) {
  auto hc = HeightConverter::Create("EPSG:4979");
  ASSERT_OK(hc);
  auto h = (*hc)->Convert({133.8747120, -23.6174460, 500});
  ASSERT_OK(h);
  EXPECT_DOUBLE_EQ(*h->ellipsoidal_m, 500);
  EXPECT_NEAR(*h->amsl_m, 500 - 15.871, 0.1);
  EXPECT_THAT((*hc)->amsl_datum(), HasSubstr("EGM96"));
}

TEST(HeightConverter, TwoDimensionalCrsHasUnknownHeightsUnlessStated) {
  auto hc = HeightConverter::Create("EPSG:28992");
  ASSERT_OK(hc);
  auto h = (*hc)->Convert(kDelftRd);
  ASSERT_OK(h);
  EXPECT_FALSE(h->amsl_m.has_value());
  EXPECT_FALSE(h->ellipsoidal_m.has_value());
  EXPECT_EQ((*hc)->amsl_datum(), "");
  EXPECT_THAT((*hc)->limitation(), HasSubstr("no vertical datum"));

  auto stated = HeightConverter::Create("EPSG:28992", "EPSG:5709");
  ASSERT_OK(stated);
  auto hs = (*stated)->Convert(kDelftRd);
  ASSERT_OK(hs);
  EXPECT_DOUBLE_EQ(*hs->amsl_m, 12.5);
  EXPECT_TRUE(hs->ellipsoidal_m.has_value());
  EXPECT_THAT((*stated)->amsl_datum(), HasSubstr("NAP"));

  auto ell = HeightConverter::Create("EPSG:32631", "EPSG:4979");
  ASSERT_OK(ell);
  auto he = (*ell)->Convert({594000, 5762000, 50});
  ASSERT_OK(he);
  EXPECT_DOUBLE_EQ(*he->ellipsoidal_m, 50);
  ASSERT_TRUE(he->amsl_m.has_value());
  EXPECT_LT(*he->amsl_m, 50 - 35);
}

TEST(HeightConverter, RefusesContradictingOrMeaninglessReferences) {
  EXPECT_THAT(HeightConverter::Create("LOCAL"),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  EXPECT_THAT(
      HeightConverter::Create("EPSG:7415", "EPSG:5773"),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("contradicts")));
  EXPECT_THAT(
      HeightConverter::Create("EPSG:4979", "EPSG:5709"),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("contradicts")));
  EXPECT_THAT(HeightConverter::Create("EPSG:28992", "EPSG:28992"),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("neither a vertical CRS")));
}

TEST(HeightConverter, UnconvertiblePointIsAnError) {
  auto hc = HeightConverter::Create("EPSG:7415");
  ASSERT_OK(hc);
  EXPECT_THAT((*hc)->Convert({std::nan(""), 0, 0}),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

}  // namespace
}  // namespace vantage::geo
