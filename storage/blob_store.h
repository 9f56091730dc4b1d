#pragma once

// Scene payloads as files under the data dir: <root>/blobs/<id>, written
// through <root>/tmp and renamed into place after fsync, so a crash never
// leaves a half-written blob under a live id. SHA-256 is computed while
// writing and checked on demand.
//
// Thread safety: a BlobStore may be used from any thread; one BlobWriter
// from one thread at a time.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"

namespace vantage::storage {

class BlobWriter {
 public:
  virtual ~BlobWriter() = default;  // discards an uncommitted blob
  virtual absl::Status Append(std::string_view data) = 0;
  virtual int64_t size() const = 0;
  // Path of the partial file (readable while writing, e.g. for validation).
  virtual const std::string& temp_path() const = 0;
  // fsyncs and publishes the blob under `id`, fsyncs the directory;
  // returns its SHA-256 (hex). The blob counts as in use (BlobStore::InUse)
  // until the writer is destroyed: destroy it after recording the blob. An
  // error after the rename leaves the blob published but not known durable: the
  // caller treats it as not stored.
  virtual absl::StatusOr<std::string> Commit(const std::string& id) = 0;
};

struct BlobInfo {
  std::string id;
  int64_t size_bytes = 0;
  int64_t modified_at_ms = 0;  // mtime: when the blob was published
};

class BlobStore {
 public:
  // Creates <root>/blobs and <root>/tmp if needed and removes leftovers in
  // tmp from a previous crash; an upload file another process is still
  // writing (several replicas on one data dir) is left alone.
  static absl::StatusOr<std::unique_ptr<BlobStore>> Open(
      const std::string& root);

  absl::StatusOr<std::unique_ptr<BlobWriter>> NewWriter();
  std::string PathOf(const std::string& id) const;
  // Whether a live BlobWriter (of any process) still holds the blob: it is
  // being published and its scene row may not be committed yet.
  bool InUse(const std::string& id) const;
  absl::Status Remove(const std::string& id);
  // Recomputes the SHA-256 of a stored blob.
  absl::StatusOr<std::string> Checksum(const std::string& id) const;
  // Ids of all stored blobs.
  absl::StatusOr<std::vector<std::string>> List() const;
  // The same with size and modification time.
  absl::StatusOr<std::vector<BlobInfo>> ListInfo() const;
  // Moves a blob to <root>/quarantine/ (never overwriting an earlier one
  // there) instead of deleting it: an operator can still restore a payload
  // that a damaged database lost track of.
  absl::Status Quarantine(const std::string& id);

 private:
  explicit BlobStore(std::string root) : root_(std::move(root)) {}
  std::string root_;
};

// SHA-256 of a file, lowercase hex.
absl::StatusOr<std::string> Sha256File(const std::string& path);

}  // namespace vantage::storage
