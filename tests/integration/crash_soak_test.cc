// Crash loop (issue 10, "Fault, fuzz and load suites"): vantaged on SQLite
// is killed with SIGKILL at a random moment while clients submit jobs and
// upload scenes, then restarted, many times over. After every kill:
//   - PRAGMA integrity_check of the database answers "ok";
//   - every submit the client saw acknowledged (OK + job id) is there with
//     the params and labels it was submitted with;
//   - every upload acknowledged (OK + scene id) is there with its SHA-256.
// VANTAGE_SOAK_ITERATIONS sets the number of kills: 20 in `make test`,
// 1,000 in `make soak` (scripts/soak).

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <iostream>
#include <map>
#include <mutex>
#include <random>
#include <thread>

#include "tests/integration/client.h"
#include "tests/integration/daemon.h"
#include "tests/support/temp_dir.h"

namespace vantage::testing {
namespace {

struct Submitted {
  uint64_t seed = 0;
  std::string label;
};

// What the clients were told was stored, in the iteration that just ended.
struct Acked {
  std::mutex mu;
  std::map<std::string, Submitted> jobs;
  std::map<std::string, std::string> scenes;  // id -> sha256
  int64_t attempts = 0;
};

int Iterations() {
  const char* env = std::getenv("VANTAGE_SOAK_ITERATIONS");
  const int n = env ? std::atoi(env) : 20;
  return n > 0 ? n : 20;
}

// The database as vantaged left it when it was killed (the -wal file
// included: opening it replays the log, as vantaged's next start does).
std::string IntegrityCheck(const std::string& db_path) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) !=
      SQLITE_OK) {
    const std::string msg = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    return "cannot open: " + msg;
  }
  std::string out;
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &st, nullptr) ==
      SQLITE_OK) {
    while (sqlite3_step(st) == SQLITE_ROW) {
      if (!out.empty()) out += "; ";
      out += reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
    }
  } else {
    out = std::string("prepare: ") + sqlite3_errmsg(db);
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return out;
}

std::chrono::system_clock::time_point In(std::chrono::milliseconds d) {
  return std::chrono::system_clock::now() + d;
}

// Submits tiny route jobs until `stop`, recording the acknowledged ones.
void SubmitLoop(std::shared_ptr<grpc::Channel> channel,
                const std::string& scene, int iteration, int worker,
                std::atomic<bool>* stop, Acked* acked) {
  auto jobs = v1::JobService::NewStub(channel);
  std::mt19937_64 rng(static_cast<uint64_t>(iteration) * 1000 + worker);
  while (!stop->load()) {
    v1::SubmitJobRequest req;
    req.set_type(v1::JOB_TYPE_ROUTE);
    req.add_scene_ids(scene);
    const uint64_t seed = rng() >> 1;
    req.mutable_route()->set_seed(seed);
    req.mutable_route()->set_max_iterations(50);
    req.mutable_route()->set_time_budget_s(0.2);
    const std::string label = std::to_string(iteration) + "-" +
                              std::to_string(worker) + "-" +
                              std::to_string(seed % 100000);
    (*req.mutable_labels())["soak"] = label;
    v1::SubmitJobResponse resp;
    grpc::ClientContext ctx;
    ctx.set_deadline(In(std::chrono::milliseconds(2000)));
    const grpc::Status s = jobs->SubmitJob(&ctx, req, &resp);
    std::lock_guard<std::mutex> lock(acked->mu);
    ++acked->attempts;
    if (s.ok()) acked->jobs[resp.job().id()] = {seed, label};
    if (!s.ok()) return;  // the daemon is gone
  }
}

void UploadLoop(std::shared_ptr<grpc::Channel> channel, int iteration,
                std::atomic<bool>* stop, Acked* acked) {
  Client client(channel);
  for (int k = 0; !stop->load(); ++k) {
    const std::string csv =
        RandomWaypointsCsv(200, static_cast<uint64_t>(iteration) * 100000 + k);
    v1::Scene scene;
    const grpc::Status s =
        client.Upload(csv, v1::SCENE_KIND_WAYPOINTS, "EPSG:28992",
                      "soak-" + std::to_string(iteration) + ".csv", &scene,
                      1024);  // small chunks: a kill may land mid-stream
    std::lock_guard<std::mutex> lock(acked->mu);
    ++acked->attempts;
    if (s.ok()) acked->scenes[scene.id()] = Sha256Hex(csv);
    if (!s.ok()) return;
  }
}

