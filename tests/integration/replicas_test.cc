// The multi-replica fault suite: real vantaged processes side by side on one
// store and one --data-dir (the shared volume), on SQLite (one file) and on
// a real PostgreSQL (tests/support/pg_cluster.h). What it shows is written
// up, with the numbers it prints, in docs/replicas.md.
//
// Two ctest entries (one PostgreSQL cluster each): integration.replicas for
// everything but the 10,000-job PostgreSQL run, integration.replicas_10k
// for that run alone, so that it runs beside the other tests.
// Bounded: short leases (--lease-seconds) and polls (--poll-ms); every wait
// has a deadline.

#include "tests/integration/replicas.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <string_view>
#include <thread>

#include "tests/integration/client.h"
#include "tests/integration/daemon.h"
#include "tests/support/pg_cluster.h"
#include "tests/support/temp_dir.h"

namespace vantage::testing {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using SteadyClock = std::chrono::steady_clock;
using std::chrono::milliseconds;
using std::chrono::seconds;

enum class Backend { kSqlite, kPostgres };

std::string BackendName(const ::testing::TestParamInfo<Backend>& info) {
  return info.param == Backend::kSqlite ? "Sqlite" : "Postgres";
}

double MsSince(SteadyClock::time_point t0) {
  return std::chrono::duration<double, std::milli>(SteadyClock::now() - t0)
      .count();
}

// Job ids a replica's log says it ran to success ("[job ID] succeeded in").
// A plain scan: std::regex took seconds over the log of 10,000 jobs.
std::set<std::string> SucceededIn(const std::string& log) {
  static constexpr std::string_view kEnd = "] succeeded in";
  static constexpr std::string_view kStart = "[job ";
  std::set<std::string> out;
  for (size_t end = log.find(kEnd); end != std::string::npos;
       end = log.find(kEnd, end + kEnd.size())) {
    const size_t start = log.rfind(kStart, end);
    if (start == std::string::npos) continue;
    const size_t id = start + kStart.size();
    const std::string candidate = log.substr(id, end - id);
    if (!candidate.empty() &&
        candidate.find_first_of(" []\n") == std::string::npos) {
      out.insert(candidate);
    }
  }
  return out;
}

// "host:pid:rand" of the replica whose pid is `pid`, from an owner string.
bool OwnedBy(const std::string& worker, pid_t pid) {
  const std::string needle = ":" + std::to_string(pid) + ":";
  return worker.find(needle) != std::string::npos;
}

class ReplicasTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    if (GetParam() == Backend::kPostgres) {
      auto db = SharedPgCluster().CreateDatabase();
      ASSERT_TRUE(db.ok()) << db.status();
      db_ = *db;
      store_args_ = {"--store", SharedPgCluster().Url(db_)};
    }
  }
  void TearDown() override {
    if (HasFailure() && replicas_) std::cerr << replicas_->Logs();
    replicas_.reset();
    if (!db_.empty()) SharedPgCluster().DropDatabase(db_).IgnoreError();
  }

  // N replicas on the backend's store; `common` for all of them.
  Replicas& Make(int n, std::vector<std::string> common,
                 const std::vector<std::vector<std::string>>& each = {}) {
    common.insert(common.end(), store_args_.begin(), store_args_.end());
    replicas_ = std::make_unique<Replicas>(dir_.path(), std::move(common));
    for (int i = 0; i < n; ++i) {
      replicas_->Add(static_cast<size_t>(i) < each.size()
                         ? each[static_cast<size_t>(i)]
                         : std::vector<std::string>{});
    }
    return *replicas_;
  }

  // The index of the replica whose worker holds (or held) `running`.
  int ReplicaOf(const v1::StateChange& running) {
    const std::string worker = StartedBy(running);
    for (size_t i = 0; i < replicas_->size(); ++i) {
      if (OwnedBy(worker, (*replicas_)[i].pid())) return static_cast<int>(i);
    }
    return -1;
  }

  // Waits until the job runs (RUNNING with progress) and returns its
  // RUNNING state events so far.
  std::vector<v1::StateChange> WaitRunning(Client& c, const std::string& id,
                                           int attempt) {
    v1::Job job;
    EXPECT_TRUE(c.WaitFor(
        id,
        [&](const v1::Job& j) {
          return j.state() == v1::JOB_STATE_RUNNING && j.attempt() == attempt &&
                 j.has_progress();
        },
        seconds(30), &job))
        << "state " << v1::JobState_Name(job.state()) << " attempt "
        << job.attempt();
    std::vector<v1::JobEvent> events;
    c.Watch(id, 0, &events, static_cast<size_t>(job.last_event_seq()),
            seconds(10));
    return StatesOf(events, v1::JOB_STATE_RUNNING);
  }

  TempDir dir_;
  std::string db_;
  std::vector<std::string> store_args_;
  std::unique_ptr<Replicas> replicas_;
};

