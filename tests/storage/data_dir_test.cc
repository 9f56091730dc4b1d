#include "storage/data_dir.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "tests/storage/child_process.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace vantage::storage {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::vantage::testing::StatusIs;
using ::vantage::testing::TempDir;

DataDirOptions NoGrace() {
  DataDirOptions o;
  o.orphan_grace = std::chrono::milliseconds(0);
  return o;
}

// Publishes a payload through the BlobStore, as an upload does.
void PutBlob(BlobStore& blobs, const std::string& id) {
  auto w = blobs.NewWriter();
  ASSERT_OK(w);
  ASSERT_OK((*w)->Append("payload of " + id));
  ASSERT_OK((*w)->Commit(id));
}

void PutSceneFor(Store& store, const std::string& blob_id) {
  SceneRecord s;
  s.id = "scene-" + blob_id;
  s.name = s.id;
  s.format = "csv";
  s.blob_id = blob_id;
  ASSERT_OK(store.PutScene(s));
}

// A data dir that has been used: a database and one referenced payload.
void MakeUsedDataDir(const std::string& dir) {
  auto d = OpenDataDir(dir, NoGrace());
  ASSERT_OK(d);
  PutBlob(*d->blobs, "kept");
  PutSceneFor(*d->store, "kept");
}

TEST(OpenDataDir, ANewDirSimplyStarts) {
  TempDir tmp;
  const std::string dir = tmp.File("data");
  auto d = OpenDataDir(dir);
  ASSERT_OK(d);
  EXPECT_TRUE(d->created_database);
  EXPECT_FALSE(d->unclean_previous_stop);
  EXPECT_EQ(d->database_path, dir + "/vantage.db");
  EXPECT_TRUE(fs::is_directory(dir + "/blobs"));
  EXPECT_EQ(d->quarantined_orphans, 0);
  EXPECT_TRUE(d->warnings.empty());
}

TEST(OpenDataDir, AnEmptyBlobsDirWithoutADatabaseStillStarts) {
  TempDir tmp;
  fs::create_directories(tmp.File("blobs"));
  fs::create_directories(tmp.File("tmp"));
  std::ofstream(tmp.File("tmp/leftover-upload")) << "x";
  auto d = OpenDataDir(tmp.path());
  ASSERT_OK(d);
  EXPECT_TRUE(d->created_database);
}

TEST(OpenDataDir, RefusesToCreateADatabaseNextToPayloads) {
  for (const bool empty_file : {false, true}) {
    SCOPED_TRACE(empty_file ? "vantage.db empty" : "vantage.db missing");
    TempDir tmp;
    MakeUsedDataDir(tmp.path());
    fs::remove(tmp.File("vantage.db"));
    if (empty_file) std::ofstream(tmp.File("vantage.db")).close();
    auto d = OpenDataDir(tmp.path(), NoGrace());
    EXPECT_THAT(d, StatusIs(absl::StatusCode::kFailedPrecondition,
                            HasSubstr("refusing to create a new database")));
    EXPECT_THAT(d.status().message(), HasSubstr("1 scene payload(s)"));
    EXPECT_THAT(d.status().message(), HasSubstr("move blobs/ out"));
    // Nothing touched: the payload is where it was, no database appeared.
    EXPECT_TRUE(fs::exists(tmp.File("blobs/kept")));
    EXPECT_EQ(fs::exists(tmp.File("vantage.db")), empty_file);
    if (empty_file) {
      EXPECT_EQ(fs::file_size(tmp.File("vantage.db")), 0u);
    }
  }
}

