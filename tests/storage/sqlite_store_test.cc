// The SQLite store: the conformance suite, plus what only SQLite has
// (files, migrations, WAL, quick_check, the clean-shutdown marker).

#include "storage/sqlite/sqlite_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "storage/sqlite/schema.h"
#include "tests/storage/child_process.h"
#include "tests/storage/store_conformance.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace vantage::storage {
namespace {

using ::testing::_;
using ::testing::HasSubstr;
using ::vantage::testing::RunAsUnprivileged;
using ::vantage::testing::RunInChild;
using ::vantage::testing::StatusIs;
using ::vantage::testing::TempDir;

INSTANTIATE_TEST_SUITE_P(Sqlite, StoreConformanceTest,
                         ::testing::Values(StoreFactory{
                             "Sqlite",
                             [](const std::string& dir) {
                               return OpenSqliteStore(dir + "/vantage.db");
                             }}),
                         StoreFactoryName);

SceneRecord Scene(const std::string& id) {
  SceneRecord s;
  s.id = id;
  s.name = "name-" + id;
  s.format = "csv";
  s.blob_id = id;
  return s;
}

NewJob Job(const std::string& scene) {
  NewJob j;
  j.type = "route";
  j.scene_ids = {scene};
  j.params_json = "{}";
  return j;
}

// Runs SQL on the file with a plain connection (no vantage code).
void RawExec(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  EXPECT_EQ(rc, SQLITE_OK) << (err ? err : "") << " in " << sql;
  sqlite3_free(err);
  sqlite3_close(db);
}

int64_t RawInt(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr), SQLITE_OK);
  int64_t v = -1;
  if (sqlite3_step(st) == SQLITE_ROW) v = sqlite3_column_int64(st, 0);
  sqlite3_finalize(st);
  sqlite3_close(db);
  return v;
}

// Opens the database in a child process, writes, and exits without closing
// it: what kill -9 or a crash leaves behind.
void StopUncleanly(const std::string& path) {
  auto out = RunInChild([&]() -> std::string {
    auto s = OpenSqliteStore(path);
    if (!s.ok()) return std::string(s.status().message());
    absl::Status put = (*s)->PutScene(Scene("from-the-crashed-process"));
    // Never destroyed: the child _exits with the database open.
    static std::unique_ptr<Store> never_closed;
    never_closed = std::move(*s);
    return put.ok() ? "ok" : std::string(put.message());
  });
  ASSERT_TRUE(out.has_value());
  ASSERT_EQ(*out, "ok");
}

// Overwrites table pages (not the header) in the middle of the file.
void CorruptMiddle(const std::string& path) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(4096 + 100);
  const std::string junk(6000, '\x5a');
  f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
}

void FillScenes(const std::string& path, int n) {
  auto s = OpenSqliteStore(path);
  ASSERT_OK(s);
  for (int i = 0; i < n; ++i) {
    ASSERT_OK((*s)->PutScene(Scene("scene-" + std::to_string(i))));
  }
}

TEST(OpenSqliteStore, CreatesThenReopensAndKeepsData) {
  TempDir dir;
  std::string id;
  {
    auto s = OpenSqliteDatabase(dir.File("v.db"));
    ASSERT_OK(s);
    EXPECT_TRUE(s->info.created_database);
    EXPECT_FALSE(s->info.unclean_previous_stop);
    EXPECT_FALSE(s->info.ran_quick_check);
    ASSERT_OK(s->store->PutScene(Scene("x")));
    auto j = s->store->SubmitJob(Job("x"), 1);
    ASSERT_OK(j);
    id = j->job.id;
  }
  auto s = OpenSqliteDatabase(dir.File("v.db"));
  ASSERT_OK(s);
  EXPECT_FALSE(s->info.created_database);
  EXPECT_OK(s->store->GetJob(id));
  EXPECT_EQ(SqliteSchemaVersion(), 3);
}

TEST(OpenSqliteStore, AcceptsAnEmptyFileAsNew) {
  TempDir dir;
  std::ofstream(dir.File("v.db")).close();
  auto s = OpenSqliteDatabase(dir.File("v.db"));
  ASSERT_OK(s);
  EXPECT_TRUE(s->info.created_database);
}

TEST(OpenSqliteStore, RefusesAFileThatIsNotADatabase) {
  TempDir dir;
  std::ofstream(dir.File("v.db")) << std::string(8192, 'x');
  EXPECT_THAT(OpenSqliteStore(dir.File("v.db")),
              StatusIs(absl::StatusCode::kFailedPrecondition,
                       HasSubstr("not a usable SQLite database")));
  // Untouched: still the same bytes.
  std::ifstream in(dir.File("v.db"));
  std::string content((std::istreambuf_iterator<char>(in)),
                      std::istreambuf_iterator<char>());
  EXPECT_EQ(content, std::string(8192, 'x'));
}