// --- two replicas on one shared --data-dir ---------------------------------

// A replica that starts clears tmp/ of a crashed process's partial uploads;
// it must not delete the upload another live replica is receiving (the old
// start emptied tmp/, and the other replica's publish then failed).
TEST_P(ReplicasTest, StartingReplicaLeavesTheOthersUploadInFlight) {
  Replicas& r = Make(2, {"--workers", "1"});
  ASSERT_TRUE(r[0].Start()) << r.Logs();
  Client a(r[0].Channel());
  const std::string data = RandomWaypointsCsv(3000, 5);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + seconds(60));
  v1::Scene scene;
  auto w = a.scenes().UploadScene(&ctx, &scene);
  v1::UploadSceneRequest md;
  md.mutable_metadata()->set_kind(v1::SCENE_KIND_WAYPOINTS);
  md.mutable_metadata()->set_crs("EPSG:28992");
  md.mutable_metadata()->set_name("in-flight.csv");
  ASSERT_TRUE(w->Write(md));
  const size_t half = data.size() / 2;
  v1::UploadSceneRequest c1;
  c1.mutable_chunk()->set_offset(0);
  c1.mutable_chunk()->set_data(data.substr(0, half));
  ASSERT_TRUE(w->Write(c1));
  // The second replica starts while the upload is half received.
  ASSERT_TRUE(r[1].Start()) << r.Logs();
  v1::UploadSceneRequest c2;
  c2.mutable_chunk()->set_offset(static_cast<int64_t>(half));
  c2.mutable_chunk()->set_data(data.substr(half));
  ASSERT_TRUE(w->Write(c2));
  v1::UploadSceneRequest fin;
  fin.mutable_finish()->set_total_bytes(static_cast<int64_t>(data.size()));
  fin.mutable_finish()->set_sha256(Sha256Hex(data));
  ASSERT_TRUE(w->Write(fin));
  w->WritesDone();
  const grpc::Status st = w->Finish();
  ASSERT_TRUE(st.ok()) << st.error_message() << "\n" << r.Logs();
  // The payload is whole: a job through the other replica verifies its
  // checksum before planning on it.
  Client b(r[1].Channel());
  v1::RouteParams p;
  p.set_max_iterations(5);
  const std::string id = b.SubmitRoute(scene.id(), p);
  ASSERT_FALSE(id.empty());
  v1::Job job;
  ASSERT_TRUE(b.WaitFor(id, Ended, seconds(60), &job));
  EXPECT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED) << job.error();
}

// Start-up orphan collection on a shared data dir: with no grace at all,
// replicas restarting while another uploads must never take a payload whose
// scene the uploader just committed (the old check read the scene rows
// before listing the files, so a payload published and committed in
// between looked orphaned).
TEST_P(ReplicasTest, RestartingReplicasNeverQuarantineALiveScene) {
  Replicas& r = Make(2, {"--workers", "0", "--orphan-grace-seconds", "0"});
  ASSERT_TRUE(r.StartAll()) << r.Logs();
  std::atomic<bool> stop{false};
  std::vector<std::string> scenes;
  std::atomic<int> failed{0};
  std::string first_error;  // uploader thread only; read after join
  std::thread uploader([&] {
    Client a(r[0].Channel());
    for (uint64_t i = 0; !stop.load() && i < 400; ++i) {
      v1::Scene scene;
      grpc::Status st;
      // UNAVAILABLE is the retryable answer (e.g. SQLite's file lock held
      // past the busy timeout by the restarting replica on a loaded
      // machine): a client retries it; anything else is a failure.
      for (int attempt = 0; attempt < 3; ++attempt) {
        st = a.Upload(RandomWaypointsCsv(20, i), v1::SCENE_KIND_WAYPOINTS,
                      "EPSG:28992", "w.csv", &scene);
        if (st.error_code() != grpc::StatusCode::UNAVAILABLE) break;
      }
      const std::string id = st.ok() ? scene.id() : "";
      if (id.empty()) {
        if (failed++ == 0) {
          first_error =
              std::to_string(st.error_code()) + ": " + st.error_message();
        }
      } else {
        scenes.push_back(id);
      }
    }
  });
  for (int i = 0; i < 4; ++i) {
    r[1].Terminate();
    ASSERT_TRUE(r[1].Start()) << r.Logs();
  }
  stop = true;
  uploader.join();
  EXPECT_EQ(failed.load(), 0) << first_error;
  EXPECT_GT(scenes.size(), 0u);
  std::error_code ec;
  const auto quarantine = std::filesystem::path(r.data_dir()) / "quarantine";
  int quarantined = 0;
  for (const auto& e : std::filesystem::directory_iterator(quarantine, ec)) {
    (void)e;
    ++quarantined;
  }
  EXPECT_EQ(quarantined, 0) << "live payloads were moved away";
  // Every acknowledged scene is still usable.
  Client b(r[1].Channel());
  v1::RouteParams p;
  p.set_max_iterations(1);
  int bad = 0;
  for (const auto& id : scenes) {
    grpc::ClientContext ctx;
    v1::GetSceneRequest req;
    req.set_scene_id(id);
    v1::Scene s;
    if (!b.scenes().GetScene(&ctx, req, &s).ok()) ++bad;
  }
  EXPECT_EQ(bad, 0);
  std::cout << "[ replicas ] " << scenes.size()
            << " uploads across 4 restarts of the other replica, "
            << quarantined << " quarantined\n";
}

