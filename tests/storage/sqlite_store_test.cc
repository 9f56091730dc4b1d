#include "storage/sqlite/sqlite_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <fstream>
#include <thread>

#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace vantage::storage {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::StatusIs;
using ::vantage::testing::TempDir;

SceneRecord Scene(const std::string& id) {
  SceneRecord s;
  s.id = id;
  s.name = "name-" + id;
  s.kind = SceneKind::kWaypoints;
  s.format = "csv";
  s.crs = "EPSG:28992";
  s.size_bytes = 42;
  s.sha256 = "abc";
  s.blob_id = id;
  s.stats_json = "{\"element_count\":\"3\"}";
  s.created_at_ms = 1000;
  return s;
}

NewJob Job(const std::string& scene, const std::string& key = "") {
  NewJob j;
  j.type = "route";
  j.scene_ids = {scene};
  j.params_json = "{\"seed\":\"7\",\"time_budget_s\":1.5}";
  j.idempotency_key = key;
  j.max_attempts = 2;
  return j;
}

class SqliteStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto s = OpenSqliteStore(dir_.File("v.db"));
    ASSERT_OK(s);
    store_ = std::move(*s);
    ASSERT_OK(store_->PutScene(Scene("s1")));
  }
  TempDir dir_;
  std::unique_ptr<Store> store_;
};

TEST_F(SqliteStoreTest, ScenesRoundTrip) {
  auto s = store_->GetScene("s1");
  ASSERT_OK(s);
  EXPECT_EQ(s->name, "name-s1");
  EXPECT_EQ(s->kind, SceneKind::kWaypoints);
  EXPECT_EQ(s->stats_json, "{\"element_count\":\"3\"}");
  EXPECT_THAT(store_->GetScene("nope"), StatusIs(absl::StatusCode::kNotFound, HasSubstr("nope")));
  EXPECT_THAT(store_->PutScene(Scene("s1")), StatusIs(absl::StatusCode::kAlreadyExists, ::testing::_));
}

