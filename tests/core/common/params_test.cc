#include "core/common/params.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/routing/routing_params.h"
#include "core/viewpoints/camera.h"

namespace vantage::params {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::Pair;

enum class Color { kRed, kGreen };

struct Options {
  double length_m = 2.0;
  double angle_rad = 0.5 * kDegToRad * 60;  // 30 deg
  int count = 3;
  int64_t big = 0;
  uint64_t seed = 7;
  bool flag = true;
  Color color = Color::kGreen;
  std::optional<Eigen::Vector3d> where;
  // Not "= {1, 6}": GCC 12 warns (maybe-uninitialized, a false positive)
  // when such a struct is reassigned from a temporary.
  static constexpr uint8_t kClasses[] = {1, 6};
  std::vector<uint8_t> classes{std::begin(kClasses), std::end(kClasses)};

  static constexpr Choice<Color> kColors[] = {{"red", Color::kRed},
                                              {"green", Color::kGreen}};

  template <typename V>
  void VisitParams(V& v) {
    v.Double("length_m", length_m,
             {.unit = "m",
              .min = 0,
              .max = 10,
              .min_exclusive = true,
              .help = "a length"});
    v.Double("angle_deg", angle_rad,
             {.unit = "deg",
              .scale = kDegToRad,
              .min = 0,
              .max = 90,
              .help = "an angle"});
    v.Int("count", count, {.min = 1, .max = 5});
    v.Int64("big", big, {.min = 0, .max = 1e9});
    v.Uint64("seed", seed, {});
    v.Bool("flag", flag, {});
    VisitEnum(v, "color", color, kColors, {});
    v.OptionalVec3("where", where, {.unit = "m"});
    v.Classes("classes", classes, {.help = "LAS classes"});
  }
  void CheckCrossFields(ValidateVisitor& v) const {
    if (count > 4 && length_m > 5)
      v.Fail("count", "must be <= 4 when length_m > 5");
  }
};

TEST(ValidateParams, AcceptsDefaults) {
  EXPECT_TRUE(ValidateParams(Options()).ok());
}

TEST(ValidateParams, NamesEveryBadFieldInApiUnits) {
  Options o;
  o.length_m = 0;                 // exclusive lower bound
  o.angle_rad = 100 * kDegToRad;  // checked in degrees
  o.count = 9;
  o.where = Eigen::Vector3d(1, std::nan(""), 0);
  const absl::Status s = ValidateParams(o);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()),
              HasSubstr("length_m must be in (0, 10] m, got 0"));
  EXPECT_THAT(std::string(s.message()),
              HasSubstr("angle_deg must be in [0, 90] deg, got 100"));
  const auto v = FieldViolations(s);
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v[0].first, "length_m");
  EXPECT_EQ(v[1].first, "angle_deg");
  EXPECT_EQ(v[2].first, "count");
  EXPECT_EQ(v[3].first, "where");
}

TEST(ValidateParams, RejectsNonFiniteValuesAndRunsCrossFieldRules) {
  Options o;
  o.length_m = std::numeric_limits<double>::infinity();
  EXPECT_THAT(FieldViolations(ValidateParams(o)),
              ElementsAre(Pair("length_m", HasSubstr("got inf"))));
  o = Options();
  o.length_m = 6;
  o.count = 5;
  EXPECT_THAT(FieldViolations(ValidateParams(o)),
              ElementsAre(Pair("count", HasSubstr("when length_m > 5"))));
}

TEST(DescribeParams, ListsDefaultsUnitsRangesAndChoices) {
  const auto p = DescribeParams<Options>();
  ASSERT_EQ(p.size(), 9u);
  EXPECT_EQ(p[0].name, "length_m");
  EXPECT_EQ(p[0].unit, "m");
  EXPECT_EQ(p[0].DefaultText(), "2");
  EXPECT_EQ(p[0].RangeText(), "(0, 10]");
  EXPECT_EQ(p[0].help, "a length");
  EXPECT_EQ(p[1].DefaultText(), "30");  // degrees, not radians
  EXPECT_EQ(p[1].RangeText(), "[0, 90]");
  EXPECT_EQ(p[2].type, ParamType::kInt);
  EXPECT_EQ(p[4].type, ParamType::kUint64);
  EXPECT_EQ(p[4].DefaultText(), "7");
  EXPECT_EQ(p[4].RangeText(), "");
  EXPECT_EQ(p[5].DefaultText(), "true");
  EXPECT_EQ(p[6].type, ParamType::kEnum);
  EXPECT_THAT(p[6].choices, ElementsAre("red", "green"));
  EXPECT_EQ(p[6].DefaultText(), "green");
  EXPECT_EQ(p[7].DefaultText(), "none");
  EXPECT_EQ(p[8].type, ParamType::kClassList);
  EXPECT_EQ(p[8].DefaultText(), "1,6");
  EXPECT_EQ(p[8].RangeText(), "");
  EXPECT_EQ(ParamTypeName(p[8].type), "class_list");
}