// --- the fault suite ---------------------------------------------------------

// N tiny jobs (route over 3 waypoints, one solver iteration) submitted
// concurrently through both replicas over several channels: every job
// SUCCEEDED exactly once. Proof from the event logs (one RUNNING state event
// per job and one SUCCEEDED for that attempt) and from the replicas' own
// logs (the job ids each ran are disjoint and cover all).
TEST_P(ReplicasTest, ManyTinyJobsNoDoubleClaims) {
  const bool pg = GetParam() == Backend::kPostgres;
  // PostgreSQL: the 10,000 jobs, in a ctest entry of its own
  // (integration.replicas_10k, tests/CMakeLists.txt) that runs beside the
  // others. SQLite serialises every write on one file lock: fewer jobs
  // there. VANTAGE_REPLICAS_JOBS overrides the count (runs by hand).
  const char* env = std::getenv("VANTAGE_REPLICAS_JOBS");
  const int kJobs = env != nullptr ? std::atoi(env) : pg ? 10'000 : 300;
  const int kSubmitters = 8;
  Replicas& r = Make(2, {"--workers", "4"});
  ASSERT_TRUE(r.StartAll()) << r.Logs();
  Client a(r[0].Channel());
  const std::string scene = UploadWaypoints(a, 3, 1, "LOCAL");
  ASSERT_FALSE(scene.empty());

  std::vector<std::vector<std::string>> ids(kSubmitters);
  std::atomic<int> submit_errors{0};
  const auto t0 = SteadyClock::now();
  {
    std::vector<std::thread> threads;
    for (int t = 0; t < kSubmitters; ++t) {
      threads.emplace_back([&, t] {
        Client c(r[static_cast<size_t>(t % 2)].Channel());
        v1::RouteParams p;
        p.set_max_iterations(1);
        for (int i = t; i < kJobs; i += kSubmitters) {
          p.set_seed(static_cast<uint64_t>(i));
          const std::string id = c.SubmitRoute(scene, p);
          if (id.empty()) {
            ++submit_errors;
          } else {
            ids[static_cast<size_t>(t)].push_back(id);
          }
        }
      });
    }
    for (auto& th : threads) th.join();
  }
  const double submit_ms = MsSince(t0);
  ASSERT_EQ(submit_errors.load(), 0);
  std::vector<std::string> all;
  for (const auto& v : ids) all.insert(all.end(), v.begin(), v.end());
  ASSERT_EQ(all.size(), static_cast<size_t>(kJobs));
  ASSERT_EQ(std::set<std::string>(all.begin(), all.end()).size(), all.size());

  // Jobs in state `s`, counting at most `limit` (pages of 1,000).
  auto count_state = [&](v1::JobState s, int limit) {
    int n = 0;
    std::string token;
    do {
      grpc::ClientContext ctx;
      v1::ListJobsRequest req;
      req.set_state(s);
      req.set_page_size(std::min(limit, 1000));
      req.set_page_token(token);
      v1::ListJobsResponse resp;
      if (!a.jobs().ListJobs(&ctx, req, &resp).ok()) return -1;
      n += resp.jobs_size();
      token = resp.next_page_token();
    } while (!token.empty() && n < limit);
    return n;
  };
  // Until nothing is QUEUED or RUNNING: two one-row pages per look (listing
  // every SUCCEEDED job each time cost the workers a third of the
  // database's time with 10,000 jobs). The deadline allows 20 jobs/s, half
  // the slowest rate seen on a loaded 2-core machine.
  const auto deadline = SteadyClock::now() + seconds(60) +
                        milliseconds(static_cast<int64_t>(kJobs) * 50);
  bool drained = false;
  while (!drained && SteadyClock::now() < deadline) {
    drained = count_state(v1::JOB_STATE_QUEUED, 1) == 0 &&
              count_state(v1::JOB_STATE_RUNNING, 1) == 0;
    if (!drained) std::this_thread::sleep_for(milliseconds(250));
  }
  const double total_ms = MsSince(t0);
  ASSERT_TRUE(drained) << "jobs still queued or running after " << total_ms
                       << " ms";
  ASSERT_EQ(count_state(v1::JOB_STATE_SUCCEEDED, kJobs + 1), kJobs);

  // The event logs: one RUNNING event per job, its attempt 1, then one
  // SUCCEEDED of attempt 1; the worker named by RUNNING is one of ours.
  std::atomic<int> double_claims{0}, bad_logs{0};
  std::mutex mu;
  std::map<std::string, std::string> process_of;  // job -> host:pid:rand
  const auto t_verify = SteadyClock::now();
  {
    std::vector<std::thread> threads;
    for (int t = 0; t < kSubmitters; ++t) {
      threads.emplace_back([&, t] {
        Client c(r[static_cast<size_t>(t % 2)].Channel());
        for (const auto& id : ids[static_cast<size_t>(t)]) {
          const auto events = AllEvents(c, id);
          const auto running = StatesOf(events, v1::JOB_STATE_RUNNING);
          const auto done = StatesOf(events, v1::JOB_STATE_SUCCEEDED);
          if (running.size() != 1) ++double_claims;
          if (done.size() != 1 || running.empty() ||
              done[0].attempt() != running[0].attempt() ||
              running[0].attempt() != 1) {
            ++bad_logs;
            continue;
          }
          std::lock_guard<std::mutex> lock(mu);
          process_of[id] = ProcessOf(StartedBy(running[0]));
        }
      });
    }
    for (auto& th : threads) th.join();
  }
  const double verify_ms = MsSince(t_verify);
  EXPECT_EQ(double_claims.load(), 0);
  EXPECT_EQ(bad_logs.load(), 0);

  // The replicas' own accounts: disjoint, together every job, and each
  // job's RUNNING event names the replica that says it ran it.
  const std::set<std::string> ran0 = SucceededIn(r[0].Log());
  const std::set<std::string> ran1 = SucceededIn(r[1].Log());
  std::vector<std::string> both;
  std::set_intersection(ran0.begin(), ran0.end(), ran1.begin(), ran1.end(),
                        std::back_inserter(both));
  EXPECT_TRUE(both.empty()) << both.size() << " jobs ran on both, e.g. "
                            << (both.empty() ? "" : both[0]);
  EXPECT_EQ(ran0.size() + ran1.size(), static_cast<size_t>(kJobs));
  int misattributed = 0;
  for (const auto& [id, proc] : process_of) {
    const bool on0 = OwnedBy(proc + "/", r[0].pid());
    if ((on0 ? ran0 : ran1).count(id) == 0) ++misattributed;
  }
  EXPECT_EQ(misattributed, 0);
  std::printf(
      "[ replicas ] %s: %d jobs, %d double claims, replica 0 ran %zu, "
      "replica 1 ran %zu; submit %.1f s (%.0f jobs/s), all SUCCEEDED after "
      "%.1f s (%.0f jobs/s); event logs checked in %.1f s\n",
      pg ? "postgres" : "sqlite", kJobs, double_claims.load(), ran0.size(),
      ran1.size(), submit_ms / 1000, kJobs / (submit_ms / 1000),
      total_ms / 1000, kJobs / (total_ms / 1000), verify_ms / 1000);
}

