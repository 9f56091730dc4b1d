#include "clients/cli/files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>
#include <utility>
#include <vector>

namespace vantage::cli {
namespace {

absl::Status ErrnoError(const std::string& what) {
  const int err = errno;
  return absl::Status(err == ENOENT   ? absl::StatusCode::kNotFound
                      : err == EACCES ? absl::StatusCode::kPermissionDenied
                                      : absl::StatusCode::kInternal,
                      what + ": " + std::strerror(err));
}

}  // namespace

std::string SafeFileName(std::string_view suggested,
                         std::string_view fallback) {
  if (suggested.find('\0') != std::string_view::npos) {
    return std::string(fallback);
  }
  const size_t slash = suggested.rfind('/');
  const std::string_view base =
      slash == std::string_view::npos ? suggested : suggested.substr(slash + 1);
  // No hidden files (a server must not drop a .bashrc into --out-dir ~) and
  // no control bytes (they would reach the terminal when the name is shown).
  if (base.empty() || base.front() == '.') return std::string(fallback);
  for (const char c : base) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      return std::string(fallback);
  }
  return std::string(base);
}

absl::StatusOr<AtomicFile> AtomicFile::Create(
    const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    return absl::InternalError("cannot create " + dir.string() + ": " +
                               ec.message());
  }
  std::string tmpl = (dir / ".vantage-download-XXXXXX").string();
  std::vector<char> name(tmpl.begin(), tmpl.end());
  name.push_back('\0');
  const int fd = ::mkstemp(name.data());
  if (fd < 0) return ErrnoError("cannot create a file in " + dir.string());
  // mkstemp makes the file 0600; a downloaded mission should get the mode
  // any other new file of the user gets.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::fchmod(fd, 0666 & ~mask);
  return AtomicFile(fd, std::filesystem::path(name.data()));
}

AtomicFile::AtomicFile(AtomicFile&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      temp_path_(std::move(other.temp_path_)),
      committed_(std::exchange(other.committed_, true)) {}

AtomicFile& AtomicFile::operator=(AtomicFile&& other) noexcept {
  if (this != &other) {
    Discard();
    fd_ = std::exchange(other.fd_, -1);
    temp_path_ = std::move(other.temp_path_);
    committed_ = std::exchange(other.committed_, true);
  }
  return *this;
}

AtomicFile::~AtomicFile() { Discard(); }

void AtomicFile::Discard() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!committed_ && !temp_path_.empty()) ::unlink(temp_path_.c_str());
  committed_ = true;
}

absl::Status AtomicFile::Write(std::string_view data) {
  while (!data.empty()) {
    const ssize_t n = ::write(fd_, data.data(), data.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return ErrnoError("cannot write " + temp_path_.string());
    }
    data.remove_prefix(static_cast<size_t>(n));
  }
  return absl::OkStatus();
}

absl::Status AtomicFile::Commit(const std::filesystem::path& path) {
  if (::fsync(fd_) != 0) return ErrnoError("cannot write " + path.string());
  const int fd = std::exchange(fd_, -1);
  if (::close(fd) != 0) return ErrnoError("cannot write " + path.string());
  if (::rename(temp_path_.c_str(), path.c_str()) != 0) {
    return ErrnoError("cannot rename to " + path.string());
  }
  committed_ = true;
  return absl::OkStatus();
}

}  // namespace vantage::cli
