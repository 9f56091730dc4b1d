#include "server/pipelines/registry.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "core/mission/fleet_missions.h"
#include "core/repair/repair_pipeline.h"
#include "server/params_mapper.h"

namespace vantage::server {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

std::string ReadProto(const std::string& rel) {
  std::ifstream in(std::string(VANTAGE_SOURCE_DIR) + "/proto/" + rel);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Registry, EveryJobTypeHasOneKindNamedAfterIt) {
  const auto* e = v1::JobType_descriptor();
  std::set<std::string> names;
  for (int i = 0; i < e->value_count(); ++i) {
    const auto type = static_cast<v1::JobType>(e->value(i)->number());
    if (type == v1::JOB_TYPE_UNSPECIFIED) continue;
    auto kind = FindJobKind(type);
    ASSERT_TRUE(kind.ok()) << e->value(i)->name();
    EXPECT_EQ((*kind)->name, EnumChoiceName("JobType", e->value(i)->name()));
    EXPECT_EQ(FindJobKind((*kind)->name), *kind);
    EXPECT_TRUE(names.insert((*kind)->name).second);
    EXPECT_FALSE((*kind)->roles.empty());
    EXPECT_TRUE((*kind)->run);
  }
  EXPECT_EQ(names.size(), JobKinds().size());
  EXPECT_EQ(FindJobKind("nope"), nullptr);
}

// A district repair's tiles (docs/district.md) are an internal kind: every
// worker finds it by name, clients cannot name it (no JobType of its own),
// it is not described, and a tile job shows the repair params it shares.
TEST(Registry, RepairTileIsInternal) {
  const JobKind* tile = FindJobKind("repair_tile");
  ASSERT_NE(tile, nullptr);
  ASSERT_EQ(InternalJobKinds().size(), 1u);
  EXPECT_EQ(&InternalJobKinds()[0], tile);
  for (const JobKind& k : JobKinds()) EXPECT_NE(k.name, "repair_tile");
  EXPECT_EQ((*FindJobKind(v1::JOB_TYPE_REPAIR))->name, "repair");
  EXPECT_EQ(tile->params_message, v1::RepairParams::descriptor());
  EXPECT_TRUE(tile->run);
  EXPECT_THAT(JobTypesMarkdown(), ::testing::Not(HasSubstr("repair_tile")));
  v1::Job job;
  ASSERT_TRUE(SetJobParams(*tile, "{\"tileSizeM\": 250}", &job).ok());
  EXPECT_EQ(job.repair().tile_size_m(), 250);
}

TEST(Registry, UnknownTypeNamesTheKnownOnes) {
  for (const auto t :
       {v1::JOB_TYPE_UNSPECIFIED, static_cast<v1::JobType>(99)}) {
    const auto k = FindJobKind(t);
    ASSERT_FALSE(k.ok());
    EXPECT_EQ(k.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(k.status().message()), HasSubstr("JOB_TYPE_ROUTE"));
    EXPECT_EQ(params::FieldViolations(k.status()).at(0).first, "type");
  }
}

// The params message and the core table list the same fields, the Job and
// SubmitJobRequest oneofs have a field named after every kind, and a
// message with every field set maps without a type mismatch.
TEST(Registry, ParamsMessagesAndCoreTablesAgree) {
  for (const JobKind& k : JobKinds()) {
    SCOPED_TRACE(k.name);
    std::set<std::string> table, proto;
    for (const auto& p : k.params) table.insert(p.name);
    for (int i = 0; i < k.params_message->field_count(); ++i)
      proto.insert(k.params_message->field(i)->name());
    EXPECT_EQ(table, proto);
    const auto* submit =
        v1::SubmitJobRequest::descriptor()->FindFieldByName(k.name);
    ASSERT_NE(submit, nullptr);
    EXPECT_EQ(submit->message_type(), k.params_message);
    const auto* job = v1::Job::descriptor()->FindFieldByName(k.name);
    ASSERT_NE(job, nullptr);
    EXPECT_EQ(job->message_type(), k.params_message);
    const auto* result = v1::JobResult::descriptor()->FindFieldByName(k.name);
    EXPECT_NE(result, nullptr) << "JobResult needs a '" << k.name << "' result";
  }
}

// Every default written in the .proto comments ("// ... [0.02]") is the
// core default: the comments are documentation, the table is the truth.
TEST(Registry, DocumentedProtoDefaultsEqualCoreDefaults) {
  const std::string proto = ReadProto("vantage/v1/job.proto");
  for (const JobKind& k : JobKinds()) {
    SCOPED_TRACE(k.name);
    const std::string head = "message " + k.params_message->name() + " {";
    const auto start = proto.find(head);
    ASSERT_NE(start, std::string::npos);
    const auto end = proto.find("\n}", start);
    std::istringstream body(proto.substr(start, end - start));
    std::map<std::string, std::string> documented;
    const std::regex field(
        R"(^\s*(?:optional\s+|repeated\s+)?\w+\s+(\w+)\s*=\s*\d+;\s*//.*\[([^\]]+)\]\s*$)");
    std::string line;
    while (std::getline(body, line)) {
      std::smatch m;
      if (std::regex_match(line, m, field)) documented[m[1]] = m[2];
    }
    for (const auto& p : k.params) {
      if (p.type == params::ParamType::kVec3) continue;  // optional, no default
      const auto it = documented.find(p.name);
      ASSERT_NE(it, documented.end())
          << p.name << " has no [default] in its proto comment";
      const std::string want = p.DefaultText();
      char* endp = nullptr;
      const double doc = std::strtod(it->second.c_str(), &endp);
      if (endp != it->second.c_str() && *endp == '\0' &&
          p.type != params::ParamType::kEnum &&
          p.type != params::ParamType::kBool &&
          p.type != params::ParamType::kClassList) {
        EXPECT_DOUBLE_EQ(doc, p.default_value) << p.name;
      } else {
        EXPECT_EQ(it->second, want) << p.name;
      }
    }
  }
}

TEST(ParamsFromProto, ClassListsReplaceTheDefaultAndAreRangeChecked) {
  v1::RepairParams p;
  auto d = ParamsFromProto<repair::RepairParams>(p);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_EQ(d->inclined.point_classes, (std::vector<uint8_t>{6}));
  p.add_inclined_roof_classes(1);
  p.add_inclined_roof_classes(6);
  p.add_detection_classes(6);
  p.add_detection_classes(17);
  auto o = ParamsFromProto<repair::RepairParams>(p);
  ASSERT_TRUE(o.ok()) << o.status();
  EXPECT_EQ(o->inclined.point_classes, (std::vector<uint8_t>{1, 6}));
  EXPECT_EQ(o->detection.point_classes, (std::vector<uint8_t>{6, 17}));
  p.add_inclined_roof_classes(256);
  auto bad = ParamsFromProto<repair::RepairParams>(p);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(params::FieldViolations(bad.status()),
              ::testing::Contains(::testing::Pair(
                  "inclined_roof_classes", ::testing::HasSubstr("0-255"))));
}

TEST(ParamsFromProto, MapsEnumsUnitsAndNamesBadFields) {
  v1::RepairParams p;
  p.set_solver(v1::SOLVER_GA);
  p.set_detour_method(v1::DETOUR_METHOD_OMPL);
  p.set_focal_length_mm(24);
  p.set_max_observation_angle_deg(60);
  p.set_seed(0);  // 0 is a seed, not "unset"
  p.add_takeoff()->set_x(1);
  auto o = ParamsFromProto<repair::RepairParams>(p);
  ASSERT_TRUE(o.ok()) << o.status();
  EXPECT_EQ(o->routing.solver, routing::FleetSolver::kGa);
  EXPECT_EQ(o->detour_method, repair::RepairParams::DetourMethod::kOmpl);
  EXPECT_DOUBLE_EQ(o->camera.focal_length_m, 0.024);
  EXPECT_NEAR(o->visibility.max_observation_angle_rad, M_PI / 3, 1e-12);
  EXPECT_EQ(o->routing.seed, 0u);
  ASSERT_EQ(o->routing.takeoff.size(), 1u);
  EXPECT_EQ(o->routing.takeoff[0].x(), 1);
  EXPECT_EQ(o->surface.poisson_depth, 8);  // the default
  EXPECT_EQ(o->detection.cell_size_m, 0.5);

  p.set_gsd_m(-1);
  p.set_start_overlap(0.9);
  p.set_max_overlap(0.8);
  const auto bad = ParamsFromProto<repair::RepairParams>(p);
  ASSERT_FALSE(bad.ok());
  std::set<std::string> fields;
  for (const auto& [f, what] : params::FieldViolations(bad.status()))
    fields.insert(f);
  EXPECT_TRUE(fields.contains("gsd_m"));
  EXPECT_TRUE(fields.contains("start_overlap"));
}

TEST(ParamsFromProto, RouteTimeBudgetZeroIsAValueAndOutOfRange) {
  v1::RouteParams p;
  p.set_time_budget_s(0);
  const auto o = ParamsFromProto<mission::FleetRouteParams>(p);
  ASSERT_FALSE(o.ok());
  EXPECT_EQ(params::FieldViolations(o.status()).at(0).first, "time_budget_s");
  p.clear_time_budget_s();
  EXPECT_DOUBLE_EQ(
      ParamsFromProto<mission::FleetRouteParams>(p)->routing.time_budget_s,
      5.0);
}

storage::SceneRecord Scene(const std::string& id, storage::SceneKind kind,
                           const std::string& format,
                           const std::string& crs = "EPSG:7415") {
  storage::SceneRecord s;
  s.id = id;
  s.kind = kind;
  s.format = format;
  s.crs = crs;
  return s;
}

TEST(AssignSceneRoles, OrdersByRoleWhateverTheSubmittedOrder) {
  const JobKind& repair = **FindJobKind(v1::JOB_TYPE_REPAIR);
  auto r = AssignSceneRoles(
      repair, {Scene("cloud", storage::SceneKind::kPointCloud, "las"),
               Scene("city", storage::SceneKind::kCityModel, "cityjson")});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ((*r)[0].id, "city");
  EXPECT_EQ((*r)[1].id, "cloud");
}

TEST(AssignSceneRoles, RefusesMissingRolesWrongKindsFormatsAndCrs) {
  const JobKind& repair = **FindJobKind(v1::JOB_TYPE_REPAIR);
  const JobKind& route = **FindJobKind(v1::JOB_TYPE_ROUTE);
  const auto missing = AssignSceneRoles(
      repair, {Scene("city", storage::SceneKind::kCityModel, "cityjson")});
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(missing.status().message()),
              HasSubstr("point_cloud"));
  const auto kind =
      AssignSceneRoles(route, {Scene("m", storage::SceneKind::kMesh, "obj")});
  EXPECT_EQ(kind.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(kind.status().message()),
              HasSubstr("no waypoints scene"));
  const auto two_cities = AssignSceneRoles(
      repair, {Scene("a", storage::SceneKind::kCityModel, "cityjson"),
               Scene("b", storage::SceneKind::kCityModel, "cityjson")});
  EXPECT_EQ(two_cities.status().code(), absl::StatusCode::kFailedPrecondition);
  const auto obj_cloud = AssignSceneRoles(
      repair, {Scene("city", storage::SceneKind::kCityModel, "cityjson"),
               Scene("cloud", storage::SceneKind::kPointCloud, "obj")});
  EXPECT_EQ(obj_cloud.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(obj_cloud.status().message()),
              HasSubstr("las, laz, ply, pcd"));
  // LAZ point clouds are read (core/io/laz_decoder.h).
  EXPECT_TRUE(
      AssignSceneRoles(
          repair, {Scene("city", storage::SceneKind::kCityModel, "cityjson"),
                   Scene("cloud", storage::SceneKind::kPointCloud, "laz")})
          .ok());
  // No transformation between a local frame and RD New + NAP: refused,
  // naming both.
  const auto crs = AssignSceneRoles(
      repair,
      {Scene("city", storage::SceneKind::kCityModel, "cityjson"),
       Scene("cloud", storage::SceneKind::kPointCloud, "las", "LOCAL")});
  EXPECT_EQ(crs.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(crs.status().message()),
              AllOf(HasSubstr("LOCAL"), HasSubstr("EPSG:7415"),
                    HasSubstr("no transformation")));
  const auto local_city = AssignSceneRoles(
      repair,
      {Scene("city", storage::SceneKind::kCityModel, "cityjson", "LOCAL"),
       Scene("cloud", storage::SceneKind::kPointCloud, "las", "EPSG:28992")});
  EXPECT_EQ(local_city.status().code(), absl::StatusCode::kFailedPrecondition);
  // Two stated vertical datums that differ (NAP vs DVR90): heights would
  // mix.
  const auto heights = AssignSceneRoles(
      repair,
      {Scene("city", storage::SceneKind::kCityModel, "cityjson"),
       Scene("cloud", storage::SceneKind::kPointCloud, "las", "EPSG:7416")});
  EXPECT_EQ(heights.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(heights.status().message()),
              HasSubstr("vertical datums differ"));
}

