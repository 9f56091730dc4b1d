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
  // fsyncs and publishes the blob under `id`; returns its SHA-256 (hex).
  virtual absl::StatusOr<std::string> Commit(const std::string& id) = 0;
};

class BlobStore {
 public:
  // Creates <root>/blobs and <root>/tmp if needed and removes leftovers in
  // tmp from a previous crash.
  static absl::StatusOr<std::unique_ptr<BlobStore>> Open(const std::string& root);

  absl::StatusOr<std::unique_ptr<BlobWriter>> NewWriter();
  std::string PathOf(const std::string& id) const;
  absl::Status Remove(const std::string& id);
  // Recomputes the SHA-256 of a stored blob.
  absl::StatusOr<std::string> Checksum(const std::string& id) const;
  // Ids of all stored blobs.
  absl::StatusOr<std::vector<std::string>> List() const;

 private:
  explicit BlobStore(std::string root) : root_(std::move(root)) {}
  std::string root_;
};

// SHA-256 of a file, lowercase hex.
absl::StatusOr<std::string> Sha256File(const std::string& path);

}  // namespace vantage::storage
