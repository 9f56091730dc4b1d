// The `vantage` CLI against a real vantaged: ids on the last line, exit
// codes of `job watch`, --set params, errors.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "tests/integration/client.h"
#include "tests/integration/daemon.h"
#include "tests/support/temp_dir.h"

namespace vantage::testing {
namespace {

using ::testing::HasSubstr;

struct CliRun {
  int code = -1;
  std::string out;
};

CliRun Cli(const std::string& server, const std::string& args) {
  const std::string cmd = "VANTAGE_SERVER=" + server + " " + VANTAGE_CLI_PATH + " " + args + " 2>&1";
  CliRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) r.out.append(buf, n);
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string LastLine(const std::string& s) {
  std::string t = s;
  while (!t.empty() && t.back() == '\n') t.pop_back();
  return t.substr(t.rfind('\n') + 1);
}

TEST(Cli, WalkThrough) {
  TempDir dir;
  Daemon d(dir.File("data"));
  ASSERT_TRUE(d.Start()) << d.Log();
  const std::string srv = d.address();
  EXPECT_EQ(Cli(srv, "health").code, 0);

  CliRun up = Cli(srv, "scene upload --kind waypoints --crs EPSG:7415 " +
                        RepoFile("data/demo/delft_roof_waypoints.csv"));
  ASSERT_EQ(up.code, 0) << up.out;
  const std::string scene = LastLine(up.out);
  EXPECT_EQ(scene.rfind("scn-", 0), 0u) << up.out;

  CliRun sub = Cli(srv, "job submit --type route --scene " + scene +
                         " --set time_budget_s=5 --set max_iterations=500 --set takeoff.x=84900"
                         " --set takeoff.y=447500 --set takeoff.z=0");
  ASSERT_EQ(sub.code, 0) << sub.out;
  const std::string job = LastLine(sub.out);
  CliRun watch = Cli(srv, "job watch " + job);
  EXPECT_EQ(watch.code, 0) << watch.out;
  EXPECT_THAT(watch.out, HasSubstr("state SUCCEEDED"));

  CliRun get = Cli(srv, "mission get " + job + " --json");
  ASSERT_EQ(get.code, 0) << get.out;
  const auto m = nlohmann::json::parse(get.out);
  ASSERT_EQ(m["waypoints"].size(), 162u);
  EXPECT_EQ(m["waypoints"][0]["role"], "TAKEOFF");
  EXPECT_TRUE(m["waypoints"][1]["position"].contains("x"));

  CliRun exp = Cli(srv, "mission export " + job + " --format csv --out-dir " + dir.File("out"));
  EXPECT_EQ(exp.code, 0) << exp.out;
  EXPECT_TRUE(std::filesystem::exists(dir.File("out") + "/" + job + "-uav0.csv"));

  CliRun params = Cli(srv, "job get " + job + " --json");
  const auto j = nlohmann::json::parse(params.out);
  EXPECT_EQ(j["route"]["time_budget_s"], 5);
  EXPECT_EQ(j["route"]["takeoff"]["x"], 84900);

  // Cancelled job -> exit 2.
  std::string big = RandomWaypointsCsv(3000, 2);
  std::ofstream(dir.File("big.csv")) << big;
  const std::string big_scene =
      LastLine(Cli(srv, "scene upload --kind waypoints --crs EPSG:28992 " + dir.File("big.csv")).out);
  const std::string long_job = LastLine(
      Cli(srv, "job submit --type route --scene " + big_scene +
                   " --set time_budget_s=60 --set max_iterations=1000000000").out);
  std::thread canceller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(800));
    Cli(srv, "job cancel " + long_job);
  });
  CliRun cancelled = Cli(srv, "job watch " + long_job);
  canceller.join();
  EXPECT_EQ(cancelled.code, 2) << cancelled.out;

  // Errors print the server's message and exit non-zero.
  CliRun bad = Cli(srv, "job submit --type route --scene scn-nope");
  EXPECT_NE(bad.code, 0);
  EXPECT_THAT(bad.out, HasSubstr("no scene 'scn-nope'"));
  CliRun badset = Cli(srv, "job submit --type route --scene " + scene + " --set no_such_param=1");
  EXPECT_NE(badset.code, 0);
  EXPECT_THAT(badset.out, HasSubstr("no_such_param"));
  CliRun list = Cli(srv, "job list --state succeeded");
  EXPECT_EQ(list.code, 0);
  EXPECT_THAT(list.out, HasSubstr(job));
  EXPECT_EQ(Cli("127.0.0.1:1", "--timeout 2 health").code, 3);
}

}  // namespace
}  // namespace vantage::testing