TEST(AssignSceneRoles, AnOptionalRoleMayBeLeftOutOrTakeAnyOfItsKinds) {
  const JobKind& route = **FindJobKind(v1::JOB_TYPE_ROUTE);
  const auto wp = Scene("wp", storage::SceneKind::kWaypoints, "csv");
  EXPECT_EQ(AssignSceneRoles(route, {wp})->size(), 1u);
  for (const auto& ob :
       {Scene("ob", storage::SceneKind::kMesh, "obj"),
        Scene("ob", storage::SceneKind::kPointCloud, "laz"),
        Scene("ob", storage::SceneKind::kCityModel, "cityjson")}) {
    // Either order: roles decide, not positions.
    const auto r = AssignSceneRoles(route, {ob, wp});
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_EQ(r->size(), 2u);
    EXPECT_EQ((*r)[0].id, "wp");
    EXPECT_EQ((*r)[1].id, "ob");
  }
  const auto two_wp = AssignSceneRoles(
      route, {wp, Scene("wp2", storage::SceneKind::kWaypoints, "csv")});
  EXPECT_EQ(two_wp.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(two_wp.status().message()),
              HasSubstr("'wp2' (waypoints) fits no role"));
  const auto three =
      AssignSceneRoles(route, {wp, Scene("a", storage::SceneKind::kMesh, "obj"),
                               Scene("b", storage::SceneKind::kMesh, "obj")});
  EXPECT_EQ(three.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(three.status().message()), HasSubstr("1 to 2"));
  const auto ply_mesh = AssignSceneRoles(
      route, {wp, Scene("m", storage::SceneKind::kMesh, "ply")});
  EXPECT_EQ(ply_mesh.status().code(), absl::StatusCode::kFailedPrecondition);
  // An obstacle scene in a CRS the waypoints' cannot be related to.
  const auto local = AssignSceneRoles(
      route, {wp, Scene("m", storage::SceneKind::kMesh, "obj", "LOCAL")});
  EXPECT_EQ(local.status().code(), absl::StatusCode::kFailedPrecondition);
}

