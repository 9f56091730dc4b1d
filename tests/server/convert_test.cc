#include "server/convert.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "core/common/params.h"
#include "core/common/status_reason.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace vantage::server {
namespace {

TEST(ToGrpc, MapsCodesAndKeepsMessages) {
  EXPECT_TRUE(ToGrpc(absl::OkStatus()).ok());
  const auto s = ToGrpc(absl::InvalidArgumentError("line 3: bad"));
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(s.error_message(), "line 3: bad");
  EXPECT_EQ(ToGrpc(absl::NotFoundError("x")).error_code(),
            grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(ToGrpc(absl::FailedPreconditionError("x")).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(ToGrpc(absl::ResourceExhaustedError("x")).error_code(),
            grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(ToGrpc(absl::DataLossError("x")).error_code(),
            grpc::StatusCode::DATA_LOSS);
}

TEST(Json, RoundTripsParamsAndRejectsUnknownFields) {
  v1::RouteParams p;
  p.set_time_budget_s(2.5);
  p.set_return_to_takeoff(false);
  const std::string json = ToJson(p);
  EXPECT_EQ(json, "{\"return_to_takeoff\":false,\"time_budget_s\":2.5}");
  v1::RouteParams back;
  ASSERT_TRUE(FromJson(json, &back).ok());
  EXPECT_TRUE(back.has_return_to_takeoff());
  EXPECT_FALSE(FromJson("{\"nope\":1}", &back).ok());
}

TEST(EventToProto, ParsesEveryKind) {
  storage::EventRecord r{
      "job-1", 3, 1500, storage::kEventState,
      storage::StateEventJson(storage::JobState::kRunning, 2, "go")};
  v1::JobEvent e;
  ASSERT_TRUE(ToProto(r, &e).ok());
  EXPECT_EQ(e.seq(), 3);
  EXPECT_EQ(e.state().state(), v1::JOB_STATE_RUNNING);
  EXPECT_EQ(e.state().attempt(), 2);
  EXPECT_EQ(e.time().seconds(), 1);
  EXPECT_EQ(e.time().nanos(), 500000000);
  r.kind = "bogus";
  EXPECT_FALSE(ToProto(r, &e).ok());
}

TEST(JobStates, MatchTheStoredValues) {
  for (auto s : {storage::JobState::kQueued, storage::JobState::kRunning,
                 storage::JobState::kSucceeded, storage::JobState::kFailed,
                 storage::JobState::kCancelled}) {
    EXPECT_EQ(v1::JobState_Name(JobStateToProto(s)),
              "JOB_STATE_" + std::string(storage::JobStateName(s)));
    EXPECT_EQ(*JobStateFromProto(JobStateToProto(s)), s);
  }
}

}  // namespace
}  // namespace vantage::server

namespace vantage::server {
namespace {

google::rpc::Status Details(const grpc::Status& s) {
  google::rpc::Status d;
  EXPECT_TRUE(d.ParseFromString(s.error_details()));
  return d;
}

TEST(ToGrpc, CarriesErrorInfoAndBadRequestDetails) {
  const grpc::Status s =
      ToGrpc(params::FieldError("gsd_m", "must be in [0.001, 1] m, got -1"));
  const google::rpc::Status d = Details(s);
  EXPECT_EQ(d.code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_EQ(d.message(), s.error_message());
  ASSERT_EQ(d.details_size(), 2);
  google::rpc::ErrorInfo info;
  ASSERT_TRUE(d.details(0).UnpackTo(&info));
  EXPECT_EQ(info.domain(), "vantage.v1");
  EXPECT_EQ(info.reason(), "INVALID_ARGUMENT");
  google::rpc::BadRequest bad;
  ASSERT_TRUE(d.details(1).UnpackTo(&bad));
  ASSERT_EQ(bad.field_violations_size(), 1);
  EXPECT_EQ(bad.field_violations(0).field(), "gsd_m");
  EXPECT_EQ(bad.field_violations(0).description(),
            "must be in [0.001, 1] m, got -1");
}

TEST(ToGrpc, UsesTheStableReasonWhenOneIsSet) {
  const google::rpc::Status d = Details(ToGrpc(
      WithReason(absl::AlreadyExistsError("x"), "IDEMPOTENCY_KEY_REUSED")));
  ASSERT_EQ(d.details_size(), 1);
  google::rpc::ErrorInfo info;
  ASSERT_TRUE(d.details(0).UnpackTo(&info));
  EXPECT_EQ(info.reason(), "IDEMPOTENCY_KEY_REUSED");
}

}  // namespace
}  // namespace vantage::server

namespace vantage::server {
namespace {

// Every API format maps by name to the core format and back; UNSPECIFIED
// is JSON; a number the API does not define is INVALID_ARGUMENT.
TEST(SceneKind, MapsEveryProtoValueBothWaysAndNamesIt) {
  // Every SceneKind the proto declares (UNSPECIFIED aside) maps to a
  // storage kind with the same number and back, and has a CLI-style name.
  const auto* desc = v1::SceneKind_descriptor();
  for (int i = 0; i < desc->value_count(); ++i) {
    const auto value = static_cast<v1::SceneKind>(desc->value(i)->number());
    SCOPED_TRACE(desc->value(i)->name());
    if (value == v1::SCENE_KIND_UNSPECIFIED) {
      EXPECT_FALSE(SceneKindFromProto(value).ok());
      continue;
    }
    const auto kind = SceneKindFromProto(value);
    ASSERT_TRUE(kind.ok()) << kind.status();
    EXPECT_EQ(static_cast<int>(*kind), static_cast<int>(value));
    EXPECT_EQ(SceneKindToProto(*kind), value);
    EXPECT_NE(SceneKindName(*kind), "unknown");
  }
  EXPECT_EQ(SceneKindName(storage::SceneKind::kCameras), "cameras");
  EXPECT_EQ(*SceneKindFromProto(v1::SCENE_KIND_CAMERAS),
            storage::SceneKind::kCameras);
  EXPECT_FALSE(SceneKindFromProto(static_cast<v1::SceneKind>(99)).ok());
}

TEST(MissionFormat, MapsEveryProtoValueByName) {
  const google::protobuf::EnumDescriptor* d = v1::MissionFormat_descriptor();
  ASSERT_EQ(d->value_count(), 9);
  for (int i = 0; i < d->value_count(); ++i) {
    const auto p = static_cast<v1::MissionFormat>(d->value(i)->number());
    auto f = MissionFormatFromProto(p);
    ASSERT_TRUE(f.ok()) << d->value(i)->name();
    if (p == v1::MISSION_FORMAT_UNSPECIFIED) {
      EXPECT_EQ(*f, mission::MissionFormat::kJson);
      continue;
    }
    EXPECT_EQ(MissionFormatToProto(*f), p) << d->value(i)->name();
  }
  EXPECT_EQ(*MissionFormatFromProto(v1::MISSION_FORMAT_QGC_PLAN),
            mission::MissionFormat::kQgcPlan);
  EXPECT_EQ(*MissionFormatFromProto(v1::MISSION_FORMAT_LITCHI_CSV),
            mission::MissionFormat::kLitchiCsv);
  for (const mission::MissionFormat f : mission::kAllMissionFormats)
    EXPECT_NE(MissionFormatToProto(f), v1::MISSION_FORMAT_UNSPECIFIED);
  const auto bad = MissionFormatFromProto(static_cast<v1::MissionFormat>(77));
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(ExportOptions, MapsEnumsAndRejectsUnknownNumbers) {
  v1::ExportMissionRequest r;
  auto o = ExportOptionsFromProto(r);
  ASSERT_TRUE(o.ok());
  EXPECT_EQ(o->firmware, mission::ExportOptions::Firmware::kPx4);
  EXPECT_EQ(o->dji_height_mode,
            mission::ExportOptions::DjiHeightMode::kRelativeToStartPoint);
  r.set_firmware(v1::MISSION_FIRMWARE_ARDUPILOT);
  r.set_gimbal_command(v1::GIMBAL_COMMAND_MANAGER);
  r.set_dji_height_mode(v1::DJI_HEIGHT_MODE_EGM96);
  o = ExportOptionsFromProto(r);
  ASSERT_TRUE(o.ok());
  EXPECT_EQ(o->firmware, mission::ExportOptions::Firmware::kArduPilot);
  EXPECT_EQ(o->gimbal_command,
            mission::ExportOptions::GimbalCommand::kGimbalManager);
  EXPECT_EQ(o->dji_height_mode, mission::ExportOptions::DjiHeightMode::kEgm96);
  r.set_gimbal_command(static_cast<v1::GimbalCommand>(5));
  const auto bad = ExportOptionsFromProto(r);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(bad.status().message()),
              ::testing::HasSubstr("gimbal"));
}

TEST(MissionToProto, CarriesTheIssue8Fields) {
  mission::Mission m;
  m.crs = "EPSG:7415";
  m.sortie_count = 2;
  m.amsl_datum = "NAP";
  m.flight_time_s = 12;
  m.home.position = {1, 2, 3};
  m.home.source = mission::HomeSource::kFirstWaypointGround;
  m.home.heights.ellipsoidal_m = 46;
  mission::MissionWaypoint w;
  w.true_heading_rad = 0.5;
  w.sortie = 1;
  w.eta_s = 7;
  w.hold_s = 2;
  w.heights.relative_to_home_m = 4;
  w.heights.amsl_m = 7;
  m.waypoints.push_back(w);
  v1::Mission p;
  ToProto(m, &p);
  EXPECT_EQ(p.sortie_count(), 2);
  EXPECT_EQ(p.amsl_datum(), "NAP");
  EXPECT_EQ(p.flight_time_s(), 12);
  EXPECT_EQ(p.home().source(), v1::HOME_SOURCE_FIRST_WAYPOINT_GROUND);
  EXPECT_EQ(p.home().position().z(), 3);
  EXPECT_TRUE(p.home().heights().has_ellipsoidal_m());
  EXPECT_FALSE(p.home().heights().has_amsl_m());
  EXPECT_NEAR(p.waypoints(0).true_heading_deg(), 0.5 * 180 / M_PI, 1e-12);
  EXPECT_EQ(p.waypoints(0).sortie(), 1);
  EXPECT_EQ(p.waypoints(0).eta_s(), 7);
  EXPECT_EQ(p.waypoints(0).hold_s(), 2);
  EXPECT_EQ(p.waypoints(0).heights().amsl_m(), 7);
  EXPECT_FALSE(p.waypoints(0).heights().has_ellipsoidal_m());
}

}  // namespace
}  // namespace vantage::server