// kill -9 of the replica running a job: its lease runs out, the other
// replica re-leases it (attempt 2) and finishes it; a watcher on the
// survivor sees the whole story in one stream.
TEST_P(ReplicasTest, KillNineMidJobFinishesOnTheOther) {
  Replicas& r =
      Make(2, {"--workers", "1", "--lease-seconds", "1.5", "--poll-ms", "100"});
  ASSERT_TRUE(r.StartAll()) << r.Logs();
  Client a(r[0].Channel());
  const std::string scene = UploadWaypoints(a, 200, 3);
  const std::string id = a.SubmitRoute(scene, LongRoute(3));
  ASSERT_FALSE(id.empty());
  const auto running = WaitRunning(a, id, 1);
  ASSERT_EQ(running.size(), 1u);
  const int victim = ReplicaOf(running[0]);
  ASSERT_GE(victim, 0) << StartedBy(running[0]);
  const int survivor = 1 - victim;
  Client s(r[static_cast<size_t>(survivor)].Channel());
  std::vector<v1::JobEvent> watched;
  grpc::Status watch_status;
  std::thread watcher(
      [&] { watch_status = s.Watch(id, 0, &watched, SIZE_MAX, seconds(60)); });
  std::this_thread::sleep_for(milliseconds(200));
  const pid_t victim_pid = r[static_cast<size_t>(victim)].pid();
  r[static_cast<size_t>(victim)].Kill();
  const auto killed = SteadyClock::now();
  v1::Job job;
  ASSERT_TRUE(s.WaitFor(
      id, [](const v1::Job& j) { return j.attempt() == 2; }, seconds(30),
      &job));
  const double takeover_ms = MsSince(killed);
  ASSERT_TRUE(s.WaitFor(id, Ended, seconds(30), &job));
  const double done_ms = MsSince(killed);
  watcher.join();
  ASSERT_TRUE(watch_status.ok()) << watch_status.error_message();
  EXPECT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED) << job.error();
  EXPECT_EQ(job.attempt(), 2);
  // The watcher's one stream: RUNNING by the victim, re-queued, RUNNING by
  // the survivor, SUCCEEDED of attempt 2.
  const auto runs = StatesOf(watched, v1::JOB_STATE_RUNNING);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_TRUE(OwnedBy(StartedBy(runs[0]), victim_pid));
  EXPECT_EQ(ReplicaOf(runs[1]), survivor);
  const auto requeued = StatesOf(watched, v1::JOB_STATE_QUEUED);
  ASSERT_EQ(requeued.size(), 2u);  // submitted, then re-queued
  EXPECT_THAT(requeued[1].message(), HasSubstr("stopped renewing its lease"));
  const auto done = StatesOf(watched, v1::JOB_STATE_SUCCEEDED);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].attempt(), 2);
  EXPECT_EQ(watched.back().state().state(), v1::JOB_STATE_SUCCEEDED);
  std::printf(
      "[ replicas ] kill -9: lease 1.5 s, attempt 2 running on the survivor "
      "%.0f ms after the kill, SUCCEEDED after %.0f ms\n",
      takeover_ms, done_ms);
}