// The municipal pair (AHN in RD New, 3D BAG in RD New + NAP) and any pair
// PROJ transforms between are accepted; so is LOCAL with LOCAL.
TEST(AssignSceneRoles, AcceptsCrsPairsThatAgreeOrTransform) {
  const JobKind& repair = **FindJobKind(v1::JOB_TYPE_REPAIR);
  for (const auto& [city, cloud] :
       std::vector<std::pair<std::string, std::string>>{
           {"EPSG:7415", "EPSG:28992"},
           {"EPSG:28992", "EPSG:7415"},
           {"EPSG:7415", "EPSG:25831"},  // ETRS89 / UTM 31N
           {"EPSG:7415", "EPSG:4326"},
           {"LOCAL", "LOCAL"}}) {
    const auto r = AssignSceneRoles(
        repair,
        {Scene("city", storage::SceneKind::kCityModel, "cityjson", city),
         Scene("cloud", storage::SceneKind::kPointCloud, "las", cloud)});
    EXPECT_TRUE(r.ok()) << city << " + " << cloud << ": " << r.status();
  }
}

TEST(SubmittedParams, DefaultsWhenUnsetAndRefusesAnotherTypesParams) {
  const JobKind& route = **FindJobKind(v1::JOB_TYPE_ROUTE);
  v1::SubmitJobRequest req;
  auto p = SubmittedParams(req, route);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ((*p)->GetDescriptor(), v1::RouteParams::descriptor());
  req.mutable_repair()->set_gsd_m(0.01);
  const auto wrong = SubmittedParams(req, route);
  EXPECT_EQ(wrong.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(params::FieldViolations(wrong.status()).at(0).first, "repair");
}

TEST(Describe, ListsRolesAndParamsFromTheTables) {
  v1::JobTypeDescription d;
  Describe(**FindJobKind(v1::JOB_TYPE_REPAIR), &d);
  EXPECT_EQ(d.name(), "repair");
  ASSERT_EQ(d.scene_roles_size(), 2);
  EXPECT_EQ(d.scene_roles(1).kind(), v1::SCENE_KIND_POINT_CLOUD);
  bool gsd = false, solver = false;
  for (const auto& p : d.params()) {
    if (p.name() == "gsd_m") {
      gsd = true;
      EXPECT_EQ(p.unit(), "m");
      EXPECT_EQ(p.default_value(), "0.02");
      EXPECT_EQ(p.range(), "[0.001, 1]");
      EXPECT_FALSE(p.description().empty());
    }
    if (p.name() == "solver") {
      solver = true;
      EXPECT_EQ(p.type(), "enum");
      EXPECT_THAT(p.choices(), ::testing::ElementsAre("default", "ga", "aco"));
    }
  }
  EXPECT_TRUE(gsd && solver);
}

TEST(Describe, ListsTheStagesInOrderWithWeightsSummingToOne) {
  v1::JobTypeDescription d;
  const JobKind& route = **FindJobKind(v1::JOB_TYPE_ROUTE);
  Describe(route, &d);
  ASSERT_EQ(d.stages_size(), static_cast<int>(route.stages.size()));
  ASSERT_EQ(d.stage_weights_size(), d.stages_size());
  double sum = 0;
  for (int i = 0; i < d.stages_size(); ++i) {
    EXPECT_EQ(d.stages(i), route.stages[static_cast<size_t>(i)].name);
    EXPECT_GT(d.stage_weights(i), 0);
    sum += d.stage_weights(i);
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_EQ(d.stages(0), "load");
}

TEST(OverallProgress, WeightsOfTheStagesBeforePlusTheFractionOfThisOne) {
  JobKind k;
  k.stages = {{"load", 1}, {"solve", 6}, {"write", 1}};
  OverallProgress o(k);
  EXPECT_DOUBLE_EQ(o.Report("load", 0.0), 0.0);
  EXPECT_DOUBLE_EQ(o.Report("load", 1.0), 1.0 / 8);
  EXPECT_DOUBLE_EQ(o.Report("solve", 0.0), 1.0 / 8);
  EXPECT_DOUBLE_EQ(o.Report("solve", 0.5), 4.0 / 8);
  // Fractions out of [0, 1] (or not numbers) are clamped; lower ones hold.
  EXPECT_DOUBLE_EQ(o.Report("solve", -1.0), 4.0 / 8);
  EXPECT_DOUBLE_EQ(o.Report("solve", std::nan("")), 4.0 / 8);
  EXPECT_DOUBLE_EQ(o.Report("solve", 7.0), 7.0 / 8);
  // An earlier stage or one the kind does not list holds it.
  EXPECT_DOUBLE_EQ(o.Report("load", 0.5), 7.0 / 8);
  EXPECT_DOUBLE_EQ(o.Report("mystery", 0.9), 7.0 / 8);
  EXPECT_DOUBLE_EQ(o.Report("write", 0.0), 7.0 / 8);
  // Below 1 while running, however far the last stage is.
  EXPECT_DOUBLE_EQ(o.Report("write", 1.0), kMaxRunningOverall);
  EXPECT_DOUBLE_EQ(o.value(), kMaxRunningOverall);
}

TEST(OverallProgress, ASkippedStageGivesItsShareToTheStagesAfterIt) {
  JobKind k;
  k.stages = {{"load", 2}, {"obstacles", 4}, {"route", 3}, {"mission", 1}};
  OverallProgress o(k);
  EXPECT_DOUBLE_EQ(o.Report("load", 1.0), 0.2);
  // No obstacles: route and mission share the remaining 0.8 as 3 : 1, so
  // route starts where load ended instead of jumping to 0.6.
  EXPECT_DOUBLE_EQ(o.Report("route", 0.0), 0.2);
  EXPECT_DOUBLE_EQ(o.Report("route", 0.5), 0.2 + 0.8 * 0.75 * 0.5);
  EXPECT_DOUBLE_EQ(o.Report("route", 1.0), 0.8);
  // A stage left early (mission at 0.5 then nothing) leaves the rest to
  // the job's end; starting at a later stage is the same rule.
  OverallProgress late(k);
  EXPECT_DOUBLE_EQ(late.Report("route", 0.5), 0.5 * 3.0 / 4);
  EXPECT_DOUBLE_EQ(late.Report("mission", 0.0), 0.375);
  EXPECT_NEAR(late.Report("mission", 1.0), kMaxRunningOverall, 1e-12);
  OverallProgress none(JobKind{});
  EXPECT_EQ(none.Report("load", 0.5), 0.0);
}

// docs/job-types.md is generated from the tables; it must not drift.
TEST(JobTypesMarkdown, DocsFileIsUpToDate) {
  std::ifstream in(std::string(VANTAGE_SOURCE_DIR) + "/docs/job-types.md");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), JobTypesMarkdown())
      << "regenerate: build/server/vantaged --print-job-types-markdown > "
         "docs/job-types.md";
}

}  // namespace
}  // namespace vantage::server

