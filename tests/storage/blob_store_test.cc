#include "storage/blob_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace vantage::storage {
namespace {

TEST(BlobStore, CommitsWithSha256AndLists) {
  ::vantage::testing::TempDir dir;
  auto store = BlobStore::Open(dir.path());
  ASSERT_OK(store);
  auto w = (*store)->NewWriter();
  ASSERT_OK(w);
  ASSERT_OK((*w)->Append("ab"));
  ASSERT_OK((*w)->Append("c"));
  EXPECT_EQ((*w)->size(), 3);
  auto sha = (*w)->Commit("b1");
  ASSERT_OK(sha);
  // SHA-256("abc") from FIPS 180-2.
  EXPECT_EQ(*sha,
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(*(*store)->Checksum("b1"), *sha);
  EXPECT_THAT(*(*store)->List(), ::testing::ElementsAre("b1"));
  ASSERT_OK((*store)->Remove("b1"));
  EXPECT_TRUE((*store)->List()->empty());
}

TEST(BlobStore, DiscardsUncommittedWritesAndLeftovers) {
  ::vantage::testing::TempDir dir;
  std::string tmp;
  {
    auto store = BlobStore::Open(dir.path());
    auto w = (*store)->NewWriter();
    ASSERT_OK((*w)->Append("partial"));
    tmp = (*w)->temp_path();
    EXPECT_TRUE(std::filesystem::exists(tmp));
  }
  EXPECT_FALSE(std::filesystem::exists(tmp));
  std::ofstream(dir.path() + "/tmp/crash-leftover") << "x";
  auto store = BlobStore::Open(dir.path());
  ASSERT_OK(store);
  EXPECT_FALSE(std::filesystem::exists(dir.path() + "/tmp/crash-leftover"));
}

TEST(BlobStore, RejectsIdsThatCouldEscapeTheDirectory) {
  ::vantage::testing::TempDir dir;
  auto store = BlobStore::Open(dir.path());
  auto w = (*store)->NewWriter();
  EXPECT_THAT((*w)->Commit("../evil"),
              ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                           ::testing::_));
  EXPECT_THAT((*store)->Remove("a/b"),
              ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                           ::testing::_));
}

}  // namespace
}  // namespace vantage::storage