TEST(CrashSoak, KillNineLeavesDatabaseIntactAndAcknowledgedWritesPresent) {
  const int iterations = Iterations();
  TempDir dir;
  const std::string data = dir.File("data");
  // Short leases: jobs running at a kill are re-leased soon after restart,
  // so later kills also land in lease reaping and re-runs.
  Daemon daemon(data, {"--workers", "2", "--lease-seconds", "1"});
  ASSERT_TRUE(daemon.Start()) << daemon.Log();
  std::string base_scene;
  {
    Client c(daemon.Channel());
    v1::Scene scene;
    ASSERT_TRUE(c.Upload(RandomWaypointsCsv(6, 1), v1::SCENE_KIND_WAYPOINTS,
                         "EPSG:28992", "base.csv", &scene)
                    .ok());
    base_scene = scene.id();
  }

  std::mt19937_64 rng(20261215);
  // Kill moments: 0-400 ms after the clients start (start-up, first
  // submits, uploads mid-stream, jobs running or completing).
  std::uniform_int_distribution<int> moment_ms(0, 400);
  int64_t total_jobs = 0, total_scenes = 0, total_attempts = 0;
  std::vector<int> moments;
  double restart_s = 0;  // slowest restart
  int slow_starts = 0;   // starts that took over 20 s (killed, retried)
  const auto t0 = std::chrono::steady_clock::now();
  for (int it = 0; it < iterations; ++it) {
    Acked acked;
    std::atomic<bool> stop{false};
    std::vector<std::thread> clients;
    for (int w = 0; w < 3; ++w) {
      clients.emplace_back(SubmitLoop, daemon.Channel(), base_scene, it, w,
                           &stop, &acked);
    }
    clients.emplace_back(UploadLoop, daemon.Channel(), it, &stop, &acked);
    const int ms = moment_ms(rng);
    moments.push_back(ms);
    std::this_thread::sleep_for(std::chrono::milliseconds(ms));
    daemon.Kill();
    stop = true;
    for (auto& t : clients) t.join();

    const std::string integrity = IntegrityCheck(data + "/vantage.db");
    ASSERT_EQ(integrity, "ok")
        << "iteration " << it << " killed at " << ms << " ms";
    // Start() waits 20 s. On a shared machine a start (PRAGMA quick_check
    // after every kill) may take longer: a start still running then is
    // killed too (one more crash, at start-up) and started again.
    const auto r0 = std::chrono::steady_clock::now();
    bool up = false;
    for (int attempt = 0; attempt < 4 && !up; ++attempt) {
      up = daemon.Start();
      if (!up && daemon.pid() <= 0) break;  // it exited: a real failure
      if (!up) {
        daemon.Kill();
        ++slow_starts;
      }
    }
    restart_s = std::max(restart_s, std::chrono::duration<double>(
                                        std::chrono::steady_clock::now() - r0)
                                        .count());
    ASSERT_TRUE(up) << "restart after iteration " << it << " (exit status "
                    << daemon.exit_status() << "):\n"
                    << daemon.Log();
    Client c(daemon.Channel());
    for (const auto& [id, want] : acked.jobs) {
      v1::Job job;
      const grpc::Status s = c.GetJob(id, &job);
      ASSERT_TRUE(s.ok()) << "iteration " << it << ": acknowledged job " << id
                          << " lost: " << s.error_message();
      EXPECT_EQ(job.route().seed(), want.seed) << id;
      EXPECT_EQ(job.route().max_iterations(), 50) << id;
      const auto label = job.labels().find("soak");
      EXPECT_TRUE(label != job.labels().end() && label->second == want.label)
          << id;
    }
    for (const auto& [id, sha] : acked.scenes) {
      v1::Scene scene;
      grpc::ClientContext ctx;
      v1::GetSceneRequest req;
      req.set_scene_id(id);
      const grpc::Status s = c.scenes().GetScene(&ctx, req, &scene);
      ASSERT_TRUE(s.ok()) << "iteration " << it << ": acknowledged scene " << id
                          << " lost: " << s.error_message();
      EXPECT_EQ(scene.sha256(), sha) << id;
    }
    total_jobs += static_cast<int64_t>(acked.jobs.size());
    total_scenes += static_cast<int64_t>(acked.scenes.size());
    total_attempts += acked.attempts;
    if (HasFailure()) break;
  }
  // The whole history once more at the end: nothing acknowledged earlier
  // went missing in a later crash (counted over every job in the store).
  Client c(daemon.Channel());
  int64_t listed = 0;
  std::map<v1::JobState, int64_t> states;
  std::string token;
  do {
    v1::ListJobsRequest req;
    req.set_page_size(1000);
    req.set_page_token(token);
    v1::ListJobsResponse resp;
    grpc::ClientContext ctx;
    ASSERT_TRUE(c.jobs().ListJobs(&ctx, req, &resp).ok());
    for (const auto& j : resp.jobs()) ++states[j.state()];
    listed += resp.jobs_size();
    token = resp.next_page_token();
  } while (!token.empty());
  EXPECT_GE(listed, total_jobs);
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  std::sort(moments.begin(), moments.end());
  std::cout << "crash soak: " << iterations << " kill -9 iterations in " << secs
            << " s; integrity_check ok after every kill; " << total_jobs
            << " acknowledged submits and " << total_scenes
            << " acknowledged uploads (of " << total_attempts
            << " calls) all present with their params after restart; " << listed
            << " jobs in the store (";
  for (const auto& [s, n] : states)
    std::cout << v1::JobState_Name(s) << " " << n << " ";
  std::cout << "); kill moments " << moments.front() << "/"
            << moments[moments.size() / 2] << "/" << moments.back()
            << " ms (min/median/max) after the clients started; slowest "
            << "restart " << restart_s << " s (" << slow_starts
            << " starts over 20 s killed and retried)\n";
  daemon.Terminate();
}

}  // namespace
}  // namespace vantage::testing