// A valid SQLite file without tables is as new as a missing one.
TEST(OpenDataDir, RefusesAnEmptySqliteFileNextToPayloads) {
  TempDir tmp;
  MakeUsedDataDir(tmp.path());
  fs::remove(tmp.File("vantage.db"));
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(tmp.File("vantage.db").c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE t (x); DROP TABLE t;", nullptr,
                         nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  ASSERT_GT(fs::file_size(tmp.File("vantage.db")), 0u);
  EXPECT_THAT(OpenDataDir(tmp.path(), NoGrace()),
              StatusIs(absl::StatusCode::kFailedPrecondition,
                       HasSubstr("refusing to create a new database")));
  EXPECT_TRUE(fs::exists(tmp.File("blobs/kept")));
}

TEST(OpenDataDir, QuarantinesOrphansInsteadOfDeletingThem) {
  TempDir tmp;
  MakeUsedDataDir(tmp.path());
  {
    auto blobs = BlobStore::Open(tmp.path());
    ASSERT_OK(blobs);
    PutBlob(**blobs, "orphan");  // published, row never inserted
  }
  auto d = OpenDataDir(tmp.path(), NoGrace());
  ASSERT_OK(d);
  EXPECT_FALSE(d->created_database);
  EXPECT_EQ(d->quarantined_orphans, 1);
  EXPECT_FALSE(fs::exists(tmp.File("blobs/orphan")));
  std::ifstream in(tmp.File("quarantine/orphan"));
  std::string content((std::istreambuf_iterator<char>(in)),
                      std::istreambuf_iterator<char>());
  EXPECT_EQ(content, "payload of orphan");
  EXPECT_TRUE(fs::exists(tmp.File("blobs/kept")));
  EXPECT_THAT(*d->blobs->List(), ::testing::ElementsAre("kept"));
}

TEST(OpenDataDir, QuarantineNeverOverwritesAnEarlierOrphan) {
  TempDir tmp;
  MakeUsedDataDir(tmp.path());
  for (int round = 0; round < 2; ++round) {
    {
      auto blobs = BlobStore::Open(tmp.path());
      ASSERT_OK(blobs);
      PutBlob(**blobs, "orphan");
    }
    auto d = OpenDataDir(tmp.path(), NoGrace());
    ASSERT_OK(d);
    EXPECT_EQ(d->quarantined_orphans, 1);
  }
  EXPECT_TRUE(fs::exists(tmp.File("quarantine/orphan")));
  EXPECT_TRUE(fs::exists(tmp.File("quarantine/orphan.1")));
}

TEST(OpenDataDir, KeepsOrphansYoungerThanTheGracePeriod) {
  TempDir tmp;
  MakeUsedDataDir(tmp.path());
  {
    auto blobs = BlobStore::Open(tmp.path());
    ASSERT_OK(blobs);
    PutBlob(**blobs, "upload-in-flight");
  }
  auto d = OpenDataDir(tmp.path());  // default grace: 1 hour
  ASSERT_OK(d);
  EXPECT_EQ(d->quarantined_orphans, 0);
  EXPECT_EQ(d->recent_orphans_kept, 1);
  EXPECT_TRUE(fs::exists(tmp.File("blobs/upload-in-flight")));
}

TEST(OpenDataDir, NamesADataDirItCannotWrite) {
  TempDir tmp;
  MakeUsedDataDir(tmp.path());
  if (::geteuid() == 0) {
    ASSERT_EQ(::chmod(tmp.path().c_str(), 0755), 0);
  } else {
    ASSERT_EQ(::chmod(tmp.path().c_str(), 0555), 0);
  }
  auto out = ::vantage::testing::RunAsUnprivileged([&] {
    auto d = OpenDataDir(tmp.path(), NoGrace());
    return d.ok() ? std::string("OK") : d.status().ToString();
  });
  ::chmod(tmp.path().c_str(), 0755);
  ASSERT_TRUE(out.has_value());
  if (out->rfind("SKIP", 0) == 0) GTEST_SKIP() << *out;
  EXPECT_THAT(*out, HasSubstr("FAILED_PRECONDITION"));
  EXPECT_THAT(*out, HasSubstr("is not writable"));
}

}  // namespace
}  // namespace vantage::storage
