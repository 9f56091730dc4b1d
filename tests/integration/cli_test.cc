// The `vantage` CLI against a real vantaged: ids on the last line, exit
// codes (0/1/2/3/64), --json output and errors, --set params, labels, job
// types, server info, delete, downloads.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "tests/integration/cli_runner.h"
#include "tests/integration/client.h"
#include "tests/integration/daemon.h"
#include "tests/support/temp_dir.h"

namespace vantage::testing {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using Json = nlohmann::json;

// One vantaged for the suite, with a waypoint scene and a route job that
// SUCCEEDED.
class CliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::make_unique<TempDir>();
    daemon_ = std::make_unique<Daemon>(dir_->File("data"));
    ASSERT_TRUE(daemon_->Start()) << daemon_->Log();
    const CliRun up =
        Cli(srv(), "scene upload --kind waypoints --crs EPSG:7415 " +
                       RepoFile("data/demo/delft_roof_waypoints.csv"));
    ASSERT_EQ(up.code, 0) << up.all();
    scene_ = LastLine(up.out);
    const CliRun sub = Cli(
        srv(), "job submit --type route --scene " + scene_ +
                   " --set time_budget_s=5 --set max_iterations=500"
                   " --set takeoff.x=84900 --set takeoff.y=447500"
                   " --set takeoff.z=0 --label order=wo-17 --label site=delft");
    ASSERT_EQ(sub.code, 0) << sub.all();
    job_ = LastLine(sub.out);
    watch_ = Cli(srv(), "job watch " + job_);
    ASSERT_EQ(watch_.code, 0) << watch_.all();
  }
  static void TearDownTestSuite() {
    daemon_.reset();
    dir_.reset();
  }
  static std::string srv() { return daemon_->address(); }

  static std::unique_ptr<TempDir> dir_;
  static std::unique_ptr<Daemon> daemon_;
  static std::string scene_;
  static std::string job_;
  static CliRun watch_;
};

std::unique_ptr<TempDir> CliTest::dir_;
std::unique_ptr<Daemon> CliTest::daemon_;
std::string CliTest::scene_;
std::string CliTest::job_;
CliRun CliTest::watch_;

TEST_F(CliTest, WalkThrough) {
  EXPECT_EQ(Cli(srv(), "health").code, 0);
  EXPECT_EQ(scene_.rfind("scn-", 0), 0u) << scene_;
  EXPECT_THAT(watch_.out, HasSubstr("state succeeded"));

  const CliRun get = Cli(srv(), "mission get " + job_ + " --json");
  ASSERT_EQ(get.code, 0) << get.all();
  const auto m = Json::parse(get.out);
  ASSERT_EQ(m["waypoints"].size(), 164u);
  EXPECT_EQ(m["waypoints"][0]["role"], "WAYPOINT_ROLE_TAKEOFF");
  EXPECT_TRUE(m["waypoints"][1]["position"].contains("x"));
  const CliRun text = Cli(srv(), "mission get " + job_);
  ASSERT_EQ(text.code, 0) << text.all();
  EXPECT_THAT(text.out, HasSubstr(" takeoff "));

  const CliRun exp =
      Cli(srv(), "mission export " + job_ + " --format csv --out-dir " +
                     dir_->File("out"));
  EXPECT_EQ(exp.code, 0) << exp.all();
  const std::string csv =
      dir_->File("out") + "/" + job_ + ".uav0.csv";  // issue 8 name
  ASSERT_TRUE(std::filesystem::exists(csv)) << exp.all();
  EXPECT_THAT(ReadFile(csv), HasSubstr("x"));
  // Nothing but the finished file is left in the directory.
  EXPECT_EQ(
      std::distance(std::filesystem::directory_iterator(dir_->File("out")),
                    std::filesystem::directory_iterator()),
      1);

  const CliRun params = Cli(srv(), "job get " + job_ + " --json");
  ASSERT_EQ(params.code, 0) << params.all();
  const auto j = Json::parse(params.out);
  EXPECT_EQ(j["route"]["time_budget_s"], 5);
  EXPECT_EQ(j["route"]["takeoff"][0]["x"], 84900);
  EXPECT_EQ(j["labels"]["order"], "wo-17");

  const CliRun human = Cli(srv(), "job get " + job_);
  ASSERT_EQ(human.code, 0) << human.all();
  EXPECT_THAT(human.out, HasSubstr("succeeded"));
  EXPECT_THAT(human.out, HasSubstr("route "));
  EXPECT_THAT(human.out, HasSubstr("order=wo-17"));

  const CliRun list = Cli(srv(), "job list --state succeeded");
  EXPECT_EQ(list.code, 0) << list.all();
  EXPECT_THAT(list.out, HasSubstr(job_));
}