// SIGSTOP of the replica running a job, beyond its lease: the other replica
// takes the job over; after SIGCONT the stopped one's late writes
// (progress, the completion with its result and artifacts) are refused,
// the job's outcome is the survivor's, and the resumed replica logs it and
// goes on working.
TEST_P(ReplicasTest, SigstopBeyondTheLeaseLateWritesAreRefused) {
  if (GetParam() == Backend::kSqlite) {
    // Seen here: stopped inside a write transaction, the replica keeps
    // SQLite's file lock and every other replica's writes (the reaper's
    // too) fail "database is locked" until it resumes, so nobody can take
    // the job over. Inherent to one SQLite file (docs/replicas.md).
    GTEST_SKIP() << "SQLite: a stopped writer holds the file lock";
  }
  Replicas& r =
      Make(2, {"--workers", "1", "--lease-seconds", "1.5", "--poll-ms", "100"});
  ASSERT_TRUE(r.StartAll()) << r.Logs();
  Client a(r[0].Channel());
  const std::string scene = UploadWaypoints(a, 200, 4);
  // 2.5 s: when the stopped replica resumes (> 2.5 s later) its solver's
  // time budget is spent, so it goes straight to writing its result.
  const std::string id = a.SubmitRoute(scene, LongRoute(2.5));
  ASSERT_FALSE(id.empty());
  const auto running = WaitRunning(a, id, 1);
  ASSERT_EQ(running.size(), 1u);
  const int stopped = ReplicaOf(running[0]);
  ASSERT_GE(stopped, 0);
  const int survivor = 1 - stopped;
  Daemon& sd = r[static_cast<size_t>(stopped)];
  Client s(r[static_cast<size_t>(survivor)].Channel());
  sd.Signal(SIGSTOP);
  const auto t_stop = SteadyClock::now();
  v1::Job job;
  ASSERT_TRUE(s.WaitFor(
      id,
      [](const v1::Job& j) {
        return j.attempt() == 2 && j.state() == v1::JOB_STATE_RUNNING;
      },
      seconds(30), &job));
  const double takeover_ms = MsSince(t_stop);
  // Resume it, usually while the survivor still runs attempt 2 (its 2.5 s
  // budget; the checks below hold either way).
  sd.Signal(SIGCONT);
  // The resumed replica notices (its heartbeat or its writes are refused)
  // and logs it: waited for, not slept for (a loaded machine may take
  // seconds to schedule it).
  const auto deadline = SteadyClock::now() + seconds(30);
  std::string log;
  while (SteadyClock::now() < deadline) {
    log = sd.Log();
    if (log.find("lease lost") != std::string::npos) break;
    std::this_thread::sleep_for(milliseconds(50));
  }
  EXPECT_THAT(log, HasSubstr("lease lost"));
  // It gave up without ending the job: still attempt 2's, RUNNING or (if
  // the survivor was quicker) ended by the survivor.
  ASSERT_TRUE(s.GetJob(id, &job).ok());
  EXPECT_EQ(job.attempt(), 2);
  ASSERT_TRUE(s.WaitFor(id, Ended, seconds(30), &job));
  EXPECT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED) << job.error();
  EXPECT_EQ(job.attempt(), 2);
  const auto events = AllEvents(s, id);
  const auto runs = StatesOf(events, v1::JOB_STATE_RUNNING);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(ReplicaOf(runs[0]), stopped);
  EXPECT_EQ(ReplicaOf(runs[1]), survivor);
  const auto done = StatesOf(events, v1::JOB_STATE_SUCCEEDED);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].attempt(), 2);
  int results = 0;
  int64_t second_running_seq = 0;
  for (const auto& e : events) {
    if (e.has_result()) ++results;
    if (e.has_state() && e.state().state() == v1::JOB_STATE_RUNNING)
      second_running_seq = e.seq();
  }
  EXPECT_EQ(results, 1);
  EXPECT_EQ(events.back().state().state(), v1::JOB_STATE_SUCCEEDED);
  EXPECT_GT(events.back().seq(), second_running_seq);
  // The result's artifacts are readable and the survivor's (a late write
  // would have replaced or doubled them).
  std::string mission;
  EXPECT_TRUE(s.Export(id, v1::MISSION_FORMAT_CSV, &mission).ok());
  EXPECT_FALSE(mission.empty());
  EXPECT_GT(job.artifacts_size(), 0);
  std::set<std::string> names;
  for (const auto& art : job.artifacts()) names.insert(art.name());
  EXPECT_EQ(names.size(), static_cast<size_t>(job.artifacts_size()));
  // The resumed replica never recorded attempt 1 as a success.
  EXPECT_THAT(sd.Log(), Not(HasSubstr("[job " + id + "] succeeded")));
  // ... and goes on working: with the survivor gone, the next job is its.
  r[static_cast<size_t>(survivor)].Terminate();
  Client resumed(sd.Channel());
  v1::RouteParams quick;
  quick.set_max_iterations(5);
  const std::string next = resumed.SubmitRoute(scene, quick);
  ASSERT_FALSE(next.empty());
  ASSERT_TRUE(resumed.WaitFor(next, Ended, seconds(30), &job));
  EXPECT_EQ(job.state(), v1::JOB_STATE_SUCCEEDED) << job.error();
  std::printf(
      "[ replicas ] SIGSTOP: lease 1.5 s, taken over %.0f ms after the stop; "
      "after SIGCONT the late writes were refused, attempt 2 succeeded\n",
      takeover_ms);
}

