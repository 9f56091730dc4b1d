#include "server/http/static_dir.h"

#include <algorithm>

namespace vantage::server::http {

namespace fs = std::filesystem;

namespace {

bool HasIndex(const fs::path& dir) {
  std::error_code ec;
  return !dir.empty() && fs::is_regular_file(dir / "index.html", ec);
}

// `p` lies under `dir` (compared by path components, after lexical
// normalisation: /proc/self/exe is resolved already).
bool Under(const fs::path& p, const fs::path& dir) {
  if (p.empty() || dir.empty()) return false;
  const fs::path a = p.lexically_normal();
  fs::path b = dir.lexically_normal();
  if (!b.has_filename()) b = b.parent_path();  // "build/" -> "build"
  return std::mismatch(b.begin(), b.end(), a.begin(), a.end()).first == b.end();
}

}  // namespace

StaticDirChoice ChooseStaticDir(const std::optional<std::string>& flag,
                                const StaticDirCandidates& c) {
  if (flag.has_value()) {
    if (flag->empty()) return {"", "--http-static-dir ''"};
    return {*flag, "--http-static-dir"};
  }
  if (!c.exe.empty()) {
    const fs::path installed =
        (c.exe.parent_path() / c.installed_rel).lexically_normal();
    if (HasIndex(installed)) return {installed.string(), "installed"};
  }
  if (Under(c.exe, c.build_dir) && HasIndex(c.build_dist)) {
    return {c.build_dist.lexically_normal().string(), "build tree"};
  }
  return {"", "none found"};
}

StaticDirCandidates DefaultStaticDirCandidates() {
  StaticDirCandidates c;
  std::error_code ec;
  c.exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) c.exe.clear();
  c.installed_rel = VANTAGE_DASHBOARD_INSTALLED_REL;
  c.build_dist = VANTAGE_DASHBOARD_BUILD_DIST;
  c.build_dir = VANTAGE_BUILD_DIR;
  return c;
}

}  // namespace vantage::server::http