TEST(ValidateParams, AnEmptyClassListIsInvalid) {
  Options o;
  o.classes.clear();
  EXPECT_THAT(FieldViolations(ValidateParams(o)),
              ElementsAre(Pair("classes", HasSubstr("at least one"))));
}

TEST(ValidateParams, AnEnumValueOutsideTheTableIsInvalidNotTheFirstChoice) {
  Options o;
  o.color = static_cast<Color>(7);
  EXPECT_THAT(FieldViolations(ValidateParams(o)),
              ElementsAre(Pair("color", "unknown choice")));
}

TEST(FieldError, DelimitersInAFieldNameCannotForgeViolations) {
  const auto v = FieldViolations(FieldError("labels.a\tb\nx", "bad\tkey"));
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].first, "labels.a b x");
  EXPECT_EQ(v[0].second, "bad key");
}

TEST(FieldError, CarriesOneViolation) {
  const absl::Status s = FieldError("scene_ids", "needs two scenes");
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(FieldViolations(s),
              ElementsAre(Pair("scene_ids", "needs two scenes")));
  EXPECT_TRUE(FieldViolations(absl::InvalidArgumentError("plain")).empty());
}

// The real tables: every core options struct validates through them.
TEST(CoreTables, CameraAndRouteValidateByTable) {
  viewpoints::CameraModel cam;
  EXPECT_TRUE(cam.Validate().ok());
  cam.focal_length_m = 0.6;  // 600 mm
  EXPECT_THAT(FieldViolations(cam.Validate()),
              ElementsAre(Pair("focal_length_mm", HasSubstr("got 600"))));
  routing::RoutingParams r;
  EXPECT_TRUE(ValidateParams(r).ok());
  r.time_budget_s = 0;
  r.uav_count = 3;
  r.takeoff = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()};
  r.range_m = {100, 200, 300, -1};
  const auto v = FieldViolations(ValidateParams(r));
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v[0].first, "range_m[3]");
  EXPECT_EQ(v[1].first, "time_budget_s");
  EXPECT_EQ(v[2].first, "takeoff");
  EXPECT_THAT(v[2].second, HasSubstr("one per drone (3)"));
  EXPECT_EQ(v[3].first, "range_m");
  r.takeoff.resize(1);
  r.range_m = {500};
  r.time_budget_s = 1;
  EXPECT_TRUE(ValidateParams(r).ok());
  EXPECT_EQ(*r.TakeoffOf(2), Eigen::Vector3d::Zero());
  EXPECT_EQ(r.RangeOf(1), 500);
}

struct Lists {
  std::vector<Eigen::Vector3d> points;
  std::vector<double> angles_rad{0.5 * kDegToRad};
  template <typename V>
  void VisitParams(V& v) {
    v.Vec3List("points", points, {.unit = "m", .min = -10, .max = 10});
    v.DoubleList("angles_deg", angles_rad,
                 {.unit = "deg", .scale = kDegToRad, .min = 0, .max = 90});
  }
};

TEST(ListParams, ValidateEachEntryAndDescribeTheirDefaults) {
  Lists l;
  EXPECT_TRUE(ValidateParams(l).ok());
  l.points = {Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(1, 20, 3),
              Eigen::Vector3d(0, std::nan(""), 0)};
  l.angles_rad = {10 * kDegToRad, 100 * kDegToRad};
  const auto v = FieldViolations(ValidateParams(l));
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0].first, "points[1]");
  EXPECT_EQ(v[1].first, "points[2]");
  EXPECT_THAT(v[1].second, HasSubstr("finite"));
  EXPECT_EQ(v[2].first, "angles_deg[1]");
  EXPECT_THAT(v[2].second, HasSubstr("got 100"));
  const auto d = DescribeParams<Lists>();
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(ParamTypeName(d[0].type), "vec3_list");
  EXPECT_EQ(d[0].DefaultText(), "none");
  EXPECT_EQ(ParamTypeName(d[1].type), "double_list");
  EXPECT_EQ(d[1].DefaultText(), "0.5");
  EXPECT_EQ(d[1].RangeText(), "[0, 90]");
}

}  // namespace
}  // namespace vantage::params