TEST_F(CliTest, ExportDefaultsToJsonAndAllUavs) {
  const std::string out = dir_->File("all");
  const CliRun exp =
      Cli(srv(), "mission export " + job_ + " --uav all --out-dir " + out);
  ASSERT_EQ(exp.code, 0) << exp.all();
  const std::string file = out + "/" + job_ + ".uav0.json";  // issue 8 name
  ASSERT_TRUE(std::filesystem::exists(file)) << exp.all();
  const auto mission = Json::parse(ReadFile(file));
  EXPECT_EQ(mission["waypoints"].size(), 164u);

  const CliRun js = Cli(
      srv(), "--json mission export " + job_ + " --uav all --out-dir " + out);
  ASSERT_EQ(js.code, 0) << js.all();
  const auto written = Json::parse(js.out);
  ASSERT_EQ(written.size(), 1u);
  EXPECT_EQ(written[0]["uav_index"], 0);
  EXPECT_GT(written[0]["bytes"].get<int64_t>(), 0);

  const CliRun to_stdout =
      Cli(srv(), "mission export " + job_ + " --format csv -o -");
  ASSERT_EQ(to_stdout.code, 0) << to_stdout.all();
  EXPECT_EQ(std::count(to_stdout.out.begin(), to_stdout.out.end(), '\n'), 165);
}

// Issue 8: every format by its API name, JOB.uavK.EXT names, export options
// checked before any call.
TEST_F(CliTest, ExportsGisFormatsAndChecksOptions) {
  const std::string out = dir_->File("gis");
  for (const char* f : {"geojson", "kml"}) {
    const CliRun exp =
        Cli(srv(), "mission export " + job_ + " --uav all --format " + f +
                       " --out-dir " + out);
    ASSERT_EQ(exp.code, 0) << exp.all();
    EXPECT_TRUE(std::filesystem::exists(out + "/" + job_ + ".uav0." + f))
        << exp.all();
  }
  const std::string one = dir_->File("one.kml");
  const CliRun o = Cli(
      srv(), "mission export " + job_ + " --format kml --uav 0 --out " + one);
  ASSERT_EQ(o.code, 0) << o.all();
  EXPECT_THAT(ReadFile(one), HasSubstr("<kml"));
  const CliRun bad =
      Cli(srv(), "mission export " + job_ + " --format kml --firmware apm");
  EXPECT_EQ(bad.code, 64) << bad.all();  // kExitUsage
  EXPECT_THAT(bad.err, HasSubstr("--firmware must be one of px4, ardupilot"));
  const CliRun fmt_bad = Cli(srv(), "mission export " + job_ + " --format kmz");
  EXPECT_EQ(fmt_bad.code, 64) << fmt_bad.all();
  EXPECT_THAT(fmt_bad.err, HasSubstr("qgc-plan"));
  const CliRun get = Cli(srv(), "mission get " + job_ + " --uav 0 --json");
  ASSERT_EQ(get.code, 0) << get.all();
  const auto m = Json::parse(get.out);
  EXPECT_EQ(m["home"]["source"], "HOME_SOURCE_TAKEOFF_PARAM");
  EXPECT_TRUE(m["waypoints"][1].contains("trueHeadingDeg") ||
              m["waypoints"][1].contains("true_heading_deg"));
}

TEST_F(CliTest, ArtifactStreamsToFile) {
  const CliRun get = Cli(srv(), "--json job get " + job_);
  ASSERT_EQ(get.code, 0) << get.all();
  const auto job = Json::parse(get.out);
  ASSERT_TRUE(job.contains("artifacts")) << get.out;
  ASSERT_FALSE(job["artifacts"].empty());
  const std::string name = job["artifacts"][0]["name"];
  const std::string path = dir_->File("artifact.bin");
  const CliRun art =
      Cli(srv(), "job artifact " + job_ + " " + name + " -o " + path);
  ASSERT_EQ(art.code, 0) << art.all();
  EXPECT_EQ(static_cast<int64_t>(std::filesystem::file_size(path)),
            std::stoll(job["artifacts"][0]["size_bytes"].get<std::string>()));
  // An unknown artifact fails and leaves no file behind.
  const std::string missing = dir_->File("missing.bin");
  const CliRun bad =
      Cli(srv(), "job artifact " + job_ + " no-such-artifact -o " + missing);
  EXPECT_EQ(bad.code, 1) << bad.all();
  EXPECT_THAT(bad.err, HasSubstr("NOT_FOUND: "));
  EXPECT_FALSE(std::filesystem::exists(missing));
}