// PostgreSQL only: a client watching through replica A sees events that
// replica B writes at once (LISTEN/NOTIFY), not on A's poll, which is set
// to 3 s here (so its safety poll runs every 30 s).
TEST_P(ReplicasTest, CrossReplicaWatchIsPushed) {
  if (GetParam() != Backend::kPostgres) {
    GTEST_SKIP() << "SQLite has no push: a watcher sees other replicas' "
                    "events on its --poll-ms";
  }
  Replicas& r =
      Make(2, {"--poll-ms", "3000"}, {{"--workers", "0"}, {"--workers", "1"}});
  ASSERT_TRUE(r.StartAll()) << r.Logs();
  Client a(r[0].Channel());
  const std::string scene = UploadWaypoints(a, 200, 6);
  // Idle workers on B wake on the NOTIFY of this submit, too.
  const auto submitted = SteadyClock::now();
  const std::string id = a.SubmitRoute(scene, LongRoute(1.5));
  ASSERT_FALSE(id.empty());
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + seconds(30));
  v1::WatchJobRequest req;
  req.set_job_id(id);
  auto stream = a.jobs().WatchJob(&ctx, req);
  v1::JobEvent e;
  std::vector<double> delays_ms;  // event written (B's clock) -> read on A
  double started_ms = -1;
  while (stream->Read(&e)) {
    const auto now = std::chrono::system_clock::now();
    const auto written = std::chrono::system_clock::time_point(
        std::chrono::seconds(e.time().seconds()) +
        std::chrono::nanoseconds(e.time().nanos()));
    if (e.seq() > 1) {
      delays_ms.push_back(
          std::chrono::duration<double, std::milli>(now - written).count());
    }
    if (e.has_state() && e.state().state() == v1::JOB_STATE_RUNNING)
      started_ms = MsSince(submitted);
  }
  ASSERT_TRUE(stream->Finish().ok());
  ASSERT_GE(delays_ms.size(), 4u);
  std::sort(delays_ms.begin(), delays_ms.end());
  const double median = delays_ms[delays_ms.size() / 2];
  const double worst = delays_ms.back();
  // Without push A's watcher would read B's events on its 30 s safety
  // poll and B's idle worker would find the job on its own: bounds far
  // below that and far above a loaded machine's scheduling delays (tens of
  // ms typically, the old 200 ms bound failed under load).
  EXPECT_LT(median, 1000) << "worst " << worst;
  EXPECT_LT(worst, 5000) << "median " << median;
  EXPECT_GE(started_ms, 0);
  EXPECT_LT(started_ms, 5000);  // B's idle worker woke on the submit
  std::printf(
      "[ replicas ] cross-replica watch: %zu events, median %.1f ms, worst "
      "%.1f ms from B's write to A's client (poll 3 s); B started the job "
      "%.0f ms after the submit to A\n",
      delays_ms.size(), median, worst, started_ms);
}

