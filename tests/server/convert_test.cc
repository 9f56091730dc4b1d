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