TEST(OpenSqliteStore, RefusesAnotherApplicationsDatabase) {
  TempDir dir;
  RawExec(
      dir.File("v.db"),
      "CREATE TABLE accounts (id INTEGER); INSERT INTO accounts VALUES (1);");
  EXPECT_THAT(OpenSqliteStore(dir.File("v.db")),
              StatusIs(absl::StatusCode::kFailedPrecondition,
                       HasSubstr("another application")));
}

TEST(OpenSqliteStore, RefusesANewerSchema) {
  TempDir dir;
  { ASSERT_OK(OpenSqliteStore(dir.File("v.db"))); }
  RawExec(dir.File("v.db"), "PRAGMA user_version = 99");
  EXPECT_THAT(OpenSqliteStore(dir.File("v.db")),
              StatusIs(absl::StatusCode::kFailedPrecondition,
                       HasSubstr("schema version 99")));
}

// --- quick_check policy ---

TEST(OpenSqliteStore, SkipsQuickCheckAfterACleanStop) {
  TempDir dir;
  FillScenes(dir.File("v.db"), 10);
  auto s = OpenSqliteDatabase(dir.File("v.db"));
  ASSERT_OK(s);
  EXPECT_FALSE(s->info.unclean_previous_stop);
  EXPECT_FALSE(s->info.ran_quick_check);
}

TEST(OpenSqliteStore, RunsQuickCheckAfterAnUncleanStop) {
  TempDir dir;
  FillScenes(dir.File("v.db"), 10);
  StopUncleanly(dir.File("v.db"));
  {
    auto s = OpenSqliteDatabase(dir.File("v.db"));
    ASSERT_OK(s);
    EXPECT_TRUE(s->info.unclean_previous_stop);
    EXPECT_TRUE(s->info.ran_quick_check);
    // The crashed process's acknowledged write survived (WAL recovery).
    EXPECT_OK(s->store->GetScene("from-the-crashed-process"));
  }
  // This process stopped cleanly: the next start is quick again.
  auto s = OpenSqliteDatabase(dir.File("v.db"));
  ASSERT_OK(s);
  EXPECT_FALSE(s->info.ran_quick_check);
}

TEST(OpenSqliteStore, RefusesACorruptDatabaseAfterAnUncleanStop) {
  TempDir dir;
  FillScenes(dir.File("v.db"), 200);
  StopUncleanly(dir.File("v.db"));
  CorruptMiddle(dir.File("v.db"));
  auto s = OpenSqliteStore(dir.File("v.db"));
  EXPECT_THAT(
      s, StatusIs(absl::StatusCode::kDataLoss, HasSubstr("refusing to start")));
}

TEST(OpenSqliteStore, AlwaysPolicyRefusesACorruptDatabaseAfterACleanStop) {
  TempDir dir;
  FillScenes(dir.File("v.db"), 200);
  CorruptMiddle(dir.File("v.db"));
  SqliteOptions o;
  o.quick_check = QuickCheckPolicy::kAlways;
  auto s = OpenSqliteDatabase(dir.File("v.db"), o);
  EXPECT_THAT(
      s, StatusIs(absl::StatusCode::kDataLoss, HasSubstr("refusing to start")));
}

// --- WAL ---

TEST(OpenSqliteStore, UsesWalAndRefusesADatabaseWhereWalDoesNotTake) {
  TempDir dir;
  { ASSERT_OK(OpenSqliteStore(dir.File("v.db"))); }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(dir.File("v.db").c_str(), &db), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "PRAGMA journal_mode", -1, &st, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(st, 0)),
               "wal");
  sqlite3_finalize(st);
  sqlite3_close(db);
  // An in-memory database answers "memory" to the pragma; the old open
  // ignored the answer and ran without WAL.
  EXPECT_THAT(OpenSqliteStore(":memory:"),
              StatusIs(absl::StatusCode::kFailedPrecondition,
                       HasSubstr("journal_mode = WAL did not take")));
}

// --- migrations ---