// PostgreSQL only: restarted under load. Replicas reconnect by themselves;
// a submit while it is down gets UNAVAILABLE (promptly: no hang, not
// INTERNAL); every submit that returned OK, before or after, ends
// SUCCEEDED.
TEST_P(ReplicasTest, PostgresRestartUnderLoadLosesNothingAcknowledged) {
  if (GetParam() != Backend::kPostgres) GTEST_SKIP() << "PostgreSQL only";
  Replicas& r =
      Make(2, {"--workers", "2", "--lease-seconds", "2", "--poll-ms", "100"});
  ASSERT_TRUE(r.StartAll()) << r.Logs();
  Client a(r[0].Channel());
  const std::string scene = UploadWaypoints(a, 3, 2, "LOCAL");
  ASSERT_FALSE(scene.empty());
  std::atomic<bool> stop{false};
  std::mutex mu;
  std::vector<std::string> acked;
  std::map<int, int> refused;  // grpc code -> count
  std::atomic<double> slowest_ms{0};
  std::vector<std::thread> load;
  for (int t = 0; t < 4; ++t) {
    load.emplace_back([&, t] {
      Client c(r[static_cast<size_t>(t % 2)].Channel());
      v1::RouteParams p;
      p.set_max_iterations(1);
      for (uint64_t i = 0; !stop.load(); ++i) {
        p.set_seed(i);
        v1::SubmitJobRequest req;
        req.set_type(v1::JOB_TYPE_ROUTE);
        req.add_scene_ids(scene);
        *req.mutable_route() = p;
        v1::SubmitJobResponse resp;
        grpc::ClientContext ctx;
        // Far above the store's reconnect window (5 s, twice at most for a
        // submit): a slow answer under load must not read as a hang.
        ctx.set_deadline(std::chrono::system_clock::now() + seconds(30));
        const auto t0 = SteadyClock::now();
        const grpc::Status st = c.jobs().SubmitJob(&ctx, req, &resp);
        const double ms = MsSince(t0);
        if (ms > slowest_ms.load()) slowest_ms = ms;
        std::lock_guard<std::mutex> lock(mu);
        if (st.ok()) {
          acked.push_back(resp.job().id());
        } else {
          ++refused[st.error_code()];
          std::this_thread::sleep_for(milliseconds(50));
        }
      }
    });
  }
  std::this_thread::sleep_for(milliseconds(1500));
  // Down: a submit now is refused as UNAVAILABLE, promptly.
  ASSERT_TRUE(SharedPgCluster().Stop().ok());
  std::this_thread::sleep_for(milliseconds(300));
  v1::SubmitJobRequest req;
  req.set_type(v1::JOB_TYPE_ROUTE);
  req.add_scene_ids(scene);
  req.mutable_route()->set_max_iterations(1);
  v1::SubmitJobResponse resp;
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + seconds(30));
  const auto t_down = SteadyClock::now();
  const grpc::Status down = a.jobs().SubmitJob(&ctx, req, &resp);
  const double down_ms = MsSince(t_down);
  EXPECT_EQ(down.error_code(), grpc::StatusCode::UNAVAILABLE)
      << down.error_message();
  // The store retries a lost connection for reconnect_timeout_ms (5 s),
  // and an idempotent call once more (about 10 s here); a hang would run
  // into the client's 30 s deadline.
  EXPECT_LT(down_ms, 25000);
  ASSERT_TRUE(SharedPgCluster().Start().ok());
  const auto t_up = SteadyClock::now();
  // Load goes on until both replicas accepted submits again.
  size_t acked_at_restart = 0;
  {
    std::lock_guard<std::mutex> lock(mu);
    acked_at_restart = acked.size();
  }
  double reconnect_ms = -1;
  while (MsSince(t_up) < 30000) {
    {
      std::lock_guard<std::mutex> lock(mu);
      if (acked.size() > acked_at_restart + 20) break;
    }
    std::this_thread::sleep_for(milliseconds(20));
  }
  reconnect_ms = MsSince(t_up);
  std::this_thread::sleep_for(milliseconds(1000));
  stop = true;
  for (auto& th : load) th.join();
  // A bare restart (stop -m fast + start) under load, too.
  ASSERT_TRUE(SharedPgCluster().Restart().ok());
  Client b(r[1].Channel());
  v1::RouteParams p;
  p.set_max_iterations(1);
  std::string after;
  for (int i = 0; i < 100 && after.empty(); ++i) {
    after = b.SubmitRoute(scene, p);
    if (after.empty()) std::this_thread::sleep_for(milliseconds(100));
  }
  ASSERT_FALSE(after.empty());
  acked.push_back(after);
  // Everything acknowledged is there and ends SUCCEEDED.
  int lost = 0, not_succeeded = 0;
  for (const auto& id : acked) {
    v1::Job job;
    if (!b.WaitFor(id, Ended, seconds(60), &job)) {
      ++not_succeeded;
      continue;
    }
    if (job.id() != id) ++lost;
    if (job.state() != v1::JOB_STATE_SUCCEEDED) ++not_succeeded;
  }
  EXPECT_EQ(lost, 0);
  EXPECT_EQ(not_succeeded, 0);
  for (const auto& [code, n] : refused) {
    EXPECT_EQ(code, grpc::StatusCode::UNAVAILABLE)
        << n << " submits refused with code " << code;
  }
  EXPECT_TRUE(r[0].Healthy());
  EXPECT_TRUE(r[1].Healthy());
  int refused_total = 0;
  for (const auto& [code, n] : refused) refused_total += n;
  std::printf(
      "[ replicas ] PostgreSQL restart under load: %zu submits acknowledged, "
      "all SUCCEEDED; %d refused while down (all UNAVAILABLE; the probe in "
      "%.0f ms); submits accepted again %.0f ms after the start; slowest "
      "submit %.0f ms\n",
      acked.size(), refused_total, down_ms, reconnect_ms, slowest_ms.load());
}