TEST_F(CliTest, WatchOfAFinishedJobExitsWithItsState) {
  // No events after this seq: the exit code comes from the job itself.
  const CliRun w = Cli(srv(), "job watch " + job_ + " --after-seq 1000000");
  EXPECT_EQ(w.code, 0) << w.all();
  EXPECT_THAT(w.out, HasSubstr("succeeded"));
  const CliRun js =
      Cli(srv(), "--json job watch " + job_ + " --after-seq 1000000");
  EXPECT_EQ(js.code, 0) << js.all();
}

TEST_F(CliTest, CancelledJobExitsTwo) {
  std::ofstream(dir_->File("big.csv")) << RandomWaypointsCsv(3000, 2);
  const CliRun up =
      Cli(srv(), "scene upload --kind waypoints --crs EPSG:28992 " +
                     dir_->File("big.csv"));
  ASSERT_EQ(up.code, 0) << up.all();
  const CliRun sub =
      Cli(srv(), "job submit --type route --scene " + LastLine(up.out) +
                     " --set time_budget_s=60"
                     " --set max_iterations=1000000000");
  ASSERT_EQ(sub.code, 0) << sub.all();
  const std::string long_job = LastLine(sub.out);
  std::thread canceller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(800));
    Cli(srv(), "job cancel " + long_job);
  });
  const CliRun cancelled = Cli(srv(), "job watch " + long_job);
  canceller.join();
  EXPECT_EQ(cancelled.code, 2) << cancelled.all();
  const CliRun again =
      Cli(srv(), "job watch " + long_job + " --after-seq 1000000");
  EXPECT_EQ(again.code, 2) << again.all();

  // A cancelled job can be deleted; then it is gone.
  const CliRun del = Cli(srv(), "job delete " + long_job);
  EXPECT_EQ(del.code, 0) << del.all();
  EXPECT_THAT(del.out, HasSubstr("deleted " + long_job));
  const CliRun gone = Cli(srv(), "job get " + long_job);
  EXPECT_EQ(gone.code, 1) << gone.all();
  EXPECT_THAT(gone.err, HasSubstr("NOT_FOUND: "));
}

TEST_F(CliTest, DeleteJob) {
  const CliRun sub = Cli(srv(), "job submit --type route --scene " + scene_ +
                                    " --set max_iterations=100 --watch");
  ASSERT_EQ(sub.code, 0) << sub.all();
  // --watch prints the id on the line after "submitted ...", then events.
  std::string job;
  std::istringstream lines(sub.out);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("job-", 0) == 0) {
      job = line;
      break;
    }
  }
  ASSERT_FALSE(job.empty()) << sub.out;
  const CliRun del = Cli(srv(), "--json job delete " + job);
  ASSERT_EQ(del.code, 0) << del.all();
  EXPECT_EQ(Json::parse(del.out)["deleted"], true);
  EXPECT_EQ(Cli(srv(), "job get " + job).code, 1);
  const CliRun unknown = Cli(srv(), "job delete job-nope");
  EXPECT_EQ(unknown.code, 1);
  EXPECT_THAT(unknown.err, HasSubstr("NOT_FOUND: "));
}

TEST_F(CliTest, ExitCodes) {
  // 1: an error from the server.
  const CliRun missing = Cli(srv(), "job submit --type route --scene scn-nope");
  EXPECT_EQ(missing.code, 1) << missing.all();
  EXPECT_THAT(missing.err, HasSubstr("NOT_FOUND: "));
  EXPECT_THAT(missing.err, HasSubstr("scn-nope"));
  EXPECT_THAT(missing.err, Not(HasSubstr("error: 5")));
  // 3: nothing listens there.
  EXPECT_EQ(Cli("127.0.0.1:1", "--timeout 2 health").code, 3);
  EXPECT_EQ(Cli("127.0.0.1:1", "--timeout 2 job list").code, 3);
  // 64: the command line is wrong, before any call.
  for (const std::string bad :
       {"", "bogus", "job", "job submit --scene x", "job get",
        "--timeout -1 health", "job list --state nope",
        "mission export j --uav x", "mission export j --format xml",
        "job submit --type route --scene x --set no_such_param=1",
        "job submit --type route --scene x --set time_budget_s=abc",
        "job submit --type route --scene x --set seed=1 --set seed=2",
        "job submit --type nope --scene x",
        "scene upload --kind rock "
        "--crs LOCAL x.csv"}) {
    const CliRun r = Cli(srv(), bad);
    EXPECT_EQ(r.code, 64) << bad << "\n" << r.all();
  }
  const CliRun unknown = Cli(srv(), "job submit --type route --scene " +
                                        scene_ + " --set no_such_param=1");
  EXPECT_THAT(unknown.err, HasSubstr("no_such_param"));
  // 0: help and version.
  EXPECT_EQ(Cli(srv(), "--help").code, 0);
  const CliRun version = Cli(srv(), "--version");
  EXPECT_EQ(version.code, 0);
  EXPECT_EQ(version.out.rfind("vantage ", 0), 0u) << version.out;
  const CliRun help = Cli(srv(), "--help");
  EXPECT_THAT(help.out, HasSubstr("VANTAGE_SERVER"));
  EXPECT_THAT(help.out, HasSubstr("64"));
}

