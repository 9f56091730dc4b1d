#include "clients/cli/params.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "tests/support/temp_dir.h"
#include "vantage/v1/job.pb.h"
#include "vantage/v1/mission.pb.h"
#include "vantage/v1/scene.pb.h"

namespace vantage::cli {
namespace {

namespace v1 = ::vantage::v1;
using ::testing::AllOf;
using ::testing::HasSubstr;
using Json = nlohmann::json;

absl::Status Build(const std::vector<std::string>& sets,
                   google::protobuf::Message* out,
                   const std::string& file = "") {
  return BuildParams(file, sets, out);
}

TEST(ParseSetValue, TypesNumbersBooleansAndStrings) {
  EXPECT_EQ(ParseSetValue("5"), Json(5));
  EXPECT_TRUE(ParseSetValue("5").is_number_integer());
  EXPECT_EQ(ParseSetValue("-3"), Json(-3));
  EXPECT_EQ(ParseSetValue("2.5"), Json(2.5));
  EXPECT_EQ(ParseSetValue("1e3"), Json(1000.0));
  EXPECT_EQ(ParseSetValue("true"), Json(true));
  EXPECT_EQ(ParseSetValue("false"), Json(false));
  EXPECT_EQ(ParseSetValue("ga"), Json("ga"));
  EXPECT_EQ(ParseSetValue(""), Json(""));
  // Quotes force a string.
  EXPECT_EQ(ParseSetValue("\"5\""), Json("5"));
  EXPECT_EQ(ParseSetValue("True"), Json("True"));
}

TEST(BuildParams, SetsTypedFieldsAndPresence) {
  v1::RepairParams p;
  ASSERT_TRUE(Build({"gsd_m=0.02", "image_width_px=5472", "seed=7",
                     "return_to_takeoff=false", "max_iterations=100000"},
                    &p)
                  .ok());
  EXPECT_TRUE(p.has_gsd_m());
  EXPECT_DOUBLE_EQ(p.gsd_m(), 0.02);
  EXPECT_EQ(p.image_width_px(), 5472);
  EXPECT_EQ(p.seed(), 7u);
  ASSERT_TRUE(p.has_return_to_takeoff());
  EXPECT_FALSE(p.return_to_takeoff());
  EXPECT_EQ(p.max_iterations(), 100000);
  // Untouched optional fields stay unset, so the server's defaults apply.
  EXPECT_FALSE(p.has_cell_size_m());
  EXPECT_EQ(p.takeoff_size(), 0);
}

TEST(BuildParams, ClassListsTakeCommasArraysOrOneNumber) {
  v1::RepairParams p;
  ASSERT_TRUE(
      Build({"inclined_roof_classes=1,6", "detection_classes=6"}, &p).ok());
  EXPECT_THAT(p.inclined_roof_classes(), ::testing::ElementsAre(1, 6));
  EXPECT_THAT(p.detection_classes(), ::testing::ElementsAre(6));
  v1::RepairParams q;
  ASSERT_TRUE(Build({"inclined_roof_classes=[6, 17]"}, &q).ok());
  EXPECT_THAT(q.inclined_roof_classes(), ::testing::ElementsAre(6, 17));
  for (const char* bad :
       {"inclined_roof_classes=1,x", "inclined_roof_classes=1.5",
        "inclined_roof_classes=", "inclined_roof_classes=[true]"}) {
    v1::RepairParams r;
    const absl::Status s = Build({bad}, &r);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_THAT(std::string(s.message()), HasSubstr("list of integers")) << bad;
  }
}

TEST(BuildParams, IntegerForDoubleField) {
  v1::RouteParams p;
  ASSERT_TRUE(Build({"time_budget_s=5"}, &p).ok());
  EXPECT_DOUBLE_EQ(p.time_budget_s(), 5.0);
}

TEST(BuildParams, DottedKeysNest) {
  v1::RouteParams p;
  ASSERT_TRUE(
      Build({"takeoff.x=84900", "takeoff.y=447500.5", "takeoff.z=0"}, &p).ok());
  ASSERT_EQ(p.takeoff_size(), 1);
  EXPECT_DOUBLE_EQ(p.takeoff(0).x(), 84900);
  EXPECT_DOUBLE_EQ(p.takeoff(0).y(), 447500.5);
  EXPECT_DOUBLE_EQ(p.takeoff(0).z(), 0);
}

TEST(BuildParams, PointListsTakeTriplesSemicolonsOrArrays) {
  v1::RouteParams p;
  ASSERT_TRUE(Build({"takeoff=1,2,3;4,5,6"}, &p).ok());
  ASSERT_EQ(p.takeoff_size(), 2);
  EXPECT_DOUBLE_EQ(p.takeoff(1).y(), 5);
  v1::RouteParams q;
  ASSERT_TRUE(Build({"takeoff=[[1,2,3],[4,5,6],[7,8,9.5]]"}, &q).ok());
  ASSERT_EQ(q.takeoff_size(), 3);
  EXPECT_DOUBLE_EQ(q.takeoff(2).z(), 9.5);
  v1::RouteParams one;
  ASSERT_TRUE(Build({"takeoff=[84900, 447500, 0]"}, &one).ok());
  ASSERT_EQ(one.takeoff_size(), 1);
  EXPECT_DOUBLE_EQ(one.takeoff(0).x(), 84900);
  for (const char* bad : {"takeoff=1,2", "takeoff=1,2,3,4", "takeoff=1,2,x",
                          "takeoff=1,2,3;", "takeoff=[[1,2,3],[4,5]]",
                          "takeoff=[[1,2,3],\"a\"]", "takeoff=1e400,0,0"}) {
    v1::RouteParams r;
    const absl::Status s = Build({bad}, &r);
    if (std::string(bad) == "takeoff=1,2,3;") {
      EXPECT_TRUE(s.ok()) << bad;  // a trailing separator is harmless
      continue;
    }
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_THAT(std::string(s.message()), HasSubstr("takeoff")) << bad;
  }
}

TEST(BuildParams, NumberListsTakeCommasArraysOrOneNumber) {
  v1::RouteParams p;
  ASSERT_TRUE(Build({"range_m=900,700.5"}, &p).ok());
  EXPECT_THAT(p.range_m(), ::testing::ElementsAre(900, 700.5));
  v1::RouteParams q;
  ASSERT_TRUE(Build({"range_m=1200"}, &q).ok());
  EXPECT_THAT(q.range_m(), ::testing::ElementsAre(1200));
  for (const char* bad : {"range_m=1,x", "range_m=", "range_m=[true]"}) {
    v1::RouteParams r;
    const absl::Status s = Build({bad}, &r);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_THAT(std::string(s.message()), HasSubstr("list of numbers")) << bad;
  }
}

TEST(BuildParams, EnumsTakeTheLowercaseChoiceOrTheFullName) {
  v1::RepairParams p;
  ASSERT_TRUE(Build({"solver=ga", "detour_method=ompl"}, &p).ok());
  EXPECT_EQ(p.solver(), v1::SOLVER_GA);
  EXPECT_EQ(p.detour_method(), v1::DETOUR_METHOD_OMPL);
  v1::RouteParams r;
  ASSERT_TRUE(Build({"solver=SOLVER_DEFAULT"}, &r).ok());
  EXPECT_EQ(r.solver(), v1::SOLVER_DEFAULT);
  ASSERT_TRUE(Build({"solver=aco", "objective=min_sum"}, &r).ok());
  EXPECT_EQ(r.solver(), v1::SOLVER_ACO);
  EXPECT_EQ(r.objective(), v1::OBJECTIVE_MIN_SUM);
  ASSERT_TRUE(Build({"solver=GA"}, &r).ok());
  EXPECT_EQ(r.solver(), v1::SOLVER_GA);
}

TEST(BuildParams, UnknownKeyIsNamed) {
  v1::RouteParams p;
  const auto st = Build({"no_such_param=1"}, &p);
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(st.message()),
              AllOf(HasSubstr("unknown param 'no_such_param'"),
                    HasSubstr("RouteParams"), HasSubstr("time_budget_s")));
  const auto nested = Build({"takeoff.w=1"}, &p);
  EXPECT_THAT(std::string(nested.message()),
              AllOf(HasSubstr("'takeoff.w'"), HasSubstr("x, y, z")));
}

TEST(BuildParams, WrongTypesAreRejectedWithTheKey) {
  struct Case {
    std::string set;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {"gsd_m=abc", "param 'gsd_m' takes a number, got \"abc\""},
      {"gsd_m=true", "param 'gsd_m' takes a number"},
      {"image_width_px=1.5", "param 'image_width_px' takes an integer"},
      {"image_width_px=3000000000", "param 'image_width_px' takes an integer"},
      {"seed=-1", "param 'seed' takes a non-negative integer"},
      {"return_to_takeoff=1", "param 'return_to_takeoff' takes true or false"},
      {"solver=fast",
       "param 'solver' takes one of default, ga, aco, got \"fast\""},
      {"solver=unspecified", "param 'solver' takes one of default, ga, aco"},
      {"solver=2", "param 'solver' takes one of default, ga, aco"},
      {"takeoff=5", "param 'takeoff' takes points x,y,z"},
      {"takeoff.x=north", "param 'takeoff.x' takes a number"},
  };
  for (const auto& c : cases) {
    v1::RepairParams p;
    const auto st = Build({c.set}, &p);
    EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument) << c.set;
    EXPECT_THAT(std::string(st.message()), HasSubstr(c.expect)) << c.set;
  }
}

