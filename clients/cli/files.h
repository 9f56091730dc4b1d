#pragma once

// Local files of downloads: names the server suggests are untrusted, and a
// download that fails leaves nothing behind.

#include <filesystem>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace vantage::cli {

// The name to store a server-named file under inside a directory the user
// chose: the base name of `suggested` (what follows its last '/'), or
// `fallback` when that is empty, "." or "..", or `suggested` holds a NUL,
// so that no name ("/etc/passwd", "../../x") writes outside the directory.
std::string SafeFileName(std::string_view suggested, std::string_view fallback);

// A file that appears under its final name only once complete: bytes go to
// a temp file in the target directory (same file system, so the rename is
// atomic), Commit renames it; destroyed uncommitted, the temp file is
// deleted. Move-only; not thread safe.
class AtomicFile {
 public:
  // A new temp file in `dir` (created if missing).
  static absl::StatusOr<AtomicFile> Create(const std::filesystem::path& dir);

  AtomicFile(AtomicFile&& other) noexcept;
  AtomicFile& operator=(AtomicFile&& other) noexcept;
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();

  absl::Status Write(std::string_view data);
  // Flushes to disk and renames the temp file to `path` (replacing a file
  // there). After an error the temp file is still deleted on destruction.
  absl::Status Commit(const std::filesystem::path& path);

  const std::filesystem::path& temp_path() const { return temp_path_; }

 private:
  AtomicFile(int fd, std::filesystem::path temp_path)
      : fd_(fd), temp_path_(std::move(temp_path)) {}
  void Discard();

  int fd_ = -1;
  std::filesystem::path temp_path_;
  bool committed_ = false;
};

}  // namespace vantage::cli