TEST_F(CliTest, JsonErrorsAreOneObjectOnStderr) {
  const CliRun r = Cli(srv(), "--json job get job-nope");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(r.out.empty()) << r.out;
  const auto e = Json::parse(r.err);
  EXPECT_EQ(e["code"], "NOT_FOUND");
  EXPECT_FALSE(e["message"].get<std::string>().empty());

  // The server's BadRequest names the bad field.
  const CliRun bad = Cli(srv(), "--json job submit --type route --scene " +
                                    scene_ + " --set time_budget_s=0");
  EXPECT_EQ(bad.code, 1) << bad.all();
  const auto b = Json::parse(bad.err);
  EXPECT_EQ(b["code"], "INVALID_ARGUMENT");
  ASSERT_TRUE(b.contains("field_violations")) << bad.err;
  bool named = false;
  for (const auto& v : b["field_violations"]) {
    named = named || v["field"].get<std::string>().find("time_budget_s") !=
                         std::string::npos;
  }
  EXPECT_TRUE(named) << bad.err;
  EXPECT_TRUE(b.contains("reason")) << bad.err;
  // The same as text: one line per violation, then the reason.
  const CliRun text = Cli(srv(), "job submit --type route --scene " + scene_ +
                                     " --set time_budget_s=0");
  EXPECT_THAT(text.err, HasSubstr("INVALID_ARGUMENT: "));
  EXPECT_THAT(text.err, HasSubstr("time_budget_s: "));
  EXPECT_THAT(text.err, HasSubstr("\n  reason: "));

  // Usage errors too, with --json anywhere on the line.
  const CliRun usage = Cli(srv(), "job get --json");
  EXPECT_EQ(usage.code, 64);
  EXPECT_EQ(Json::parse(usage.err)["reason"], "USAGE");
  const CliRun down = Cli("127.0.0.1:1", "--json --timeout 2 server info");
  EXPECT_EQ(down.code, 3);
  EXPECT_EQ(Json::parse(down.err)["code"], "UNAVAILABLE");
}

TEST_F(CliTest, LabelsFilterJobList) {
  const CliRun match =
      Cli(srv(),
          "--json job list --type route --label order=wo-17 --label "
          "site=delft");
  ASSERT_EQ(match.code, 0) << match.all();
  const auto jobs = Json::parse(match.out);
  ASSERT_EQ(jobs.size(), 1u) << match.out;
  EXPECT_EQ(jobs[0]["id"], job_);
  const CliRun other = Cli(srv(), "--json job list --label order=wo-18");
  ASSERT_EQ(other.code, 0) << other.all();
  EXPECT_TRUE(Json::parse(other.out).empty());
  const CliRun repair = Cli(srv(), "--json job list --type repair");
  ASSERT_EQ(repair.code, 0) << repair.all();
  EXPECT_TRUE(Json::parse(repair.out).empty());
  // Comma lists: any of the states / types.
  for (const char* q : {"--state failed,succeeded --type repair,route",
                        "--state failed --state succeeded"}) {
    const CliRun any = Cli(srv(), std::string("--json job list ") + q);
    ASSERT_EQ(any.code, 0) << any.all();
    bool found = false;
    for (const auto& j : Json::parse(any.out)) found |= j["id"] == job_;
    EXPECT_TRUE(found) << q << ": " << any.out;
  }
  const CliRun none = Cli(srv(), "--json job list --state failed,cancelled");
  ASSERT_EQ(none.code, 0) << none.all();
  for (const auto& j : Json::parse(none.out)) EXPECT_NE(j["id"], job_);
  EXPECT_EQ(Cli(srv(), "job list --state succeeded,nope").code, 64);
}

