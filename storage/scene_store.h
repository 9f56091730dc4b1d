#pragma once

// Scene metadata. Payloads live in a BlobStore (storage/blob_store.h); a
// scene row names its blob. Part of the Store union (storage/store.h).
//
// Thread safety: every method may be called from any thread concurrently.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace vantage::storage {

// Values are persisted: never renumber.
enum class SceneKind {
  kCityModel = 1,
  kPointCloud = 2,
  kMesh = 3,
  kWaypoints = 4,
  // Camera poses of a prior flight (core/io/camera_poses.h).
  kCameras = 5
};

struct SceneRecord {
  std::string id;
  std::string name;
  SceneKind kind = SceneKind::kWaypoints;
  std::string format;
  std::string crs;
  int64_t size_bytes = 0;
  std::string sha256;      // payload checksum, lowercase hex
  std::string blob_id;     // key in the BlobStore
  std::string stats_json;  // parser statistics (bbox, counts)
  int64_t created_at_ms = 0;
  // The client's key for a retried upload. Empty: none; unique when
  // non-empty.
  std::string idempotency_key;
};

struct ScenePage {
  std::vector<SceneRecord> scenes;
  std::string next_page_token;  // empty on the last page
};

class SceneStore {
 public:
  virtual ~SceneStore() = default;

  // AlreadyExists if the id is taken or the (non-empty) idempotency key was
  // already used; the message then names the scene holding it.
  virtual absl::Status PutScene(const SceneRecord& scene) = 0;
  // NotFound if unknown.
  virtual absl::StatusOr<SceneRecord> GetScene(const std::string& id) = 0;
  // The scene uploaded with this idempotency key, or nullopt.
  // InvalidArgument for an empty key (it would match nothing).
  virtual absl::StatusOr<std::optional<SceneRecord>> FindSceneByIdempotencyKey(
      const std::string& key) = 0;
  // Newest first. page_size in 1..1000; token from the previous page.
  virtual absl::StatusOr<ScenePage> ListScenes(int page_size,
                                               const std::string& token) = 0;
  // Deletes the row and returns it (the caller removes the blob).
  // NotFound if unknown; FailedPrecondition while a QUEUED or RUNNING job
  // uses the scene.
  virtual absl::StatusOr<SceneRecord> DeleteScene(const std::string& id) = 0;
  // All blob ids referenced by scenes (for orphan clean-up at start).
  virtual absl::StatusOr<std::vector<std::string>> ListSceneBlobIds() = 0;
};

}  // namespace vantage::storage