INSTANTIATE_TEST_SUITE_P(Backends, ReplicasTest,
                         ::testing::Values(Backend::kSqlite,
                                           Backend::kPostgres),
                         BackendName);

// --- SQLite only: the clean-shutdown marker with several processes ---------

// A replica that starts while another has the database open must not take
// the other's "open" mark for a crash (a needless quick_check that reads
// the whole file with the port closed), and a clean stop of one must not
// mark the database clean while another still runs: that one's crash is
// found by the next start.
TEST(SqliteReplicas, CleanShutdownMarkerSeesEveryProcess) {
  TempDir dir;
  Replicas r(dir.path(), {"--workers", "0"});
  r.Add();
  r.Add();
  r.Add();
  ASSERT_TRUE(r[0].Start()) << r.Logs();
  ASSERT_TRUE(r[1].Start()) << r.Logs();
  EXPECT_THAT(r[1].Log(), Not(HasSubstr("checked after an unclean stop")));
  EXPECT_THAT(r[1].Log(), HasSubstr("shared with another running vantaged"));
  EXPECT_EQ(r[0].Terminate(), 0);  // clean, while replica 1 runs on
  r[1].Kill();                     // then a crash
  ASSERT_TRUE(r[2].Start()) << r.Logs();
  EXPECT_THAT(r[2].Log(), HasSubstr("checked after an unclean stop"))
      << r.Logs();
  // And the last one out marks it clean.
  EXPECT_EQ(r[2].Terminate(), 0);
  ASSERT_TRUE(r[0].Start()) << r.Logs();
  EXPECT_THAT(r[0].Log(), Not(HasSubstr("checked after an unclean stop")));
  if (HasFailure()) std::cerr << r.Logs();
}

}  // namespace
}  // namespace vantage::testing

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ::testing::AddGlobalTestEnvironment(
      new vantage::testing::PgClusterEnvironment());
  return RUN_ALL_TESTS();
}
