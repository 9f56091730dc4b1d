// The PostgreSQL store against a real, private PostgreSQL (pg_cluster.h):
// the whole conformance suite, plus what only PostgreSQL has (replicas with
// their own pools, the database clock, lost connections, the change feed,
// concurrent migrations) and the hostile values SQLite also takes.
//
// Runs as ONE ctest test (tests/CMakeLists.txt): one cluster per process.

#include "storage/postgres/postgres_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "storage/postgres/connection_pool.h"
#include "storage/sqlite/sqlite_store.h"
#include "tests/storage/store_conformance.h"
#include "tests/support/pg_cluster.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace vantage::storage {
namespace {

using ::testing::_;
using ::testing::HasSubstr;
using ::testing::Not;
using ::vantage::testing::PgCluster;
using ::vantage::testing::SharedPgCluster;
using ::vantage::testing::StatusIs;
using ::vantage::testing::TempDir;

::testing::Environment* const kPgEnv = ::testing::AddGlobalTestEnvironment(
    new ::vantage::testing::PgClusterEnvironment);

// The conformance suite drives time through now_ms, so it runs with the
// caller's clock; the database clock has its own tests below.
PostgresOptions ConformanceOptions() {
  PostgresOptions o;
  o.lease_clock = LeaseClock::kCaller;
  o.connect_timeout_ms = 5000;
  return o;
}

// One database per conformance test (keyed by its temp dir); the previous
// test's database is dropped when the next one starts, so at most one is
// left for the cluster's removal.
absl::StatusOr<std::unique_ptr<Store>> OpenForDir(const std::string& dir) {
  static std::map<std::string, std::string> db_of_dir;
  auto it = db_of_dir.find(dir);
  if (it == db_of_dir.end()) {
    for (const auto& [old_dir, db] : db_of_dir) {
      SharedPgCluster().DropDatabase(db).IgnoreError();
    }
    db_of_dir.clear();
    auto db = SharedPgCluster().CreateDatabase();
    if (!db.ok()) return db.status();
    it = db_of_dir.emplace(dir, *db).first;
  }
  return OpenPostgresStore(SharedPgCluster().Url(it->second),
                           ConformanceOptions());
}

INSTANTIATE_TEST_SUITE_P(Postgres, StoreConformanceTest,
                         ::testing::Values(StoreFactory{"Postgres",
                                                        OpenForDir}),
                         StoreFactoryName);

SceneRecord Scene(const std::string& id) {
  SceneRecord s;
  s.id = id;
  s.name = "n";
  s.kind = SceneKind::kWaypoints;
  s.format = "csv";
  s.crs = "EPSG:4326";
  s.size_bytes = 3;
  s.sha256 = "abc";
  s.blob_id = "b-" + id;
  s.stats_json = "{}";
  s.created_at_ms = 1;
  return s;
}

NewJob Job(const std::string& scene, const std::string& key = "") {
  NewJob j;
  j.type = "route";
  j.scene_ids = {scene};
  j.params_json = "{}";
  j.idempotency_key = key;
  return j;
}

class PgStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto db = SharedPgCluster().CreateDatabase();
    ASSERT_OK(db);
    db_ = *db;
    url_ = SharedPgCluster().Url(db_);
  }
  void TearDown() override {
    SharedPgCluster().DropDatabase(db_).IgnoreError();
  }
  std::unique_ptr<Store> Open(PostgresOptions o = {}) {
    o.connect_timeout_ms = 5000;
    auto s = OpenPostgresStore(url_, o);
    EXPECT_OK(s);
    return s.ok() ? std::move(*s) : nullptr;
  }
  // Terminates every other session of the test's database (the pools and
  // change feeds of its stores), as a failover or an idle-session killer.
  void TerminateBackends() {
    auto n = SharedPgCluster().Query(
        "postgres",
        "SELECT count(pg_terminate_backend(pid)) FROM pg_stat_activity "
        "WHERE datname = '" +
            db_ + "' AND pid <> pg_backend_pid()");
    ASSERT_OK(n);
    ASSERT_NE(*n, "0");
    // The backends exit asynchronously.
    for (int i = 0; i < 100; ++i) {
      auto left = SharedPgCluster().Query(
          "postgres",
          "SELECT count(*) FROM pg_stat_activity WHERE datname = '" + db_ +
              "'");
      if (left.ok() && *left == "0") return;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  int64_t DbNowMs() {
    auto v = SharedPgCluster().Query(
        db_, "SELECT (extract(epoch from clock_timestamp()) * 1000)::bigint");
    EXPECT_OK(v);
    return v.ok() ? std::stoll(*v) : 0;
  }

  std::string db_;
  std::string url_;
};

// Two replicas (two stores, two pools) leasing from one database at once,
// four threads each: every job is leased exactly once.
TEST_F(PgStoreTest, TwoReplicasWithFourThreadsEachNeverDoubleClaim) {
  auto a = Open();
  auto b = Open();
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  ASSERT_OK(a->PutScene(Scene("s1")));
  constexpr int kJobs = 2000;
  {
    std::vector<std::thread> submitters;
    std::atomic<int> failed{0};
    for (int t = 0; t < 4; ++t) {
      submitters.emplace_back([&, t] {
        for (int i = t; i < kJobs; i += 4) {
          if (!(t % 2 ? a : b)->SubmitJob(Job("s1"), i).ok()) ++failed;
        }
      });
    }
    for (auto& t : submitters) t.join();
    ASSERT_EQ(failed.load(), 0);
  }
  std::mutex mu;
  std::vector<std::string> leased;
  std::atomic<int> errors{0};
  std::vector<std::thread> workers;
  for (int r = 0; r < 2; ++r) {
    for (int t = 0; t < 4; ++t) {
      workers.emplace_back([&, r, t] {
        Store* s = r == 0 ? a.get() : b.get();
        const std::string owner =
            "r" + std::to_string(r) + "/w" + std::to_string(t);
        while (true) {
          auto j = s->LeaseNextJob(owner, 100, 60000, {"route"});
          if (!j.ok()) {
            ++errors;
            return;
          }
          if (!j->has_value()) return;
          std::lock_guard<std::mutex> lock(mu);
          leased.push_back((*j)->id);
        }
      });
    }
  }
  for (auto& t : workers) t.join();
  EXPECT_EQ(errors.load(), 0);
  const std::set<std::string> unique(leased.begin(), leased.end());
  EXPECT_EQ(leased.size(), static_cast<size_t>(kJobs));
  EXPECT_EQ(unique.size(), static_cast<size_t>(kJobs));
  JobFilter running;
  running.states = {JobState::kRunning};
  int count = 0;
  std::string token;
  do {
    auto page = a->ListJobs(running, 1000, token);
    ASSERT_OK(page);
    for (const JobRecord& j : page->jobs) {
      ++count;
      EXPECT_EQ(j.attempt, 1);
      EXPECT_EQ(j.lease_token, 1);
      EXPECT_EQ(j.last_event_seq, 2);  // queued, running: no double event
    }
    token = page->next_page_token;
  } while (!token.empty());
  EXPECT_EQ(count, kJobs);
}

// Lease expiry is computed and compared on the database clock: a caller
// whose clock says 1970 or the far future neither shortens nor extends it.
TEST_F(PgStoreTest, LeaseExpiryFollowsTheDatabaseClockWhateverNowMsSays) {
  auto s = Open();
  ASSERT_NE(s, nullptr);
  ASSERT_OK(s->PutScene(Scene("s1")));
  auto sub = s->SubmitJob(Job("s1"), 5);
  ASSERT_OK(sub);
  const int64_t before = DbNowMs();
  auto leased = s->LeaseNextJob("w", /*now_ms=*/0, 60000, {});
  ASSERT_OK(leased);
  ASSERT_TRUE(leased->has_value());
  const int64_t after = DbNowMs();
  EXPECT_GE((*leased)->lease_expires_at_ms, before + 60000);
  EXPECT_LE((*leased)->lease_expires_at_ms, after + 60000);
  EXPECT_EQ((*leased)->started_at_ms, 0);  // now_ms still dates the start
  // The caller claims the far future: nothing has expired by the database.
  auto n = s->ReapExpiredLeases(int64_t{1} << 60);
  ASSERT_OK(n);
  EXPECT_EQ(*n, 0);
  // A heartbeat from a caller in 1970 still extends by database time.
  ASSERT_OK(s->Heartbeat(sub->job.id, LeaseOf(**leased), 0, 60000));
  EXPECT_GE(s->GetJob(sub->job.id)->lease_expires_at_ms, after + 60000);
  // A 1 ms lease expires by the database clock although the caller says
  // it is 1970.
  ASSERT_OK(s->Heartbeat(sub->job.id, LeaseOf(**leased), 0, 1));
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  n = s->ReapExpiredLeases(0);
  ASSERT_OK(n);
  EXPECT_EQ(*n, 1);
  EXPECT_EQ(s->GetJob(sub->job.id)->state, JobState::kQueued);
}

// Every backend of the pool is killed (failover, idle-session killer):
// idempotent calls retry once on a fresh connection; a submit without an
// idempotency key is not re-run (it fails UNAVAILABLE, and nothing is
// written twice); the pool recovers for the next call.
TEST_F(PgStoreTest, RecoversFromTerminatedConnections) {
  PostgresOptions o;
  o.connections = 2;
  auto s = Open(o);
  ASSERT_NE(s, nullptr);
  ASSERT_OK(s->PutScene(Scene("s1")));
  auto sub = s->SubmitJob(Job("s1"), 1);
  ASSERT_OK(sub);

  TerminateBackends();
  // Two reads use both pooled connections: each is retried once.
  EXPECT_OK(s->GetJob(sub->job.id));
  EXPECT_OK(s->GetJob(sub->job.id));

  TerminateBackends();
  auto unkeyed = s->SubmitJob(Job("s1"), 2);
  EXPECT_THAT(unkeyed, StatusIs(absl::StatusCode::kUnavailable, _));
  auto keyed = s->SubmitJob(Job("s1", "k"), 3);  // retried: has a key
  ASSERT_OK(keyed);
  EXPECT_TRUE(keyed->created);
  auto again = s->SubmitJob(Job("s1"), 4);
  ASSERT_OK(again);
  auto all = s->ListJobs({}, 100, "");
  ASSERT_OK(all);
  EXPECT_EQ(all->jobs.size(), 3u);  // the failed unkeyed submit left nothing
}

// A subscriber of one replica hears about a job queued and an event
// appended by another (within milliseconds; waited for up to 10 s, as a
// loaded machine may be slow to schedule the listener), and gets kResync
// once the feed is back after a PostgreSQL restart.
TEST_F(PgStoreTest, ChangeFeedDeliversOtherReplicasChangesAndResyncs) {
  auto a = Open();
  auto b = Open();
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  ASSERT_NE(a->change_feed(), nullptr);
  std::mutex mu;
  std::condition_variable cv;
  std::vector<StoreChange> seen;
  const uint64_t token = a->change_feed()->Subscribe([&](const StoreChange& c) {
    std::lock_guard<std::mutex> lock(mu);
    seen.push_back(c);
    cv.notify_all();
  });
  const auto wait_for = [&](StoreChange::Kind kind, const std::string& id,
                            std::chrono::milliseconds within) {
    std::unique_lock<std::mutex> lock(mu);
    return cv.wait_for(lock, within, [&] {
      for (const StoreChange& c : seen) {
        if (c.kind == kind && c.job_id == id) return true;
      }
      return false;
    });
  };
  ASSERT_OK(b->PutScene(Scene("s1")));
  auto sub = b->SubmitJob(Job("s1"), 1);
  ASSERT_OK(sub);
  EXPECT_TRUE(wait_for(StoreChange::Kind::kJobQueued, sub->job.id,
                       std::chrono::seconds(10)));
  {
    std::lock_guard<std::mutex> lock(mu);
    seen.clear();
  }
  ASSERT_OK(b->AppendEvent(sub->job.id, {}, kEventIntermediate, "{}", 2));
  EXPECT_TRUE(wait_for(StoreChange::Kind::kJobEvent, sub->job.id,
                       std::chrono::seconds(10)));

  ASSERT_OK(SharedPgCluster().Restart());
  EXPECT_TRUE(
      wait_for(StoreChange::Kind::kResync, "", std::chrono::seconds(10)));
  // Listening again: a new append is heard, and the pools reconnected.
  {
    std::lock_guard<std::mutex> lock(mu);
    seen.clear();
  }
  ASSERT_OK(b->GetJob(sub->job.id));  // a read reconnects b's connection
  auto seq = b->AppendEvent(sub->job.id, {}, kEventIntermediate, "{}", 3);
  if (!seq.ok()) {  // another pooled connection may still be the old one
    seq = b->AppendEvent(sub->job.id, {}, kEventIntermediate, "{}", 3);
  }
  ASSERT_OK(seq);
  EXPECT_TRUE(wait_for(StoreChange::Kind::kJobEvent, sub->job.id,
                       std::chrono::seconds(10)));
  a->change_feed()->Unsubscribe(token);
  const size_t count = [&] {
    std::lock_guard<std::mutex> lock(mu);
    return seen.size();
  }();
  ASSERT_OK(b->AppendEvent(sub->job.id, {}, kEventIntermediate, "{}", 4));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::lock_guard<std::mutex> lock(mu);
  EXPECT_EQ(seen.size(), count);  // never called after Unsubscribe
}

// A replica frozen inside a write transaction (SIGSTOP, a VM pause) keeps
// the job row it locked, e.g. in its completion. The other replicas'
// reaper skips locked rows (FOR UPDATE SKIP LOCKED), so without a bound it
// would never re-queue the job. The frozen session here is a connection
// opened exactly as the pool opens its own (postgres::Connect) that locks
// the row as CompleteJob does and then stalls; `idle_ms` is
// PostgresOptions::idle_in_transaction_timeout_ms (5 s by default, 1 s
// here to keep the test short). Returns how long the reaper took to
// re-queue the job, or -1 if it had not after idle_ms + `margin`.
class FrozenTransactionTest : public PgStoreTest {
 protected:
  double MsUntilReaped(int64_t idle_ms, std::chrono::milliseconds margin,
                       bool* first_pass_blocked) {
    auto s = Open();
    if (s == nullptr) return -2;
    EXPECT_OK(s->PutScene(Scene("s1")));
    auto sub = s->SubmitJob(Job("s1"), 1);
    EXPECT_OK(sub);
    if (!sub.ok()) return -2;
    // A lease that expires at once: only the row lock protects the job.
    auto leased = s->LeaseNextJob("frozen/w0", 2, /*lease_ms=*/1, {});
    EXPECT_OK(leased);
    if (!leased.ok() || !leased->has_value()) return -2;
    auto frozen = postgres::Connect(url_, idle_ms);
    EXPECT_OK(frozen);
    if (!frozen.ok()) return -2;
    auto t = std::make_unique<pqxx::work>(**frozen);
    t->exec_params("SELECT state FROM jobs WHERE id = $1 FOR UPDATE",
                   pqxx::binarystring(sub->job.id.data(), sub->job.id.size()));
    const auto t0 = std::chrono::steady_clock::now();
    // ... and stalls: nothing more is sent on it.
    auto first = s->ReapExpiredLeases(3);
    EXPECT_OK(first);
    *first_pass_blocked = first.ok() && *first == 0;
    const auto deadline = t0 + std::chrono::milliseconds(idle_ms) + margin;
    double reaped_ms = -1;
    while (std::chrono::steady_clock::now() < deadline) {
      auto n = s->ReapExpiredLeases(4);
      if (n.ok() && *n == 1) {
        reaped_ms = std::chrono::duration<double, std::milli>(
                        std::chrono::steady_clock::now() - t0)
                        .count();
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (reaped_ms >= 0) {
      // The job is back in the queue and another worker takes it...
      auto next = s->LeaseNextJob("survivor/w0", 5, 60000, {});
      EXPECT_OK(next);
      EXPECT_TRUE(next.ok() && next->has_value() &&
                  (*next)->id == sub->job.id && (*next)->attempt == 2);
      // ... and the frozen session, resumed, finds itself ended: its
      // transaction can write nothing.
      EXPECT_ANY_THROW(t->exec("SELECT 1"));
    }
    try {
      t.reset();  // aborts, if the session is still there
    } catch (const std::exception&) {
    }
    return reaped_ms;
  }
};

TEST_F(FrozenTransactionTest, SessionIsEndedSoTheReaperRequeuesTheJob) {
  bool blocked = false;
  const double ms = MsUntilReaped(1000, std::chrono::seconds(15), &blocked);
  // The lock held at first: the reaper could not take the row...
  EXPECT_TRUE(blocked);
  // ... until PostgreSQL ended the idle session (1 s), plus a generous
  // margin for a loaded machine.
  EXPECT_GE(ms, 0) << "the frozen session's row lock was never released";
  EXPECT_GE(ms, 500);
  std::printf("frozen transaction: job re-queued %.0f ms after the lock\n", ms);
}

// The control: without the setting (PostgreSQL's default, no limit) the
// same frozen session keeps the reaper off the job well past the timeout
// above, which is what the test above would see if the pool stopped
// setting it.
TEST_F(FrozenTransactionTest, WithoutTheTimeoutTheJobStaysStuck) {
  bool blocked = false;
  const double ms = MsUntilReaped(0, std::chrono::milliseconds(2500), &blocked);
  EXPECT_TRUE(blocked);
  EXPECT_EQ(ms, -1);
}

// Replicas starting at once: the advisory lock lets one migrate; the other
// then finds the schema current.
TEST_F(PgStoreTest, ConcurrentOpensMigrateOnce) {
  constexpr int kOpeners = 4;
  std::vector<std::thread> threads;
  std::atomic<int> ok{0};
  std::atomic<int> created{0};
  std::atomic<bool> go{false};
  for (int i = 0; i < kOpeners; ++i) {
    threads.emplace_back([&] {
      while (!go) std::this_thread::yield();
      PostgresOptions o;
      o.change_feed = false;
      auto s = OpenPostgresDatabase(url_, o);
      if (s.ok()) {
        ++ok;
        if (s->created_schema) ++created;
      } else {
        ADD_FAILURE() << s.status();
      }
    });
  }
  go = true;
  for (auto& t : threads) t.join();
  EXPECT_EQ(ok.load(), kOpeners);
  EXPECT_EQ(created.load(), 1);
  auto rows =
      SharedPgCluster().Query(db_, "SELECT count(*) FROM schema_migrations");
  ASSERT_OK(rows);
  EXPECT_EQ(*rows, std::to_string(PostgresSchemaVersion()));
}

TEST_F(PgStoreTest, RefusesANewerSchemaAndForeignTables) {
  ASSERT_NE(Open(), nullptr);
  ASSERT_OK(SharedPgCluster().Query(
      db_, "INSERT INTO schema_migrations (version) VALUES (99)"));
  EXPECT_THAT(OpenPostgresStore(url_),
              StatusIs(absl::StatusCode::kFailedPrecondition,
                       HasSubstr("schema version 99")));
  auto other = SharedPgCluster().CreateDatabase();
  ASSERT_OK(other);
  ASSERT_OK(SharedPgCluster().Query(*other, "CREATE TABLE jobs (x integer)"));
  EXPECT_THAT(OpenPostgresStore(SharedPgCluster().Url(*other)),
              StatusIs(absl::StatusCode::kFailedPrecondition,
                       HasSubstr("another application")));
  SharedPgCluster().DropDatabase(*other).IgnoreError();
}

TEST(PgOpen, UnreachableDatabaseFailsAfterTheBoundWithoutThePassword) {
  PostgresOptions o;
  o.connect_timeout_ms = 300;
  const auto t0 = std::chrono::steady_clock::now();
  auto s = OpenPostgresStore("postgresql://vantage:s3cret@127.0.0.1:1/db", o);
  const auto took = std::chrono::steady_clock::now() - t0;
  EXPECT_THAT(s, StatusIs(absl::StatusCode::kUnavailable, HasSubstr("***")));
  EXPECT_THAT(s.status().message(), Not(HasSubstr("s3cret")));
  EXPECT_GE(took, std::chrono::milliseconds(200));
  EXPECT_LT(took, std::chrono::seconds(5));
}

TEST(PgOpen, MasksPasswords) {
  EXPECT_EQ(MaskPassword("postgresql://u:pw@h:5432/db"),
            "postgresql://u:***@h:5432/db");
  EXPECT_EQ(MaskPassword("postgres://u:p@ss:w@h/db?sslmode=require"),
            "postgres://u:***@h/db?sslmode=require");
  EXPECT_EQ(MaskPassword("postgresql://u@h/db"), "postgresql://u@h/db");
  EXPECT_EQ(MaskPassword("postgresql://h/db?user=u&password=pw&x=1"),
            "postgresql://h/db?user=u&password=***&x=1");
  EXPECT_EQ(MaskPassword("host=h password=pw dbname=d"),
            "host=h password=*** dbname=d");
}

// Values a client can send: NUL bytes and invalid UTF-8 in text, 10 MB
// payloads, page tokens beyond int64. Both stores must give the same
// answers (here checked against SQLite's own).
struct HostileOutcome {
  std::string params, label, scene_name, payload, artifact;
  size_t big_event = 0, big_artifact = 0;
  absl::StatusCode huge_token, max_token, negative_token;
  bool operator==(const HostileOutcome&) const = default;
};

HostileOutcome RunHostile(Store& s) {
  HostileOutcome out;
  const std::string nul("a\0b\xff\xfe", 5);
  // Labels: NUL but valid UTF-8 (SQLite carries labels through JSON, which
  // cannot hold invalid UTF-8).
  const std::string nul_utf8("k\0v", 3);
  SceneRecord sc = Scene(std::string("s\0x", 3));
  sc.name = nul;
  EXPECT_OK(s.PutScene(sc));
  out.scene_name = s.GetScene(sc.id).ok() ? s.GetScene(sc.id)->name : "";
  NewJob j = Job(sc.id);
  j.params_json = "{\"x\":\"" + nul + "\"}";
  j.labels = {{nul_utf8, nul_utf8}};
  auto sub = s.SubmitJob(j, 1);
  EXPECT_OK(sub);
  if (!sub.ok()) return out;
  auto got = s.GetJob(sub->job.id);
  EXPECT_OK(got);
  out.params = got->params_json;
  out.label =
      got->labels.count(nul_utf8) ? got->labels.at(nul_utf8) : "missing";
  EXPECT_EQ(got->scene_ids, j.scene_ids);
  JobFilter by_label;
  by_label.labels = {{nul_utf8, nul_utf8}};
  EXPECT_EQ(s.ListJobs(by_label, 10, "")->jobs.size(), 1u);
  const std::string big(10 << 20, '\x01');
  EXPECT_OK(s.AppendEvent(sub->job.id, {}, kEventIntermediate, nul, 2));
  EXPECT_OK(s.AppendEvent(sub->job.id, {}, kEventIntermediate, big, 3));
  auto events = s.ListEvents(sub->job.id, 1, -1);
  EXPECT_OK(events);
  if (events.ok() && events->size() == 2) {
    out.payload = (*events)[0].payload_json;
    out.big_event = (*events)[1].payload_json.size();
    EXPECT_EQ((*events)[1].payload_json, big);
  }
  auto leased = s.LeaseNextJob("w", 4, 1000, {});
  EXPECT_OK(leased);
  if (leased.ok() && leased->has_value()) {
    JobCompletion done;
    done.artifacts.push_back({nul, nul, nul});
    done.artifacts.push_back({"big", "application/octet-stream", big});
    EXPECT_OK(s.CompleteJob(sub->job.id, LeaseOf(**leased), done, 5));
    auto a = s.GetArtifact(sub->job.id, nul);
    out.artifact = a.ok() ? a->data : "";
    auto b = s.GetArtifact(sub->job.id, "big");
    out.big_artifact = b.ok() ? b->data.size() : 0;
  }
  out.huge_token =
      s.ListJobs({}, 10, "99999999999999999999999").status().code();
  out.max_token = s.ListJobs({}, 10, "9223372036854775807").status().code();
  out.negative_token = s.ListScenes(10, "-5").status().code();
  return out;
}

TEST_F(PgStoreTest, HostileValuesBehaveAsInSqlite) {
  auto pg = Open();
  ASSERT_NE(pg, nullptr);
  TempDir dir;
  auto sqlite = OpenSqliteStore(dir.path() + "/vantage.db");
  ASSERT_OK(sqlite);
  const HostileOutcome from_sqlite = RunHostile(**sqlite);
  const HostileOutcome from_pg = RunHostile(*pg);
  EXPECT_EQ(from_pg.params, from_sqlite.params);
  EXPECT_EQ(from_pg.label, from_sqlite.label);
  EXPECT_EQ(from_pg.scene_name, from_sqlite.scene_name);
  EXPECT_EQ(from_pg.payload, from_sqlite.payload);
  EXPECT_EQ(from_pg.artifact, from_sqlite.artifact);
  EXPECT_EQ(from_pg.big_event, size_t{10} << 20);
  EXPECT_EQ(from_pg.big_artifact, size_t{10} << 20);
  EXPECT_TRUE(from_pg == from_sqlite);
  EXPECT_EQ(from_pg.huge_token, absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace vantage::storage