// A database as version 1 wrote it (the shipped v1 migration, verbatim),
// with data, including a job an old vantaged re-queued after its cancel.
TEST(OpenSqliteStore, MigratesAVersion1DatabaseForward) {
  TempDir dir;
  const std::string path = dir.File("v.db");
  RawExec(path, "PRAGMA journal_mode = WAL");
  RawExec(path, std::string("BEGIN;") + sqlite::MigrationSql(0) +
                    "PRAGMA user_version = 1;"
                    "PRAGMA application_id = " +
                    std::to_string(sqlite::kApplicationId) +
                    ";"
                    "INSERT INTO scenes VALUES ('s1', 'n', 4, 'csv', "
                    "'EPSG:4326', 3, 'abc', 'b1', '{}', 1);"
                    "INSERT INTO jobs (id, type, state, params_json, "
                    "max_attempts, created_at_ms, last_event_seq, attempt, "
                    "cancel_requested) VALUES "
                    "('job-old', 'route', 1, '{}', 3, 1, 0, 1, 1),"
                    "('job-ok', 'route', 1, '{}', 3, 2, 0, 0, 0);"
                    "INSERT INTO job_scenes VALUES ('job-old', 0, 's1'),"
                    "('job-ok', 0, 's1');"
                    "COMMIT;");
  ASSERT_EQ(RawInt(path, "PRAGMA user_version"), 1);
  {
    auto s = OpenSqliteDatabase(path);
    ASSERT_OK(s);
    Store& store = *s->store;
    // v1 had no clean-shutdown marker: unknown, so the file is checked.
    EXPECT_TRUE(s->info.ran_quick_check);
    EXPECT_FALSE(s->info.created_database);
    auto scene = store.GetScene("s1");
    ASSERT_OK(scene);
    EXPECT_EQ(scene->idempotency_key, "");
    auto old = store.GetJob("job-old");
    ASSERT_OK(old);
    EXPECT_TRUE(old->labels.empty());
    EXPECT_THAT(old->scene_ids, ::testing::ElementsAre("s1"));
    // New capabilities work on the migrated file.
    SceneRecord keyed = Scene("s2");
    keyed.idempotency_key = "k";
    ASSERT_OK(store.PutScene(keyed));
    NewJob labelled = Job("s1");
    labelled.labels = {{"work_order", "WO-1"}};
    ASSERT_OK(store.SubmitJob(labelled, 3));
    // The old re-queued-after-cancel job is ended, never started again.
    auto leased = store.LeaseNextJob("w", 10, 1000, {});
    ASSERT_OK(leased);
    ASSERT_TRUE(leased->has_value());
    EXPECT_EQ((*leased)->id, "job-ok");
    // v3: the migrated job got its first fencing token.
    EXPECT_EQ((*leased)->lease_token, 1);
    EXPECT_EQ(store.GetJob("job-old")->state, JobState::kCancelled);
  }
  EXPECT_EQ(RawInt(path, "PRAGMA user_version"), 3);
  auto again = OpenSqliteDatabase(path);
  ASSERT_OK(again);
  EXPECT_FALSE(again->info.ran_quick_check);
}

// --- read-only files and directories ---
//
// Root ignores permission bits, so these run the open in a child process
// as `nobody` when the tests run as root. They prove the checks on real
// permission denials; a read-only mount (EROFS) goes through the same
// faccessat/create probes but is not exercised here.

std::string OpenAndDescribe(const std::string& path) {
  auto s = OpenSqliteStore(path);
  if (s.ok()) {
    absl::Status put = (*s)->PutScene(Scene("after-open"));
    return put.ok() ? "OK" : "OPENED, WRITE FAILED: " + put.ToString();
  }
  return s.status().ToString();
}

TEST(OpenSqliteStore, NamesAReadOnlyDatabaseFile) {
  TempDir dir;
  FillScenes(dir.File("v.db"), 1);
  if (::geteuid() == 0) {
    // The directory is nobody's, the file stays root's 0644.
    ASSERT_EQ(::chown(dir.path().c_str(), ::vantage::testing::kNobody,
                      ::vantage::testing::kNobody),
              0);
  } else {
    ASSERT_EQ(::chmod(dir.File("v.db").c_str(), 0444), 0);
  }
  auto out =
      RunAsUnprivileged([&] { return OpenAndDescribe(dir.File("v.db")); });
  ASSERT_TRUE(out.has_value());
  if (out->rfind("SKIP", 0) == 0) GTEST_SKIP() << *out;
  // The old open started and failed every write.
  EXPECT_THAT(*out, HasSubstr("FAILED_PRECONDITION"));
  EXPECT_THAT(*out, HasSubstr("v.db is read-only (permissions"));
  EXPECT_THAT(*out, HasSubstr("make it writable for the vantaged user"));
}

TEST(OpenSqliteStore, NamesAReadOnlyDirectoryInsteadOfABrokenDatabase) {
  TempDir dir;
  FillScenes(dir.File("v.db"), 1);
  if (::geteuid() == 0) {
    // The file is nobody's, the directory stays root's.
    ASSERT_EQ(::chmod(dir.path().c_str(), 0755), 0);
    ASSERT_EQ(::chown(dir.File("v.db").c_str(), ::vantage::testing::kNobody,
                      ::vantage::testing::kNobody),
              0);
  } else {
    ASSERT_EQ(::chmod(dir.path().c_str(), 0555), 0);
  }
  auto out =
      RunAsUnprivileged([&] { return OpenAndDescribe(dir.File("v.db")); });
  ::chmod(dir.path().c_str(), 0755);
  ASSERT_TRUE(out.has_value());
  if (out->rfind("SKIP", 0) == 0) GTEST_SKIP() << *out;
  // The old open called this "not a usable SQLite database ... Move it
  // away".
  EXPECT_THAT(*out, HasSubstr("FAILED_PRECONDITION"));
  EXPECT_THAT(*out, HasSubstr("is not writable"));
  EXPECT_THAT(*out, HasSubstr("the database itself is fine"));
  EXPECT_THAT(*out, ::testing::Not(HasSubstr("Move it away")));
}

}  // namespace
}  // namespace vantage::storage
