#include "clients/cli/call.h"

#include <gtest/gtest.h>

#include <thread>

#include "clients/cli/paging.h"
#include "vantage/v1/job.pb.h"

namespace vantage::cli {
namespace {

using namespace std::chrono_literals;

bool WaitFired(const IdleWatchdog& w, std::chrono::milliseconds limit) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (!w.fired() && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(5ms);
  }
  return w.fired();
}

TEST(IdleWatchdog, FiresAfterSilenceAndExplainsTheCancel) {
  grpc::ClientContext call;
  IdleWatchdog w(&call, 50ms);
  ASSERT_TRUE(WaitFired(w, 5s));
  const grpc::Status st =
      w.Explain(grpc::Status(grpc::StatusCode::CANCELLED, "Cancelled"));
  EXPECT_EQ(st.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  // A server error is not the watchdog's doing.
  EXPECT_EQ(
      w.Explain(grpc::Status(grpc::StatusCode::NOT_FOUND, "x")).error_code(),
      grpc::StatusCode::NOT_FOUND);
}

TEST(IdleWatchdog, TouchKeepsAStreamAlive) {
  grpc::ClientContext call;
  IdleWatchdog w(&call, 500ms);
  // Longer in total than the idle limit, never idle that long.
  for (int i = 0; i < 80; ++i) {
    std::this_thread::sleep_for(10ms);
    w.Touch();
  }
  EXPECT_FALSE(w.fired());
  EXPECT_EQ(
      w.Explain(grpc::Status(grpc::StatusCode::CANCELLED, "c")).error_code(),
      grpc::StatusCode::CANCELLED);
}

TEST(IdleWatchdog, DestroyedBeforeFiringStopsItsThread) {
  grpc::ClientContext call;
  { IdleWatchdog w(&call, std::chrono::hours(1)); }
  SUCCEED();
}

grpc::Status Page(const std::vector<std::string>& tokens,
                  const std::string& token, vantage::v1::ListJobsResponse* r,
                  std::vector<std::string>* asked) {
  asked->push_back(token);
  const size_t i = asked->size() - 1;
  r->add_jobs()->set_id("job-" + std::to_string(i));
  if (i < tokens.size()) r->set_next_page_token(tokens[i]);
  return grpc::Status::OK;
}

TEST(ForEachPage, FollowsTokensToTheLastPage) {
  std::vector<std::string> asked;
  std::vector<std::string> ids;
  const auto st = ForEachPage<vantage::v1::ListJobsResponse>(
      [&](const std::string& t, vantage::v1::ListJobsResponse* r) {
        return Page({"p1", "p2"}, t, r, &asked);
      },
      [&](const vantage::v1::ListJobsResponse& r) {
        ids.push_back(r.jobs(0).id());
      });
  ASSERT_TRUE(st.ok());
  EXPECT_EQ(asked, (std::vector<std::string>{"", "p1", "p2"}));
  EXPECT_EQ(ids, (std::vector<std::string>{"job-0", "job-1", "job-2"}));
}

TEST(ForEachPage, StopsOnARepeatedTokenAndOnErrors) {
  std::vector<std::string> asked;
  const auto loop = ForEachPage<vantage::v1::ListJobsResponse>(
      [&](const std::string& t, vantage::v1::ListJobsResponse* r) {
        return Page({"same", "same", "same"}, t, r, &asked);
      },
      [](const vantage::v1::ListJobsResponse&) {});
  EXPECT_EQ(loop.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_EQ(asked.size(), 2u);
  int pages = 0;
  const auto failed = ForEachPage<vantage::v1::ListJobsResponse>(
      [](const std::string&, vantage::v1::ListJobsResponse*) {
        return grpc::Status(grpc::StatusCode::UNAVAILABLE, "down");
      },
      [&](const vantage::v1::ListJobsResponse&) { ++pages; });
  EXPECT_EQ(failed.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(pages, 0);
}

}  // namespace
}  // namespace vantage::cli
