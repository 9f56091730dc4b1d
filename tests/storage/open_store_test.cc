// Choosing the store from vantaged's --store URL (storage/open_store.h),
// against SQLite and the binary's private PostgreSQL (pg_cluster.h).

#include "storage/open_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "tests/support/pg_cluster.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace vantage::storage {
namespace {

using ::testing::_;
using ::testing::HasSubstr;
using ::vantage::testing::SharedPgCluster;
using ::vantage::testing::StatusIs;
using ::vantage::testing::TempDir;

TEST(ParseStoreUrl, SqliteByDefaultPathOrScheme) {
  auto empty = ParseStoreUrl("", "/d");
  ASSERT_OK(empty);
  EXPECT_EQ(empty->backend, StoreBackend::kSqlite);
  EXPECT_EQ(empty->target, "/d/vantage.db");
  EXPECT_EQ(ParseStoreUrl("sqlite:", "/d")->target, "/d/vantage.db");
  EXPECT_EQ(ParseStoreUrl("sqlite:/x/y.db", "/d")->target, "/x/y.db");
  EXPECT_EQ(ParseStoreUrl("sqlite:///x/y.db", "/d")->target, "/x/y.db");
  auto path = ParseStoreUrl("rel/v.db", "/d");
  EXPECT_EQ(path->backend, StoreBackend::kSqlite);
  EXPECT_EQ(path->target, "rel/v.db");
}

TEST(ParseStoreUrl, PostgresUrlsAndUnknownSchemes) {
  for (const char* url : {"postgresql://u:pw@h/db", "postgres://h/db"}) {
    auto loc = ParseStoreUrl(url, "/d");
    ASSERT_OK(loc);
    EXPECT_EQ(loc->backend, StoreBackend::kPostgres);
    EXPECT_EQ(loc->target, url);
  }
  EXPECT_THAT(ParseStoreUrl("mysql://h/db", "/d"),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("mysql")));
}

TEST(DescribeStore, MasksThePassword) {
  EXPECT_EQ(DescribeStore(*ParseStoreUrl("postgresql://u:pw@h:1/db", "/d")),
            "postgresql postgresql://u:***@h:1/db");
  EXPECT_EQ(DescribeStore(*ParseStoreUrl("", "/d")), "sqlite /d/vantage.db");
  EXPECT_EQ(StoreSchemaVersion(StoreBackend::kSqlite), SqliteSchemaVersion());
  EXPECT_EQ(StoreSchemaVersion(StoreBackend::kPostgres),
            PostgresSchemaVersion());
}

TEST(OpenStoreDataDir, SqliteInTheDataDirOrAtAPath) {
  TempDir dir;
  const std::string data = dir.path() + "/data";
  {
    auto d = OpenStoreDataDir("", data);
    ASSERT_OK(d);
    EXPECT_TRUE(d->created_database);
    EXPECT_TRUE(std::filesystem::exists(data + "/vantage.db"));
  }
  auto other = OpenStoreDataDir("sqlite:" + dir.path() + "/other.db", data);
  ASSERT_OK(other);
  EXPECT_TRUE(other->created_database);
  EXPECT_TRUE(std::filesystem::exists(dir.path() + "/other.db"));
  ASSERT_OK(OpenStore("sqlite:" + dir.path() + "/other.db", data));
  EXPECT_THAT(OpenStoreDataDir("redis://h", data),
              StatusIs(absl::StatusCode::kInvalidArgument, _));
}

TEST(OpenStoreDataDir, PostgresWithPayloadsInTheDataDir) {
  auto db = SharedPgCluster().CreateDatabase();
  ASSERT_OK(db);
  const std::string url = SharedPgCluster().Url(*db);
  TempDir dir;
  const std::string data = dir.path() + "/data";
  {
    auto d = OpenStoreDataDir(url, data);
    ASSERT_OK(d);
    EXPECT_TRUE(d->created_database);  // the schema was created now
    EXPECT_NE(d->store->change_feed(), nullptr);
    ASSERT_NE(d->blobs, nullptr);
    EXPECT_TRUE(std::filesystem::exists(data + "/blobs"));
    EXPECT_FALSE(std::filesystem::exists(data + "/vantage.db"));
    EXPECT_THAT(d->database_path, HasSubstr("postgresql"));
  }
  auto again = OpenStoreDataDir(url, data);
  ASSERT_OK(again);
  EXPECT_FALSE(again->created_database);
  ASSERT_OK(OpenStore(url, data));
  SharedPgCluster().DropDatabase(*db).IgnoreError();
}

}  // namespace
}  // namespace vantage::storage