namespace vantage::server {
namespace {

TEST(ParamsFromProto, PointAndNumberListsMapPerDrone) {
  v1::RouteParams p;
  p.set_uav_count(2);
  auto* a = p.add_takeoff();
  a->set_x(1);
  a->set_y(2);
  a->set_z(3);
  auto* b = p.add_takeoff();
  b->set_x(4);
  p.add_range_m(900);
  p.add_range_m(700);
  auto o = ParamsFromProto<mission::FleetRouteParams>(p);
  ASSERT_TRUE(o.ok()) << o.status();
  ASSERT_EQ(o->routing.takeoff.size(), 2u);
  EXPECT_EQ(o->routing.takeoff[0], Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(o->routing.takeoff[1], Eigen::Vector3d(4, 0, 0));
  EXPECT_EQ(o->routing.range_m, (std::vector<double>{900, 700}));
  // Unset lists keep the defaults: no takeoff, unlimited range.
  auto d = ParamsFromProto<mission::FleetRouteParams>(v1::RouteParams());
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_TRUE(d->routing.takeoff.empty());
  EXPECT_TRUE(std::isinf(d->routing.RangeOf(0)));
  // Three ranges for two drones, and a list longer than any fleet.
  p.add_range_m(800);
  auto bad = ParamsFromProto<mission::FleetRouteParams>(p);
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(params::FieldViolations(bad.status()),
              ::testing::Contains(::testing::Pair(
                  "range_m", ::testing::HasSubstr("one per drone (2)"))));
  v1::RouteParams huge;
  for (int i = 0; i <= kMaxListParam; ++i) huge.add_range_m(1);
  auto h = ParamsFromProto<mission::FleetRouteParams>(huge);
  ASSERT_FALSE(h.ok());
  EXPECT_THAT(std::string(h.status().message()),
              ::testing::HasSubstr("at most"));
}

}  // namespace
}  // namespace vantage::server
