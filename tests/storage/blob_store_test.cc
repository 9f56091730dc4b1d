#include "storage/blob_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>

#include <filesystem>
#include <fstream>

#include "core/common/status_reason.h"
#include "core/common/strings.h"
#include "tests/storage/child_process.h"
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

// A full disk, simulated by a file size limit in a child (no mount, no
// root): the write fails with RESOURCE_EXHAUSTED / DISK_FULL (it was
// INTERNAL), and the half-written file is gone once the writer is.
TEST(BlobStore, DiskFullIsResourceExhaustedAndLeavesNoPartialFile) {
  ::vantage::testing::TempDir dir;
  const auto out = ::vantage::testing::RunInChild([&]() -> std::string {
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit lim{64 * 1024, 64 * 1024};
    if (::setrlimit(RLIMIT_FSIZE, &lim) != 0) return "setrlimit failed";
    auto store = BlobStore::Open(dir.path());
    if (!store.ok()) return store.status().ToString();
    auto w = (*store)->NewWriter();
    if (!w.ok()) return w.status().ToString();
    const std::string tmp = (*w)->temp_path();
    absl::Status s;
    for (int i = 0; i < 4 && s.ok(); ++i)
      s = (*w)->Append(std::string(32 * 1024, 'x'));
    w->reset();
    const bool left = std::filesystem::exists(tmp);
    return StrCat(absl::StatusCodeToString(s.code()), "|",
                  ReasonOf(s).value_or(""), "|", left ? "left" : "gone", "|",
                  s.message());
  });
  ASSERT_TRUE(out.has_value());
  EXPECT_THAT(*out, ::testing::StartsWith("RESOURCE_EXHAUSTED|DISK_FULL|gone|"))
      << *out;
  EXPECT_THAT(*out, ::testing::HasSubstr("nothing stored"));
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
