#pragma once

// Which directory the REST face serves at / (the dashboard's built files,
// docs/dashboard.md) when vantaged starts: --http-static-dir if given ('':
// none), else the installed dashboard next to the executable, else the
// build tree's clients/dashboard/dist for a vantaged run from its build
// tree. Plain functions over paths; thread safe.

#include <filesystem>
#include <optional>
#include <string>

namespace vantage::server::http {

struct StaticDirChoice {
  // The directory to serve; empty: serve no files.
  std::string dir;
  // Why, for the start-up log: "--http-static-dir", "installed",
  // "build tree", or "none found" / "--http-static-dir ''".
  std::string source;
};

struct StaticDirCandidates {
  // The running executable (/proc/self/exe: symlinks resolved).
  std::filesystem::path exe;
  // From the executable's directory to the installed dashboard
  // ("../share/vantage/dashboard" for bin/ and share/ under one prefix).
  std::filesystem::path installed_rel;
  // clients/dashboard/dist of the source tree this vantaged was built
  // from, used only while `exe` lies under `build_dir` (an installed copy
  // never serves a developer's checkout).
  std::filesystem::path build_dist;
  std::filesystem::path build_dir;
};

// `flag`: --http-static-dir's value when given (served as given, even
// ''), nullopt when not. A default candidate counts only when it holds an
// index.html.
StaticDirChoice ChooseStaticDir(const std::optional<std::string>& flag,
                                const StaticDirCandidates& candidates);

// The candidates of this process: /proc/self/exe and the paths CMake
// compiled in (server/http/CMakeLists.txt).
StaticDirCandidates DefaultStaticDirCandidates();

}  // namespace vantage::server::http
