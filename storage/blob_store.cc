#include "storage/blob_store.h"

#include <fcntl.h>
#include <openssl/evp.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/common/status_macros.h"
#include "core/common/status_reason.h"
#include "core/common/strings.h"

namespace vantage::storage {

namespace fs = std::filesystem;

namespace {

// Out of space is the caller's resource limit, not a server fault: a full
// file system (ENOSPC), a quota (EDQUOT) or a file size limit (EFBIG, e.g.
// RLIMIT_FSIZE) answer RESOURCE_EXHAUSTED with reason DISK_FULL, like the
// --min-free-disk-mb check, so clients can tell "retry later elsewhere"
// from a bug.
absl::Status ErrnoError(const std::string& what) {
  const int err = errno;
  if (err == ENOSPC || err == EDQUOT || err == EFBIG) {
    return WithReason(
        absl::ResourceExhaustedError(StrCat(
            what, ": ", std::strerror(err),
            " (the data dir is full or at its size limit); nothing stored")),
        "DISK_FULL");
  }
  return absl::InternalError(StrCat(what, ": ", std::strerror(err)));
}

class Sha256 {
 public:
  Sha256() : ctx_(EVP_MD_CTX_new()) {
    EVP_DigestInit_ex(ctx_, EVP_sha256(), nullptr);
  }
  ~Sha256() { EVP_MD_CTX_free(ctx_); }
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void Update(std::string_view d) {
    EVP_DigestUpdate(ctx_, d.data(), d.size());
  }
  std::string HexDigest() {
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int len = 0;
    EVP_DigestFinal_ex(ctx_, md, &len);
    static constexpr char kHex[] = "0123456789abcdef";
    std::string out;
    for (unsigned int i = 0; i < len; ++i) {
      out.push_back(kHex[md[i] >> 4]);
      out.push_back(kHex[md[i] & 15]);
    }
    return out;
  }

 private:
  EVP_MD_CTX* ctx_;
};

absl::Status SyncDir(const std::string& dir) {
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) return ErrnoError(StrCat("open ", dir, " to fsync it"));
  const int rc = ::fsync(dfd);
  const int err = errno;
  ::close(dfd);
  if (rc != 0) {
    errno = err;
    return ErrnoError(StrCat("fsync ", dir));
  }
  return absl::OkStatus();
}

std::string RandomName() {
  static std::atomic<uint64_t> counter{0};
  std::random_device rd;
  return StrCat("upload-", ::getpid(), "-", counter.fetch_add(1), "-", rd());
}

bool ValidId(const std::string& id) {
  if (id.empty() || id.size() > 128) return false;
  for (const char c : id) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' ||
          c == '_')) {
      return false;
    }
  }
  return true;
}

class FileBlobWriter final : public BlobWriter {
 public:
  FileBlobWriter(std::string tmp, std::string blobs_dir, int fd)
      : tmp_(std::move(tmp)), blobs_dir_(std::move(blobs_dir)), fd_(fd) {}
  ~FileBlobWriter() override {
    if (fd_ >= 0) ::close(fd_);
    if (!committed_) ::unlink(tmp_.c_str());
  }

  absl::Status Append(std::string_view data) override {
    const char* p = data.data();
    size_t left = data.size();
    while (left > 0) {
      const ssize_t w = ::write(fd_, p, left);
      if (w < 0) {
        if (errno == EINTR) continue;
        return ErrnoError("writing upload");
      }
      p += w;
      left -= static_cast<size_t>(w);
    }
    sha_.Update(data);
    size_ += static_cast<int64_t>(data.size());
    return absl::OkStatus();
  }
  int64_t size() const override { return size_; }
  const std::string& temp_path() const override { return tmp_; }

  absl::StatusOr<std::string> Commit(const std::string& id) override {
    if (!ValidId(id)) return absl::InvalidArgumentError("bad blob id");
    if (::fsync(fd_) != 0) return ErrnoError("fsync upload");
    // fd_ (and its flock) stays open until the writer is destroyed, which
    // the caller does after it committed the scene row: until then another
    // replica's orphan check sees the published blob as in use (InUse).
    const std::string dst = blobs_dir_ + "/" + id;
    if (::rename(tmp_.c_str(), dst.c_str()) != 0)
      return ErrnoError("publish blob");
    committed_ = true;
    // Make the rename itself durable: until the directory is synced a power
    // loss can undo it, so a failure here must not be reported as a stored
    // blob. (The file is published; if the caller gives up, it is an orphan
    // that the next start quarantines.)
    RETURN_IF_ERROR(SyncDir(blobs_dir_));
    return sha_.HexDigest();
  }

 private:
  std::string tmp_;
  std::string blobs_dir_;
  int fd_;
  Sha256 sha_;
  int64_t size_ = 0;
  bool committed_ = false;
};

}  // namespace