TEST(BuildParams, DuplicateAndConflictingKeys) {
  v1::RepairParams p;
  EXPECT_THAT(std::string(Build({"gsd_m=0.02", "gsd_m=0.03"}, &p).message()),
              HasSubstr("--set gsd_m given twice"));
  EXPECT_THAT(std::string(Build({"takeoff.x=1", "takeoff.x=2"}, &p).message()),
              HasSubstr("given twice"));
  EXPECT_THAT(std::string(Build({"takeoff=1", "takeoff.x=2"}, &p).message()),
              HasSubstr("conflicts"));
  EXPECT_THAT(std::string(Build({"takeoff.x=2", "takeoff=1"}, &p).message()),
              HasSubstr("conflicts"));
}

TEST(BuildParams, MalformedAssignments) {
  v1::RepairParams p;
  for (const std::string bad :
       {"gsd_m", "=5", "takeoff..x=1", ".x=1", "takeoff.=1"}) {
    const auto st = Build({bad}, &p);
    EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument) << bad;
  }
  EXPECT_THAT(std::string(Build({"gsd_m"}, &p).message()),
              HasSubstr("--set takes key=value, got 'gsd_m'"));
}

TEST(BuildParams, FileThenSetOverridesKeyByKey) {
  testing::TempDir dir;
  const std::string file = dir.File("p.json");
  std::ofstream(file) << R"({"gsd_m": 0.05, "solver": "ga",
                             "takeoff": {"x": 1, "y": 2}, "seed": 3.0,
                             "min_views": null})";
  v1::RepairParams p;
  ASSERT_TRUE(Build({"gsd_m=0.02", "takeoff.z=9"}, &p, file).ok());
  EXPECT_DOUBLE_EQ(p.gsd_m(), 0.02);
  EXPECT_EQ(p.solver(), v1::SOLVER_GA);
  ASSERT_EQ(p.takeoff_size(), 1);
  EXPECT_DOUBLE_EQ(p.takeoff(0).x(), 1);
  EXPECT_DOUBLE_EQ(p.takeoff(0).y(), 2);
  EXPECT_DOUBLE_EQ(p.takeoff(0).z(), 9);
  EXPECT_EQ(p.seed(), 3u);
  EXPECT_FALSE(p.has_min_views());
}

