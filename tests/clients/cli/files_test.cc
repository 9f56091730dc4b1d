#include "clients/cli/files.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/support/temp_dir.h"

namespace vantage::cli {
namespace {

namespace fs = std::filesystem;

constexpr char kFallback[] = "job-1-uav0.json";

TEST(SafeFileName, KeepsPlainNames) {
  EXPECT_EQ(SafeFileName("job-1-uav0.csv", kFallback), "job-1-uav0.csv");
}

TEST(SafeFileName, RefusesHiddenFilesAndControlBytes) {
  for (const std::string bad : {"..mission.json", ".bashrc", "a/.profile",
                                "x\x1b[2Jy.csv", "tab\t.csv"}) {
    EXPECT_EQ(SafeFileName(bad, kFallback), kFallback) << "'" << bad << "'";
  }
}

TEST(SafeFileName, TakesTheBaseName) {
  EXPECT_EQ(SafeFileName("/etc/passwd", kFallback), "passwd");
  EXPECT_EQ(SafeFileName("../../.ssh/authorized_keys", kFallback),
            "authorized_keys");
  EXPECT_EQ(SafeFileName("out/a.csv", kFallback), "a.csv");
}

TEST(SafeFileName, FallsBackForUnusableNames) {
  for (const std::string bad :
       {"", ".", "..", "/", "dir/", "a/..", "../..", "/."}) {
    EXPECT_EQ(SafeFileName(bad, kFallback), kFallback) << "'" << bad << "'";
  }
  EXPECT_EQ(SafeFileName(std::string("a\0b.csv", 7), kFallback), kFallback);
  EXPECT_EQ(SafeFileName(std::string("x\0/b.csv", 8), kFallback), kFallback);
}

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

size_t Entries(const fs::path& dir) {
  return static_cast<size_t>(
      std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

TEST(AtomicFile, AppearsOnlyOnCommit) {
  testing::TempDir dir;
  const fs::path target = fs::path(dir.path()) / "out" / "m.csv";
  auto file = AtomicFile::Create(target.parent_path());
  ASSERT_TRUE(file.ok()) << file.status();
  ASSERT_TRUE(file->Write("x,y\n").ok());
  ASSERT_TRUE(file->Write("1,2\n").ok());
  EXPECT_FALSE(fs::exists(target));
  EXPECT_EQ(file->temp_path().parent_path(), target.parent_path());
  ASSERT_TRUE(file->Commit(target).ok());
  EXPECT_EQ(Read(target), "x,y\n1,2\n");
  EXPECT_EQ(Entries(target.parent_path()), 1u);
}

TEST(AtomicFile, UncommittedIsDeleted) {
  testing::TempDir dir;
  {
    auto file = AtomicFile::Create(dir.path());
    ASSERT_TRUE(file.ok());
    ASSERT_TRUE(file->Write("partial").ok());
    EXPECT_EQ(Entries(dir.path()), 1u);
  }
  EXPECT_EQ(Entries(dir.path()), 0u);
}

TEST(AtomicFile, ReplacesAnExistingFile) {
  testing::TempDir dir;
  const fs::path target = fs::path(dir.path()) / "m.json";
  std::ofstream(target) << "old";
  auto file = AtomicFile::Create(dir.path());
  ASSERT_TRUE(file.ok());
  ASSERT_TRUE(file->Write("new").ok());
  ASSERT_TRUE(file->Commit(target).ok());
  EXPECT_EQ(Read(target), "new");
}

TEST(AtomicFile, MovedFromOwnsNothing) {
  testing::TempDir dir;
  auto file = AtomicFile::Create(dir.path());
  ASSERT_TRUE(file.ok());
  AtomicFile moved = *std::move(file);
  ASSERT_TRUE(moved.Write("data").ok());
  const fs::path target = fs::path(dir.path()) / "f";
  ASSERT_TRUE(moved.Commit(target).ok());
  EXPECT_EQ(Read(target), "data");
}

TEST(AtomicFile, UnwritableDirectoryIsAnError) {
  testing::TempDir dir;
  const fs::path blocker = fs::path(dir.path()) / "file";
  std::ofstream(blocker) << "not a dir";
  EXPECT_FALSE(AtomicFile::Create(blocker / "sub").ok());
}

}  // namespace
}  // namespace vantage::cli
