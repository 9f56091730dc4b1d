#include "core/geo/crs_transformer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "tests/support/las_vlr.h"
#include "tests/support/status_matchers.h"

namespace vantage::geo {
namespace {

using ::vantage::testing::StatusIs;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// An OK StatusOr holding `value`.
MATCHER_P(Holds, value, "") {
  if (!arg.ok()) {
    *result_listener << "status is " << arg.status().ToString();
    return false;
  }
  *result_listener << "holds " << *arg;
  return *arg == value;
}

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

// RD New written the way ESRI tools write it (their own names for datum,
// projection and parameters), from the RD definition (Kadaster: Bessel 1841,
// oblique stereographic, origin 52.15616055555555 N 5.38763888888889 E,
// k 0.9999079, false origin 155000/463000).
constexpr char kEsriRdNew[] =
    R"(PROJCS["RD_New",GEOGCS["GCS_Amersfoort",DATUM["D_Amersfoort",)"
    R"(SPHEROID["Bessel_1841",6377397.155,299.1528128]],)"
    R"(PRIMEM["Greenwich",0.0],UNIT["Degree",0.0174532925199433]],)"
    R"(PROJECTION["Double_Stereographic"],PARAMETER["False_Easting",155000.0],)"
    R"(PARAMETER["False_Northing",463000.0],)"
    R"(PARAMETER["Central_Meridian",5.38763888888889],)"
    R"(PARAMETER["Scale_Factor",0.9999079],)"
    R"(PARAMETER["Latitude_Of_Origin",52.15616055555555],UNIT["Meter",1.0]])";

// An engineering frame (a site grid): no way to the ground.
constexpr char kSiteGrid[] =
    R"(LOCAL_CS["site grid",LOCAL_DATUM["site",0],UNIT["metre",1],)"
    R"(AXIS["X",EAST],AXIS["Y",NORTH]])";

TEST(CrsTransformer, ForwardIsOnlyForWgs84Transformers) {
  auto t = CrsTransformer::Horizontal("EPSG:28992", "EPSG:32631");
  ASSERT_OK(t);
  EXPECT_THAT((*t)->Forward({155000, 463000, 0}),
              StatusIs(absl::StatusCode::kFailedPrecondition, ::testing::_));
}

// The same Amersfoort oracle through the arbitrary-pair transformer, in
// lon/lat order, and into Web Mercator, whose formulas are closed form
// (x = R lon, y = R ln tan(pi/4 + lat/2), R = 6378137 m; EPSG guidance note
// 7-2, 1.3.3.2): 1e-5 deg of the published value is about 1.1 m, 1.8 m in
// Mercator at 52 N.
TEST(CrsTransformer, HorizontalBetweenArbitraryCrsMatchesClosedForms) {
  constexpr double kLat = 52.15517, kLon = 5.38721, kR = 6378137.0;
  constexpr double kD = std::numbers::pi / 180.0;
  auto geo = CrsTransformer::Horizontal("EPSG:7415", "EPSG:4326");
  ASSERT_OK(geo);
  auto g = (*geo)->Transform({155000, 463000, 12.5});
  ASSERT_OK(g);
  EXPECT_NEAR(g->x(), kLon, 2e-5);
  EXPECT_NEAR(g->y(), kLat, 2e-5);
  EXPECT_EQ(g->z(), 12.5);  // heights are never touched
  auto merc = CrsTransformer::Horizontal("EPSG:28992", "EPSG:3857");
  ASSERT_OK(merc);
  auto m = (*merc)->Transform({155000, 463000, 0});
  ASSERT_OK(m);
  EXPECT_NEAR(m->x(), kR * kLon * kD, 3.0);
  EXPECT_NEAR(m->y(),
              kR * std::log(std::tan(std::numbers::pi / 4 + kLat * kD / 2)),
              3.0);
}

// EPSG:2903, NAD83(HARN) / New Mexico Central (ftUS): transverse Mercator
// with natural origin 31 N 106.25 W and false easting 1640416.667 US ft
// (the parameters of its definition): the origin maps to the false origin.
TEST(CrsTransformer, HorizontalHonoursFeetUnits) {
  auto t = CrsTransformer::Horizontal("EPSG:4152", "EPSG:2903");
  ASSERT_OK(t);
  auto p = (*t)->Transform({-106.25, 31.0, 0});
  ASSERT_OK(p);
  EXPECT_NEAR(p->x(), 1640416.667, 1e-3);
  EXPECT_NEAR(p->y(), 0.0, 1e-3);
}

TEST(CrsTransformer, HorizontalRefusesWhenNoTransformationExists) {
  for (const auto& [a, b] : std::vector<std::pair<std::string, std::string>>{
           {"LOCAL", "EPSG:28992"},
           {"EPSG:28992", "LOCAL"},
           {kSiteGrid, "EPSG:28992"}}) {
    EXPECT_THAT(CrsTransformer::Horizontal(a, b),
                StatusIs(absl::StatusCode::kFailedPrecondition,
                         ::testing::HasSubstr("no transformation")))
        << a << " -> " << b;
  }
  EXPECT_THAT(CrsTransformer::Horizontal("EPSG:28992", "EPSG:999999"),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

TEST(HorizontalCrsEquivalent, ComparesWhatTheCrsDoesNotItsName) {
  EXPECT_THAT(HorizontalCrsEquivalent("EPSG:28992", "EPSG:7415"), Holds(true));
  EXPECT_THAT(HorizontalCrsEquivalent("epsg:7415", "EPSG:28992"), Holds(true));
  EXPECT_THAT(HorizontalCrsEquivalent(kEsriRdNew, "EPSG:7415"), Holds(true));
  EXPECT_THAT(HorizontalCrsEquivalent("EPSG:28992", "EPSG:2056"), Holds(false));
  // RD New on another datum realisation is another CRS.
  EXPECT_THAT(HorizontalCrsEquivalent("EPSG:28992", "EPSG:4289"), Holds(false));
  EXPECT_THAT(HorizontalCrsEquivalent("LOCAL", "local"), Holds(true));
  EXPECT_THAT(HorizontalCrsEquivalent("LOCAL", "EPSG:28992"), Holds(false));
  EXPECT_THAT(HorizontalCrsEquivalent("EPSG:28992", "PROJCS[garbage"),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

TEST(VerticalDatumsDiffer, OnlyWhenBothStateOne) {
  EXPECT_THAT(VerticalDatumsDiffer("EPSG:7415", "EPSG:28992"), Holds(false));
  EXPECT_THAT(VerticalDatumsDiffer("EPSG:7415", "EPSG:7415"), Holds(false));
  // RD New + NAP vs ETRS89 / UTM 32N + DVR90 (Denmark) heights.
  EXPECT_THAT(VerticalDatumsDiffer("EPSG:7415", "EPSG:7416"), Holds(true));
  EXPECT_THAT(VerticalDatumsDiffer("LOCAL", "EPSG:7415"), Holds(false));
}

TEST(CheckHorizontalTransformExists, NamesBothCrsWhenRefusing) {
  EXPECT_OK(CheckHorizontalTransformExists("EPSG:28992", "EPSG:7415"));
  EXPECT_OK(CheckHorizontalTransformExists("EPSG:2056", "EPSG:28992"));
  EXPECT_OK(CheckHorizontalTransformExists("LOCAL", "LOCAL"));
  EXPECT_THAT(CheckHorizontalTransformExists("LOCAL", "EPSG:7415"),
              StatusIs(absl::StatusCode::kFailedPrecondition,
                       ::testing::AllOf(::testing::HasSubstr("LOCAL"),
                                        ::testing::HasSubstr("EPSG:7415"))));
  EXPECT_THAT(CheckHorizontalTransformExists(kSiteGrid, "EPSG:28992"),
              StatusIs(absl::StatusCode::kFailedPrecondition,
                       ::testing::AllOf(::testing::HasSubstr("site grid"),
                                        ::testing::HasSubstr("EPSG:28992"))));
}

TEST(MaxHorizontalDisagreementM, SameProjectionAgreesOthersDoNot) {
  // Corners of the AHN3 Delft crop.
  const std::vector<Eigen::Vector2d> delft = {
      {84880, 447480}, {84980, 447480}, {84980, 447580}, {84880, 447580}};
  auto same = MaxHorizontalDisagreementM("EPSG:7415", "EPSG:28992", delft);
  ASSERT_OK(same);
  EXPECT_LT(*same, 1e-6);
  // Outside the CRS's domain (latitude 100) but the same CRS.
  auto outside =
      MaxHorizontalDisagreementM("EPSG:4326", "epsg:4326", {{226, 100}});
  ASSERT_OK(outside);
  EXPECT_EQ(*outside, 0.0);
  auto esri = MaxHorizontalDisagreementM(kEsriRdNew, "EPSG:28992", delft);
  ASSERT_OK(esri);
  EXPECT_LT(*esri, 0.01);
  // RD coordinates read as ETRS89 / UTM 31N are somewhere off Africa.
  auto utm = MaxHorizontalDisagreementM("EPSG:28992", "EPSG:25831", delft);
  ASSERT_OK(utm);
  EXPECT_GT(*utm, 1000.0);
  // Swiss LV95 coordinates (Zurich) read as RD New.
  const std::vector<Eigen::Vector2d> zurich = {{2683000, 1248000}};
  auto ch = MaxHorizontalDisagreementM("EPSG:2056", "EPSG:28992", zurich);
  ASSERT_OK(ch);
  EXPECT_GT(*ch, 1000.0);
  // Metres read as degrees do not convert at all.
  auto deg = MaxHorizontalDisagreementM("EPSG:28992", "EPSG:4326", delft);
  ASSERT_OK(deg);
  EXPECT_GT(*deg, 1000.0);
  auto local = MaxHorizontalDisagreementM(kSiteGrid, "EPSG:28992", delft);
  ASSERT_OK(local);
  EXPECT_EQ(*local, std::numeric_limits<double>::infinity());
  EXPECT_THAT(MaxHorizontalDisagreementM("LOCAL", "EPSG:28992", delft),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

TEST(DescribeCrs, NamesEpsgCodesAndIdentifiesWkt) {
  EXPECT_THAT(DescribeCrs("epsg:7415"),
              ::testing::AllOf(::testing::HasSubstr("EPSG:7415"),
                               ::testing::HasSubstr("RD New")));
  EXPECT_EQ(DescribeCrs("LOCAL"), "LOCAL");
  EXPECT_THAT(
      DescribeCrs(kEsriRdNew),
      ::testing::AllOf(::testing::HasSubstr("WKT 'Amersfoort / RD New'"),
                       ::testing::HasSubstr("EPSG:28992")));
  EXPECT_THAT(DescribeCrs("PROJCS[garbage"),
              ::testing::HasSubstr("PROJCS[garbage"));
  // A file's WKT may carry any name: messages stay short.
  std::string long_name = kEsriRdNew;
  long_name.replace(long_name.find("RD_New"), 6, std::string(5000, 'n'));
  EXPECT_LT(DescribeCrs(long_name).size(), 200u);
}

// autzen-thin.las (PDAL) is in Oregon Lambert feet; PROJ identifies the
// ESRI WKT of it as EPSG:2994, and its bbox corners read in either land
// within millimetres of each other, in Eugene, Oregon.
TEST(MaxHorizontalDisagreementM, EsriWktOfAnEpsgProjectionAgrees) {
  using ::vantage::testing::kEsriOregonLambertFt;
  EXPECT_THAT(DescribeCrs(kEsriOregonLambertFt),
              ::testing::HasSubstr("(= EPSG:2994)"));
  const std::vector<Eigen::Vector2d> autzen = {{635589.01, 848886.45},
                                               {638994.75, 853535.43}};
  auto same =
      MaxHorizontalDisagreementM(kEsriOregonLambertFt, "EPSG:2994", autzen);
  ASSERT_OK(same);
  EXPECT_LT(*same, 0.01);
  auto rd =
      MaxHorizontalDisagreementM(kEsriOregonLambertFt, "EPSG:28992", autzen);
  ASSERT_OK(rd);
  EXPECT_GT(*rd, 1000.0);
  auto eugene = CrsTransformer::Horizontal(kEsriOregonLambertFt, "EPSG:4326");
  ASSERT_OK(eugene);
  auto g = (*eugene)->Transform({637000, 851000, 0});
  ASSERT_OK(g);
  EXPECT_NEAR(g->y(), 44.06, 0.05);  // Autzen Stadium, Eugene
  EXPECT_NEAR(g->x(), -123.07, 0.05);
}

}  // namespace
}  // namespace vantage::geo
