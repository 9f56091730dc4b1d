#include "clients/cli/errors.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clients/cli/context.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace vantage::cli {
namespace {

using Json = nlohmann::json;

// A status as vantaged sends it: google.rpc.Status serialized into the
// grpc-status-details-bin trailer.
grpc::Status BadParams() {
  google::rpc::Status rich;
  rich.set_code(static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  rich.set_message("bad params for route");
  google::rpc::BadRequest bad;
  auto* v = bad.add_field_violations();
  v->set_field("route.time_budget_s");
  v->set_description("must be in (0, 3600], got 0");
  v = bad.add_field_violations();
  v->set_field("route.takeoff.x");
  v->set_description("must be finite");
  rich.add_details()->PackFrom(bad);
  google::rpc::ErrorInfo info;
  info.set_reason("INVALID_PARAMS");
  info.set_domain("vantage.v1");
  rich.add_details()->PackFrom(info);
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, rich.message(),
                      rich.SerializeAsString());
}

TEST(DecodeStatus, ReadsBadRequestAndErrorInfo) {
  const ErrorReport r = DecodeStatus(BadParams());
  EXPECT_EQ(r.code, "INVALID_ARGUMENT");
  EXPECT_EQ(r.message, "bad params for route");
  EXPECT_EQ(r.reason, "INVALID_PARAMS");
  EXPECT_EQ(r.domain, "vantage.v1");
  ASSERT_EQ(r.field_violations.size(), 2u);
  EXPECT_EQ(r.field_violations[1].field, "route.takeoff.x");
}

TEST(FormatErrorText, CodeNameMessageViolationsReason) {
  EXPECT_EQ(FormatErrorText(DecodeStatus(BadParams())),
            "INVALID_ARGUMENT: bad params for route\n"
            "  route.time_budget_s: must be in (0, 3600], got 0\n"
            "  route.takeoff.x: must be finite\n"
            "  reason: INVALID_PARAMS");
  EXPECT_EQ(FormatErrorText(DecodeStatus(
                grpc::Status(grpc::StatusCode::NOT_FOUND, "no job 'job-x'"))),
            "NOT_FOUND: no job 'job-x'");
}

TEST(FormatErrorJson, OneObjectWithDetails) {
  EXPECT_EQ(FormatErrorJson(DecodeStatus(BadParams())), Json::parse(R"({
              "code": "INVALID_ARGUMENT",
              "message": "bad params for route",
              "reason": "INVALID_PARAMS",
              "domain": "vantage.v1",
              "field_violations": [
                {"field": "route.time_budget_s",
                 "description": "must be in (0, 3600], got 0"},
                {"field": "route.takeoff.x", "description": "must be finite"}
              ]})"));
  EXPECT_EQ(FormatErrorJson(DecodeStatus(
                grpc::Status(grpc::StatusCode::UNAVAILABLE, "connect failed"))),
            Json::parse(R"({"code": "UNAVAILABLE",
                            "message": "connect failed"})"));
}

TEST(DecodeStatus, IgnoresUnparsableOrForeignDetails) {
  const ErrorReport garbage = DecodeStatus(grpc::Status(
      grpc::StatusCode::INTERNAL, "boom", std::string("\xff\xff\x01", 3)));
  EXPECT_EQ(FormatErrorText(garbage), "INTERNAL: boom");
  google::rpc::Status rich;
  rich.add_details()->PackFrom(google::rpc::Status());
  const ErrorReport foreign = DecodeStatus(grpc::Status(
      grpc::StatusCode::INTERNAL, "boom", rich.SerializeAsString()));
  EXPECT_EQ(FormatErrorText(foreign), "INTERNAL: boom");
}

TEST(ExitCodeFor, RetryableCodesAreThree) {
  EXPECT_EQ(ExitCodeFor(grpc::StatusCode::OK), kExitOk);
  EXPECT_EQ(ExitCodeFor(grpc::StatusCode::UNAVAILABLE), kExitUnavailable);
  EXPECT_EQ(ExitCodeFor(grpc::StatusCode::DEADLINE_EXCEEDED), kExitUnavailable);
  EXPECT_EQ(ExitCodeFor(grpc::StatusCode::NOT_FOUND), kExitError);
  EXPECT_EQ(ExitCodeFor(grpc::StatusCode::INVALID_ARGUMENT), kExitError);
}

TEST(StatusCodeName, AllCanonicalCodes) {
  EXPECT_EQ(StatusCodeName(grpc::StatusCode::FAILED_PRECONDITION),
            "FAILED_PRECONDITION");
  EXPECT_EQ(StatusCodeName(grpc::StatusCode::UNAUTHENTICATED),
            "UNAUTHENTICATED");
  EXPECT_EQ(StatusCodeName(static_cast<grpc::StatusCode>(42)), "CODE_42");
}

TEST(ContextFail, JsonErrorIsOneObjectOnStderr) {
  Context ctx;
  ctx.mutable_flags().json = true;
  ::testing::internal::CaptureStderr();
  const int rc = ctx.Fail(BadParams());
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(rc, kExitError);
  ASSERT_EQ(err.find('\n'), err.size() - 1) << err;
  const Json j = Json::parse(err);
  EXPECT_EQ(j["code"], "INVALID_ARGUMENT");
  EXPECT_EQ(j["field_violations"].size(), 2u);
}

TEST(ContextFail, TextAndExitCodes) {
  Context ctx;
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(ctx.Fail(grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, "slow")),
            kExitUnavailable);
  EXPECT_EQ(ctx.FailLocal(absl::NotFoundError("cannot open x.csv")),
            kExitError);
  EXPECT_EQ(ctx.Usage("--uav takes a UAV index"), kExitUsage);
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_THAT(err, ::testing::HasSubstr("DEADLINE_EXCEEDED: slow\n"));
  EXPECT_THAT(err, ::testing::HasSubstr("NOT_FOUND: cannot open x.csv\n"));
  EXPECT_THAT(err, ::testing::HasSubstr("error: --uav takes a UAV index\n"));
}

TEST(ContextUsage, JsonHasUsageReason) {
  Context ctx;
  ctx.mutable_flags().json = true;
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(ctx.Usage("ID is required"), kExitUsage);
  EXPECT_EQ(Json::parse(::testing::internal::GetCapturedStderr()),
            Json::parse(R"({"code": "INVALID_ARGUMENT",
                            "message": "ID is required", "reason": "USAGE"})"));
}

}  // namespace
}  // namespace vantage::cli