absl::StatusOr<std::unique_ptr<BlobStore>> BlobStore::Open(
    const std::string& root) {
  std::error_code ec;
  fs::create_directories(root + "/blobs", ec);
  if (ec)
    return absl::InternalError(
        StrCat("cannot create ", root, "/blobs: ", ec.message()));
  fs::create_directories(root + "/tmp", ec);
  if (ec)
    return absl::InternalError(
        StrCat("cannot create ", root, "/tmp: ", ec.message()));
  // Only a crashed writer's leftovers: another replica sharing the data dir
  // may be receiving an upload into tmp/ right now, and its writer holds an
  // flock on the file (NewWriter) until it publishes or discards it.
  for (const auto& e : fs::directory_iterator(root + "/tmp", ec)) {
    const int fd = ::open(e.path().c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
    if (fd >= 0) {
      const bool in_use = ::flock(fd, LOCK_EX | LOCK_NB) != 0;
      ::close(fd);
      if (in_use) continue;
    }
    std::error_code rm;
    fs::remove_all(e.path(), rm);
  }
  return std::unique_ptr<BlobStore>(new BlobStore(root));
}

absl::StatusOr<std::unique_ptr<BlobWriter>> BlobStore::NewWriter() {
  const std::string tmp = root_ + "/tmp/" + RandomName();
  const int fd =
      ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0640);
  if (fd < 0) return ErrnoError("create upload file");
  // Marks the file as in use for other processes' Open (above); released
  // when the writer closes it.
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const absl::Status err = ErrnoError("lock upload file");
    ::close(fd);
    ::unlink(tmp.c_str());
    return err;
  }
  return std::unique_ptr<BlobWriter>(
      std::make_unique<FileBlobWriter>(tmp, root_ + "/blobs", fd));
}

bool BlobStore::InUse(const std::string& id) const {
  if (!ValidId(id)) return false;
  const int fd = ::open(PathOf(id).c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return false;
  const bool locked = ::flock(fd, LOCK_EX | LOCK_NB) != 0;
  ::close(fd);
  return locked;
}

std::string BlobStore::PathOf(const std::string& id) const {
  return root_ + "/blobs/" + id;
}

absl::Status BlobStore::Remove(const std::string& id) {
  if (!ValidId(id)) return absl::InvalidArgumentError("bad blob id");
  std::error_code ec;
  fs::remove(PathOf(id), ec);
  if (ec)
    return absl::InternalError(StrCat("remove blob ", id, ": ", ec.message()));
  return absl::OkStatus();
}

absl::StatusOr<std::string> BlobStore::Checksum(const std::string& id) const {
  if (!ValidId(id)) return absl::InvalidArgumentError("bad blob id");
  return Sha256File(PathOf(id));
}

absl::StatusOr<std::vector<std::string>> BlobStore::List() const {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(root_ + "/blobs", ec)) {
    out.push_back(e.path().filename().string());
  }
  if (ec) return absl::InternalError(StrCat("list blobs: ", ec.message()));
  return out;
}

absl::StatusOr<std::vector<BlobInfo>> BlobStore::ListInfo() const {
  std::vector<BlobInfo> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(root_ + "/blobs", ec)) {
    struct stat st {};
    if (::stat(e.path().c_str(), &st) != 0) continue;  // removed meanwhile
    if (!S_ISREG(st.st_mode)) continue;
    out.push_back({e.path().filename().string(),
                   static_cast<int64_t>(st.st_size),
                   static_cast<int64_t>(st.st_mtim.tv_sec) * 1000 +
                       st.st_mtim.tv_nsec / 1000000});
  }
  if (ec) return absl::InternalError(StrCat("list blobs: ", ec.message()));
  return out;
}

absl::Status BlobStore::Quarantine(const std::string& id) {
  if (!ValidId(id)) return absl::InvalidArgumentError("bad blob id");
  const std::string dir = root_ + "/quarantine";
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    return absl::InternalError(StrCat("create ", dir, ": ", ec.message()));
  // Never overwrite an earlier quarantined file of the same name.
  std::string dst = dir + "/" + id;
  for (int i = 1; fs::exists(dst, ec); ++i) dst = StrCat(dir, "/", id, ".", i);
  if (::rename(PathOf(id).c_str(), dst.c_str()) != 0) {
    return ErrnoError(StrCat("move blob ", id, " to ", dir));
  }
  RETURN_IF_ERROR(SyncDir(dir));
  return SyncDir(root_ + "/blobs");
}

absl::StatusOr<std::string> Sha256File(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(StrCat("cannot open ", path));
  Sha256 sha;
  std::string buf(1 << 20, '\0');
  while (in.read(buf.data(), static_cast<std::streamsize>(buf.size())) ||
         in.gcount() > 0) {
    sha.Update(std::string_view(buf.data(), static_cast<size_t>(in.gcount())));
  }
  return sha.HexDigest();
}

}  // namespace vantage::storage