TEST(BuildParams, BadFiles) {
  testing::TempDir dir;
  v1::RepairParams p;
  EXPECT_EQ(Build({}, &p, dir.File("missing.json")).code(),
            absl::StatusCode::kNotFound);
  for (const std::string text : {"[1, 2]", "{\"gsd_m\": ", "not json", "5"}) {
    std::ofstream(dir.File("bad.json")) << text;
    EXPECT_EQ(Build({}, &p, dir.File("bad.json")).code(),
              absl::StatusCode::kInvalidArgument)
        << text;
  }
  std::ofstream(dir.File("unknown.json")) << R"({"takeoff": {"q": 1}})";
  EXPECT_THAT(std::string(Build({}, &p, dir.File("unknown.json")).message()),
              HasSubstr("'takeoff.q'"));
  std::ofstream(dir.File("scalar.json")) << R"({"takeoff": 3})";
  EXPECT_THAT(
      std::string(
          Build({"takeoff.x=1"}, &p, dir.File("scalar.json")).message()),
      HasSubstr("'takeoff' is not an object"));
}

TEST(ParseLabels, KeyValuePairsOnce) {
  std::map<std::string, std::string> labels;
  ASSERT_TRUE(
      ParseLabels({"order=wo-17", "site=delft", "empty="}, &labels).ok());
  EXPECT_EQ(labels.at("order"), "wo-17");
  EXPECT_EQ(labels.at("empty"), "");
  labels.clear();
  EXPECT_THAT(std::string(ParseLabels({"a=1", "a=2"}, &labels).message()),
              HasSubstr("--label a given twice"));
  labels.clear();
  EXPECT_EQ(ParseLabels({"novalue"}, &labels).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseLabels({"=x"}, &labels).code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(EnumChoice, SpellsValuesWithoutPrefix) {
  EXPECT_EQ(Choice(v1::JOB_STATE_SUCCEEDED), "succeeded");
  EXPECT_EQ(Choice(v1::JOB_TYPE_REPAIR), "repair");
  EXPECT_EQ(Choice(v1::SCENE_KIND_CITY_MODEL), "city_model");
  EXPECT_EQ(Choice(v1::WAYPOINT_ROLE_TAKEOFF), "takeoff");
  EXPECT_EQ(Choice(static_cast<v1::JobState>(99)), "");
  EXPECT_EQ(Choices<v1::Solver>(), "default, ga, aco");
  EXPECT_EQ(Choices<v1::MissionFormat>(),
            "json, csv, qgc_plan, mavlink_wpl, dji_wpml, litchi_csv, geojson, "
            "kml");
  EXPECT_EQ(ParseChoice<v1::MissionFormat>("qgc-plan"),
            v1::MISSION_FORMAT_QGC_PLAN);
}

TEST(EnumChoice, ParsesCliSpellings) {
  EXPECT_EQ(ParseChoice<v1::SceneKind>("city-model"),
            v1::SCENE_KIND_CITY_MODEL);
  EXPECT_EQ(ParseChoice<v1::SceneKind>("point_cloud"),
            v1::SCENE_KIND_POINT_CLOUD);
  EXPECT_EQ(ParseChoice<v1::JobState>("SUCCEEDED"), v1::JOB_STATE_SUCCEEDED);
  EXPECT_EQ(ParseChoice<v1::JobState>("job_state_failed"),
            v1::JOB_STATE_FAILED);
  EXPECT_EQ(ParseChoice<v1::JobType>("route"), v1::JOB_TYPE_ROUTE);
  EXPECT_EQ(ParseChoice<v1::JobType>("unspecified"), std::nullopt);
  EXPECT_EQ(ParseChoice<v1::JobType>("routes"), std::nullopt);
  EXPECT_EQ(ParseChoice<v1::JobType>(""), std::nullopt);
}

}  // namespace
}  // namespace vantage::cli