TEST_F(CliTest, JobTypes) {
  const CliRun text = Cli(srv(), "job types");
  ASSERT_EQ(text.code, 0) << text.all();
  EXPECT_THAT(text.out, HasSubstr("route"));
  EXPECT_THAT(text.out, HasSubstr("repair"));
  EXPECT_THAT(text.out, HasSubstr("time_budget_s"));
  EXPECT_THAT(text.out, HasSubstr("gsd_m"));

  const CliRun js = Cli(srv(), "--json job types");
  ASSERT_EQ(js.code, 0) << js.all();
  const auto types = Json::parse(js.out)["job_types"];
  ASSERT_GE(types.size(), 2u);
  bool saw_budget = false;
  for (const auto& t : types) {
    EXPECT_FALSE(t["scene_roles"].empty()) << t.dump();
    if (t["name"] != "route") continue;
    for (const auto& p : t["params"]) {
      if (p["name"] == "time_budget_s") {
        saw_budget = true;
        EXPECT_EQ(p["type"], "double");
        EXPECT_EQ(p["unit"], "s");
      }
    }
  }
  EXPECT_TRUE(saw_budget) << js.out;

  const CliRun one = Cli(srv(), "--json job types repair");
  ASSERT_EQ(one.code, 0) << one.all();
  EXPECT_EQ(Json::parse(one.out)["job_types"].size(), 1u);
  EXPECT_EQ(Cli(srv(), "job types nope").code, 64);
}

TEST_F(CliTest, ServerInfo) {
  const CliRun js = Cli(srv(), "--json server info");
  ASSERT_EQ(js.code, 0) << js.all();
  const auto info = Json::parse(js.out);
  EXPECT_FALSE(info["version"].get<std::string>().empty());
  EXPECT_EQ(info["api_version"], "vantage.v1");
  EXPECT_THAT(info["job_types"].dump(), HasSubstr("JOB_TYPE_ROUTE"));
  EXPECT_GT(std::stoll(info["limits"]["max_upload_bytes"].get<std::string>()),
            0);
  const CliRun text = Cli(srv(), "server info");
  ASSERT_EQ(text.code, 0) << text.all();
  EXPECT_THAT(text.out, HasSubstr("vantaged "));
  EXPECT_THAT(text.out, HasSubstr("route"));
}

TEST_F(CliTest, UploadIsIdempotentWithAKey) {
  const std::string file = RepoFile("data/demo/delft_roof_waypoints.csv");
  const std::string args =
      "--json scene upload --kind waypoints --crs EPSG:7415 "
      "--idempotency-key cli-test-key-1 " +
      file;
  const CliRun first = Cli(srv(), args);
  ASSERT_EQ(first.code, 0) << first.all();
  const CliRun second = Cli(srv(), args);
  ASSERT_EQ(second.code, 0) << second.all();
  const auto a = Json::parse(first.out);
  EXPECT_EQ(a["id"], Json::parse(second.out)["id"]);
  EXPECT_EQ(std::stoll(a["size_bytes"].get<std::string>()),
            static_cast<int64_t>(std::filesystem::file_size(file)));
  // Without a key every invocation stores its own scene.
  const CliRun third = Cli(srv(),
                           "scene upload --kind waypoints --crs "
                           "EPSG:7415 " +
                               file);
  ASSERT_EQ(third.code, 0) << third.all();
  EXPECT_NE(LastLine(third.out), a["id"].get<std::string>());
  // An unreadable file is the CLI's own error.
  const CliRun none = Cli(srv(),
                          "scene upload --kind waypoints --crs "
                          "EPSG:7415 " +
                              dir_->File("nope.csv"));
  EXPECT_EQ(none.code, 1);
  EXPECT_THAT(none.err, HasSubstr("NOT_FOUND: cannot open"));
}

TEST_F(CliTest, UploadsALazPointCloud) {
  // The format comes from the name (and the LASF header's LAZ bit); the
  // server decodes it (docs/laz.md).
  const CliRun up = Cli(srv(),
                        "--json scene upload --kind point-cloud --crs "
                        "EPSG:2994 " +
                            SharedData("las-formats/simple.laz"));
  ASSERT_EQ(up.code, 0) << up.all();
  const auto scene = Json::parse(up.out);
  EXPECT_EQ(scene["format"], "laz");
  EXPECT_EQ(scene["stats"]["element_count"], "1065") << up.out;
}

}  // namespace
}  // namespace vantage::testing