TEST_F(SqliteStoreTest, ListsScenesNewestFirstInPages) {
  for (int i = 2; i <= 5; ++i) ASSERT_OK(store_->PutScene(Scene("s" + std::to_string(i))));
  auto p1 = store_->ListScenes(3, "");
  ASSERT_OK(p1);
  ASSERT_EQ(p1->scenes.size(), 3u);
  EXPECT_EQ(p1->scenes[0].id, "s5");
  ASSERT_FALSE(p1->next_page_token.empty());
  auto p2 = store_->ListScenes(3, p1->next_page_token);
  ASSERT_OK(p2);
  ASSERT_EQ(p2->scenes.size(), 2u);
  EXPECT_EQ(p2->scenes[1].id, "s1");
  EXPECT_TRUE(p2->next_page_token.empty());
  EXPECT_THAT(store_->ListScenes(0, ""), StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  EXPECT_THAT(store_->ListScenes(5, "garbage"), StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

TEST_F(SqliteStoreTest, SubmitStoresParamsVerbatimWithAQueuedEvent) {
  auto out = store_->SubmitJob(Job("s1"), 2000);
  ASSERT_OK(out);
  EXPECT_TRUE(out->created);
  EXPECT_EQ(out->job.state, JobState::kQueued);
  EXPECT_EQ(out->job.params_json, Job("s1").params_json);
  EXPECT_THAT(out->job.scene_ids, ::testing::ElementsAre("s1"));
  auto events = store_->ListEvents(out->job.id, 0, 10);
  ASSERT_OK(events);
  ASSERT_EQ(events->size(), 1u);
  EXPECT_EQ((*events)[0].seq, 1);
  EXPECT_EQ((*events)[0].kind, kEventState);
  EXPECT_THAT((*events)[0].payload_json, HasSubstr("QUEUED"));
}

TEST_F(SqliteStoreTest, SubmitRejectsUnknownScenes) {
  EXPECT_THAT(store_->SubmitJob(Job("missing"), 1), StatusIs(absl::StatusCode::kNotFound, HasSubstr("missing")));
}

TEST_F(SqliteStoreTest, IdempotencyKeyReturnsTheSameJob) {
  auto a = store_->SubmitJob(Job("s1", "k1"), 1);
  auto b = store_->SubmitJob(Job("s1", "k1"), 2);
  ASSERT_OK(a);
  ASSERT_OK(b);
  EXPECT_TRUE(a->created);
  EXPECT_FALSE(b->created);
  EXPECT_EQ(a->job.id, b->job.id);
  auto c = store_->SubmitJob(Job("s1", "k2"), 3);
  ASSERT_OK(c);
  EXPECT_NE(c->job.id, a->job.id);
}

TEST_F(SqliteStoreTest, LeaseHeartbeatComplete) {
  auto sub = store_->SubmitJob(Job("s1"), 1);
  ASSERT_OK(sub);
  auto none = store_->LeaseNextJob("w", 10, 1000);
  ASSERT_OK(none);
  ASSERT_TRUE(none->has_value());
  const JobRecord& j = **none;
  EXPECT_EQ(j.state, JobState::kRunning);
  EXPECT_EQ(j.attempt, 1);
  EXPECT_EQ(j.lease_owner, "w");
  EXPECT_EQ(j.lease_expires_at_ms, 1010);
  auto again = store_->LeaseNextJob("w2", 11, 1000);
  ASSERT_OK(again);
  EXPECT_FALSE(again->has_value());

  auto hb = store_->Heartbeat(j.id, "w", 500, 1000);
  ASSERT_OK(hb);
  EXPECT_FALSE(*hb);
  EXPECT_THAT(store_->Heartbeat(j.id, "intruder", 500, 1000),
              StatusIs(absl::StatusCode::kFailedPrecondition, HasSubstr("lost")));
  EXPECT_THAT(store_->AppendEvent(j.id, "intruder", kEventProgress, "{}", 501),
              StatusIs(absl::StatusCode::kFailedPrecondition, ::testing::_));
  ASSERT_OK(store_->AppendEvent(j.id, "w", kEventProgress, "{\"stage\":\"x\"}", 502));

  JobCompletion done;
  done.result_json = "{\"mission_count\":1}";
  done.artifacts.push_back({"mission/0", "application/json", std::string("\0bin", 4)});
  done.events.emplace_back(kEventState, StateEventJson(JobState::kSucceeded, 1, ""));
  EXPECT_THAT(store_->CompleteJob(j.id, "intruder", done, 600),
              StatusIs(absl::StatusCode::kFailedPrecondition, ::testing::_));
  ASSERT_OK(store_->CompleteJob(j.id, "w", done, 600));
  auto fin = store_->GetJob(j.id);
  ASSERT_OK(fin);
  EXPECT_EQ(fin->state, JobState::kSucceeded);
  EXPECT_EQ(fin->progress_json, "{\"stage\":\"x\"}");
  EXPECT_EQ(fin->last_event_seq, 4);  // queued, running, progress, succeeded
  auto art = store_->GetArtifact(j.id, "mission/0");
  ASSERT_OK(art);
  EXPECT_EQ(art->data, std::string("\0bin", 4));
  EXPECT_THAT(store_->GetArtifact(j.id, "mission/9"), StatusIs(absl::StatusCode::kNotFound, ::testing::_));
}

TEST_F(SqliteStoreTest, ExpiredLeasesAreRequeuedThenFailedAfterMaxAttempts) {
  auto sub = store_->SubmitJob(Job("s1"), 1);  // max_attempts 2
  ASSERT_OK(sub);
  ASSERT_OK(store_->LeaseNextJob("w1", 100, 1000));
  auto n = store_->ReapExpiredLeases(1099);  // not yet expired
  ASSERT_OK(n);
  EXPECT_EQ(*n, 0);
  n = store_->ReapExpiredLeases(1101);
  ASSERT_OK(n);
  EXPECT_EQ(*n, 1);
  auto j = store_->GetJob(sub->job.id);
  EXPECT_EQ(j->state, JobState::kQueued);
  EXPECT_EQ(j->attempt, 1);
  EXPECT_EQ(j->params_json, Job("s1").params_json);  // byte for byte

  auto second = store_->LeaseNextJob("w2", 2000, 1000);
  ASSERT_OK(second);
  ASSERT_TRUE(second->has_value());
  EXPECT_EQ((*second)->attempt, 2);
  // The first worker comes back from the dead: it no longer owns the job.
  EXPECT_THAT(store_->Heartbeat(j->id, "w1", 2001, 1000),
              StatusIs(absl::StatusCode::kFailedPrecondition, ::testing::_));
  n = store_->ReapExpiredLeases(5000);
  ASSERT_OK(n);
  j = store_->GetJob(sub->job.id);
  EXPECT_EQ(j->state, JobState::kFailed);
  EXPECT_THAT(j->error, HasSubstr("attempt 2 of 2"));
  auto events = store_->ListEvents(j->id, 0, 100);
  ASSERT_OK(events);
  EXPECT_THAT(events->back().payload_json, HasSubstr("FAILED"));
}

TEST_F(SqliteStoreTest, ReleaseDoesNotCountTheAttempt) {
  auto sub = store_->SubmitJob(Job("s1"), 1);
  ASSERT_OK(store_->LeaseNextJob("w", 10, 1000));
  ASSERT_OK(store_->ReleaseJob(sub->job.id, "w", "shutdown", 20));
  auto j = store_->GetJob(sub->job.id);
  EXPECT_EQ(j->state, JobState::kQueued);
  EXPECT_EQ(j->attempt, 0);
}

TEST_F(SqliteStoreTest, CancelQueuedAtOnceRunningCooperatively) {
  auto a = store_->SubmitJob(Job("s1"), 1);
  auto b = store_->SubmitJob(Job("s1"), 2);
  auto leased = store_->LeaseNextJob("w", 3, 1000);  // takes a (oldest)
  ASSERT_OK(leased);
  EXPECT_EQ((*leased)->id, a->job.id);
  auto cb = store_->RequestCancel(b->job.id, 4);
  ASSERT_OK(cb);
  EXPECT_EQ(cb->state, JobState::kCancelled);
  auto ca = store_->RequestCancel(a->job.id, 5);
  ASSERT_OK(ca);
  EXPECT_EQ(ca->state, JobState::kRunning);
  EXPECT_TRUE(ca->cancel_requested);
  auto hb = store_->Heartbeat(a->job.id, "w", 6, 1000);
  ASSERT_OK(hb);
  EXPECT_TRUE(*hb);
  EXPECT_THAT(store_->RequestCancel(b->job.id, 7),
              StatusIs(absl::StatusCode::kFailedPrecondition, HasSubstr("already ended")));
}

TEST_F(SqliteStoreTest, DeleteSceneRefusedWhileAJobUsesIt) {
  auto a = store_->SubmitJob(Job("s1"), 1);
  EXPECT_THAT(store_->DeleteScene("s1"), StatusIs(absl::StatusCode::kFailedPrecondition, HasSubstr(a->job.id)));
  ASSERT_OK(store_->RequestCancel(a->job.id, 2));
  auto del = store_->DeleteScene("s1");
  ASSERT_OK(del);
  EXPECT_EQ(del->blob_id, "s1");
  EXPECT_THAT(store_->DeleteScene("s1"), StatusIs(absl::StatusCode::kNotFound, ::testing::_));
  // History keeps the id.
  EXPECT_THAT(store_->GetJob(a->job.id)->scene_ids, ::testing::ElementsAre("s1"));
}

TEST_F(SqliteStoreTest, ListsJobsByState) {
  auto a = store_->SubmitJob(Job("s1"), 1);
  auto b = store_->SubmitJob(Job("s1"), 2);
  ASSERT_OK(store_->RequestCancel(a->job.id, 3));
  auto queued = store_->ListJobs(JobState::kQueued, 10, "");
  ASSERT_OK(queued);
  ASSERT_EQ(queued->jobs.size(), 1u);
  EXPECT_EQ(queued->jobs[0].id, b->job.id);
  auto all = store_->ListJobs(std::nullopt, 1, "");
  ASSERT_OK(all);
  EXPECT_EQ(all->jobs[0].id, b->job.id);
  auto next = store_->ListJobs(std::nullopt, 1, all->next_page_token);
  ASSERT_OK(next);
  EXPECT_EQ(next->jobs[0].id, a->job.id);
}

TEST_F(SqliteStoreTest, EventsResumeAfterASequenceNumber) {
  auto a = store_->SubmitJob(Job("s1"), 1);
  for (int i = 0; i < 5; ++i) ASSERT_OK(store_->AppendEvent(a->job.id, "", kEventIntermediate, "{}", 2));
  auto tail = store_->ListEvents(a->job.id, 3, 100);
  ASSERT_OK(tail);
  ASSERT_EQ(tail->size(), 3u);
  EXPECT_EQ((*tail)[0].seq, 4);
  EXPECT_EQ((*tail)[2].seq, 6);
}

TEST_F(SqliteStoreTest, ConcurrentWritersLoseNothing) {
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 20; ++i) {
        if (!store_->SubmitJob(Job("s1", "t" + std::to_string(t) + "-" + std::to_string(i)), i).ok()) {
          ++failures;
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  auto all = store_->ListJobs(std::nullopt, 1000, "");
  ASSERT_OK(all);
  EXPECT_EQ(all->jobs.size(), 160u);
}

TEST(OpenSqliteStore, ReopensAndKeepsData) {
  TempDir dir;
  std::string id;
  {
    auto s = OpenSqliteStore(dir.File("v.db"));
    ASSERT_OK(s);
    ASSERT_OK((*s)->PutScene(Scene("x")));
    auto j = (*s)->SubmitJob(Job("x"), 1);
    ASSERT_OK(j);
    id = j->job.id;
  }
  auto s = OpenSqliteStore(dir.File("v.db"));
  ASSERT_OK(s);
  EXPECT_OK((*s)->GetJob(id));
  EXPECT_EQ(SqliteSchemaVersion(), 1);
}

TEST(OpenSqliteStore, AcceptsAnEmptyFileAsNew) {
  TempDir dir;
  std::ofstream(dir.File("v.db")).close();
  EXPECT_OK(OpenSqliteStore(dir.File("v.db")));
}

TEST(OpenSqliteStore, RefusesAFileThatIsNotADatabase) {
  TempDir dir;
  std::ofstream(dir.File("v.db")) << std::string(8192, 'x');
  EXPECT_THAT(OpenSqliteStore(dir.File("v.db")),
              StatusIs(absl::StatusCode::kFailedPrecondition, HasSubstr("not a usable SQLite database")));
  // Untouched: still the same bytes.
  std::ifstream in(dir.File("v.db"));
  std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(content, std::string(8192, 'x'));
}

TEST(OpenSqliteStore, RefusesAnotherApplicationsDatabase) {
  TempDir dir;
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(dir.File("v.db").c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE accounts (id INTEGER); INSERT INTO accounts VALUES (1);",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  EXPECT_THAT(OpenSqliteStore(dir.File("v.db")),
              StatusIs(absl::StatusCode::kFailedPrecondition, HasSubstr("another application")));
}

TEST(OpenSqliteStore, RefusesACorruptDatabase) {
  TempDir dir;
  {
    auto s = OpenSqliteStore(dir.File("v.db"));
    ASSERT_OK(s);
    for (int i = 0; i < 200; ++i) ASSERT_OK((*s)->PutScene(Scene("scene-" + std::to_string(i))));
  }
  // Overwrite the middle of the file (table pages, not the header).
  std::fstream f(dir.File("v.db"), std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(4096 + 100);
  const std::string junk(6000, '\x5a');
  f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  f.close();
  auto s = OpenSqliteStore(dir.File("v.db"));
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(std::string(s.status().message()), HasSubstr("refusing to start"));
}

TEST(OpenSqliteStore, RefusesANewerSchema) {
  TempDir dir;
  { ASSERT_OK(OpenSqliteStore(dir.File("v.db"))); }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(dir.File("v.db").c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "PRAGMA user_version = 99", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  EXPECT_THAT(OpenSqliteStore(dir.File("v.db")),
              StatusIs(absl::StatusCode::kFailedPrecondition, HasSubstr("schema version 99")));
}

}  // namespace
}  // namespace vantage::storage
