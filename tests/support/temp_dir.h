#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

namespace vantage::testing {

// A fresh directory under $TMPDIR, removed with everything in it.
class TempDir {
 public:
  TempDir() {
    std::string tmpl =
        (std::filesystem::temp_directory_path() / "vantage-test-XXXXXX")
            .string();
    path_ = ::mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// ../shared/data relative to the source tree (set by CMake).
inline std::string SharedData(const std::string& rel) {
  return std::string(VANTAGE_SHARED_DATA) + "/" + rel;
}
inline std::string RepoFile(const std::string& rel) {
  return std::string(VANTAGE_SOURCE_DIR) + "/" + rel;
}

}  // namespace vantage::testing
