#include "server/convert.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

namespace vantage::server {
namespace {

TEST(ToGrpc, MapsCodesAndKeepsMessages) {
  EXPECT_TRUE(ToGrpc(absl::OkStatus()).ok());
  const auto s = ToGrpc(absl::InvalidArgumentError("line 3: bad"));
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(s.error_message(), "line 3: bad");
  EXPECT_EQ(ToGrpc(absl::NotFoundError("x")).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(ToGrpc(absl::FailedPreconditionError("x")).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(ToGrpc(absl::ResourceExhaustedError("x")).error_code(),
            grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(ToGrpc(absl::DataLossError("x")).error_code(), grpc::StatusCode::DATA_LOSS);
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
  storage::EventRecord r{"job-1", 3, 1500, storage::kEventState,
                         storage::StateEventJson(storage::JobState::kRunning, 2, "go")};
  v1::JobEvent e;
  ASSERT_TRUE(ToProto(r, &e).ok());
  EXPECT_EQ(e.seq(), 3);
  EXPECT_EQ(e.state().state(), v1::RUNNING);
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
    EXPECT_EQ(v1::JobState_Name(JobStateToProto(s)), storage::JobStateName(s));
    EXPECT_EQ(*JobStateFromProto(JobStateToProto(s)), s);
  }
}

}  // namespace
}  // namespace vantage::server

namespace vantage::server {
namespace {

TEST(CheckFinite, NamesTheFieldWhenACoordinateIsNotFinite) {
  v1::Vec3 v;
  v.set_x(1);
  EXPECT_TRUE(CheckFinite(v, "takeoff").ok());
  v.set_z(std::nan(""));
  const absl::Status s = CheckFinite(v, "takeoff");
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(std::string(s.message()), "takeoff must have finite x, y, z");
}

}  // namespace
}  // namespace vantage::server
