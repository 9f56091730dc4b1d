// Which directory the REST face serves at / (server/http/static_dir.h):
// the flag, the installed dashboard next to the executable, the build
// tree's dist/ only for a vantaged inside its build tree, none.

#include "server/http/static_dir.h"

#include <gtest/gtest.h>

#include <fstream>

#include "tests/support/temp_dir.h"

namespace vantage::server::http {
namespace {

namespace fs = std::filesystem;
using ::vantage::testing::TempDir;

void Index(const fs::path& dir) {
  fs::create_directories(dir);
  std::ofstream(dir / "index.html") << "<!doctype html>";
}

// A prefix with bin/vantaged, and a build tree with server/vantaged and
// the source tree's dist/, none of them holding an index.html yet.
struct Layout {
  TempDir tmp;
  fs::path prefix = fs::path(tmp.path()) / "usr";
  fs::path installed = prefix / "share/vantage/dashboard";
  fs::path build = fs::path(tmp.path()) / "src/build";
  fs::path dist = fs::path(tmp.path()) / "src/clients/dashboard/dist";

  StaticDirCandidates Installed() const {
    return {prefix / "bin/vantaged", "../share/vantage/dashboard", dist, build};
  }
  StaticDirCandidates InBuildTree() const {
    return {build / "server/vantaged", "../share/vantage/dashboard", dist,
            build};
  }
};

TEST(StaticDirTest, TheFlagWinsAndEmptyServesNothing) {
  Layout l;
  Index(l.installed);
  Index(l.dist);
  const auto given = ChooseStaticDir(std::string("/srv/www"), l.Installed());
  EXPECT_EQ(given.dir, "/srv/www");
  EXPECT_EQ(given.source, "--http-static-dir");
  const auto none = ChooseStaticDir(std::string(), l.InBuildTree());
  EXPECT_EQ(none.dir, "");
  EXPECT_EQ(none.source, "--http-static-dir ''");
}

TEST(StaticDirTest, InstalledDashboardNextToTheExecutable) {
  Layout l;
  Index(l.installed);
  Index(l.dist);
  const auto c = ChooseStaticDir(std::nullopt, l.Installed());
  EXPECT_EQ(c.dir, l.installed.string());
  EXPECT_EQ(c.source, "installed");
}

TEST(StaticDirTest, BuildTreeDistOnlyForAVantagedInItsBuildTree) {
  Layout l;
  Index(l.dist);
  const auto in_tree = ChooseStaticDir(std::nullopt, l.InBuildTree());
  EXPECT_EQ(in_tree.dir, l.dist.string());
  EXPECT_EQ(in_tree.source, "build tree");
  // An installed copy of that build does not serve the checkout.
  const auto installed = ChooseStaticDir(std::nullopt, l.Installed());
  EXPECT_EQ(installed.dir, "");
  EXPECT_EQ(installed.source, "none found");
  // A sibling directory whose name merely starts like the build dir.
  StaticDirCandidates sibling = l.InBuildTree();
  sibling.exe = fs::path(l.build.string() + "-asan") / "server/vantaged";
  EXPECT_EQ(ChooseStaticDir(std::nullopt, sibling).dir, "");
  // A trailing slash on the build dir changes nothing.
  StaticDirCandidates slash = l.InBuildTree();
  slash.build_dir = l.build.string() + "/";
  EXPECT_EQ(ChooseStaticDir(std::nullopt, slash).dir, l.dist.string());
}

TEST(StaticDirTest, ADirectoryWithoutIndexHtmlIsNoDashboard) {
  Layout l;
  fs::create_directories(l.installed);
  fs::create_directories(l.dist);
  std::ofstream(l.dist / "app.js") << "1";
  EXPECT_EQ(ChooseStaticDir(std::nullopt, l.InBuildTree()).dir, "");
  // An unknown executable path: only the build tree could match, and
  // does not.
  StaticDirCandidates unknown = l.InBuildTree();
  unknown.exe.clear();
  Index(l.dist);
  EXPECT_EQ(ChooseStaticDir(std::nullopt, unknown).dir, "");
}

TEST(StaticDirTest, TheCompiledInDefaultsPointAtThisBuild) {
  const StaticDirCandidates c = DefaultStaticDirCandidates();
  EXPECT_EQ(c.installed_rel, fs::path("../share/vantage/dashboard"));
  EXPECT_TRUE(c.build_dist.is_absolute());
  EXPECT_EQ(c.build_dist.filename(), "dist");
  // This test binary runs from the build tree: /proc/self/exe lies under
  // the compiled-in build dir.
  const auto rel = fs::relative(c.exe, c.build_dir);
  EXPECT_FALSE(rel.empty());
  EXPECT_NE(*rel.begin(), "..") << c.exe << " not under " << c.build_dir;
}

}  // namespace
}  // namespace vantage::server::http