namespace vantage::cli {
namespace {

// Every field of `m` set to a value that is not its default: a distinct
// number per field, the last enum value, true, and two entries per list.
void SetEveryField(google::protobuf::Message* m) {
  using google::protobuf::FieldDescriptor;
  const auto* d = m->GetDescriptor();
  const auto* r = m->GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    const double x = 1.25 + i;
    for (int k = 0; k < (f->is_repeated() ? 2 : 1); ++k) {
      switch (f->cpp_type()) {
        case FieldDescriptor::CPPTYPE_DOUBLE:
          f->is_repeated() ? r->AddDouble(m, f, x + k) : r->SetDouble(m, f, x);
          break;
        case FieldDescriptor::CPPTYPE_INT32:
          f->is_repeated() ? r->AddInt32(m, f, i + k) : r->SetInt32(m, f, i);
          break;
        case FieldDescriptor::CPPTYPE_INT64:
          ASSERT_FALSE(f->is_repeated()) << f->name();
          r->SetInt64(m, f, (int64_t{1} << 40) + i);
          break;
        case FieldDescriptor::CPPTYPE_UINT64:
          ASSERT_FALSE(f->is_repeated()) << f->name();
          // Beyond 2^53: a JSON number that a double would round.
          r->SetUInt64(m, f, (uint64_t{1} << 60) + 7);
          break;
        case FieldDescriptor::CPPTYPE_BOOL:
          ASSERT_FALSE(f->is_repeated()) << f->name();
          r->SetBool(m, f, true);
          break;
        case FieldDescriptor::CPPTYPE_ENUM: {
          ASSERT_FALSE(f->is_repeated()) << f->name();
          const auto* e = f->enum_type();
          r->SetEnumValue(m, f, e->value(e->value_count() - 1)->number());
          break;
        }
        case FieldDescriptor::CPPTYPE_MESSAGE: {
          auto* sub =
              f->is_repeated() ? r->AddMessage(m, f) : r->MutableMessage(m, f);
          SetEveryField(sub);
          break;
        }
        default:
          FAIL() << "a params field of an unexpected type: " << f->name();
      }
    }
  }
}

TEST(ParamsToJson, JsonToParamsRebuildsEveryFieldOfEveryParamsMessage) {
  for (const auto* type :
       {v1::RouteParams::descriptor(), v1::RepairParams::descriptor(),
        v1::ReconstructParams::descriptor()}) {
    const auto* proto =
        google::protobuf::MessageFactory::generated_factory()->GetPrototype(
            type);
    std::unique_ptr<google::protobuf::Message> all(proto->New());
    SetEveryField(all.get());
    const Json j = ParamsToJson(*all);
    std::unique_ptr<google::protobuf::Message> back(proto->New());
    ASSERT_TRUE(JsonToParams(j, back.get()).ok()) << j.dump();
    EXPECT_EQ(back->SerializeAsString(), all->SerializeAsString())
        << type->name() << ": " << j.dump();
    // The same through text, as a client receives and sends it.
    std::unique_ptr<google::protobuf::Message> sent(proto->New());
    ASSERT_TRUE(JsonToParams(Json::parse(j.dump()), sent.get()).ok());
    EXPECT_EQ(sent->SerializeAsString(), all->SerializeAsString());
  }
}

TEST(ParamsToJson, OnlyTheFieldsThatAreSetInTheSpellingOfSet) {
  v1::RouteParams p;
  EXPECT_EQ(ParamsToJson(p), Json::object());
  p.set_uav_count(3);
  p.set_return_to_takeoff(false);  // optional: set, even when false
  p.set_solver(v1::SOLVER_GA);
  p.set_seed(18446744073709551615u);
  p.set_max_iterations(0);  // optional: set, even when 0
  auto* t = p.add_takeoff();
  t->set_x(84900);
  t->set_y(447500);
  p.add_range_m(900);
  EXPECT_EQ(
      ParamsToJson(p),
      Json::parse(R"({"takeoff": [{"x": 84900.0, "y": 447500.0, "z": 0.0}],
                            "return_to_takeoff": false, "seed": 18446744073709551615,
                            "max_iterations": 0, "solver": "ga", "uav_count": 3,
                            "range_m": [900.0]})"));
  v1::RouteParams back;
  ASSERT_TRUE(JsonToParams(ParamsToJson(p), &back).ok());
  EXPECT_EQ(back.SerializeAsString(), p.SerializeAsString());
  // An enum number the descriptor does not know is left out.
  v1::RouteParams odd;
  odd.GetReflection()->SetEnumValue(
      &odd, odd.GetDescriptor()->FindFieldByName("solver"), 99);
  EXPECT_EQ(ParamsToJson(odd), Json::object());
}

}  // namespace
}  // namespace vantage::cli
