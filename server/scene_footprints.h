#pragma once

// SceneService.GetSceneFootprints (scene.proto, docs/rest.md): a scene's
// payload read into plan map features (core/report/footprint_features.h),
// cached in memory by the payload's checksum, and cut to what one answer
// may carry.
//
// Bounds, for hostile payloads as much as for large ones: the payload is
// read on the ingest executor under its memory budget (the same estimate
// as the upload's validation plus the tracing), a mesh with more than
// kMaxMeshFootprintTriangles triangles facing up and a point cloud whose
// coverage outline has more than kMaxCoverageVertices vertices are drawn
// as their bbox, at most kMaxFootprintFeatures features and
// kMaxFootprintEntryBytes of them are kept, and an answer carries at most
// kMaxFootprintAnswerBytes of coordinates and ids (below the 4 MiB a stock
// client accepts). A client that goes away cancels the computation
// (between buildings, LAS batches and tracing steps).

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/cancel.h"
#include "core/report/footprint_features.h"
#include "server/service_deps.h"
#include "storage/blob_store.h"
#include "storage/store.h"
#include "vantage/v1/scene.pb.h"

namespace vantage::server {

class IngestExecutor;

// max_features' default and hard cap.
inline constexpr int kMaxFootprintFeatures = 20'000;
inline constexpr double kMaxFootprintSimplifyM = 100;
// Coordinates (16 bytes a vertex) and ids in one answer.
inline constexpr int64_t kMaxFootprintAnswerBytes = int64_t{7} << 19;
// What one scene's features may hold in memory (and in the cache).
inline constexpr int64_t kMaxFootprintEntryBytes = int64_t{16} << 20;
inline constexpr size_t kMaxMeshFootprintTriangles = 1'000'000;
inline constexpr int64_t kMaxCoverageVertices = 20'000;
// A waypoint path longer than this is cut (and `truncated` set).
inline constexpr size_t kMaxFootprintPathVertices = 100'000;
inline constexpr int64_t kFootprintCacheBytes = int64_t{64} << 20;

// A scene's features as computed, before a request's limits.
struct SceneFootprints {
  v1::FootprintSource source = v1::FOOTPRINT_SOURCE_UNSPECIFIED;
  std::vector<report::SceneFeature> features;
  // Features the scene has (more than `features` when capped).
  int64_t total_features = 0;
  // Features or vertices were left out here (the caps above).
  bool capped = false;
  // Memory the features hold, about (the cache's measure).
  int64_t bytes = 0;
};

// INVALID_ARGUMENT (a field violation) for max_features outside
// 0..kMaxFootprintFeatures or simplify_m outside 0..kMaxFootprintSimplifyM.
absl::Status CheckFootprintsRequest(const v1::GetSceneFootprintsRequest& req);

// Peak memory reading and tracing the scene may take (ingest executor
// budget).
int64_t EstimateFootprintBytes(const storage::SceneRecord& scene);

// Reads the scene's payload and makes its features (the sources of
// v1::FootprintSource). DataLoss if the stored payload no longer parses;
// Cancelled.
absl::StatusOr<SceneFootprints> ComputeSceneFootprints(
    const storage::SceneRecord& scene, const storage::BlobStore& blobs,
    const CancelToken& cancel);

// The answer: `fp` simplified by req.simplify_m and cut to
// req.max_features and kMaxFootprintAnswerBytes, in file (or size) order.
void FillFootprintsResponse(const storage::SceneRecord& scene,
                            const SceneFootprints& fp,
                            const v1::GetSceneFootprintsRequest& req,
                            v1::GetSceneFootprintsResponse* resp);

// Least recently used footprints by payload checksum, kind and format
// (scenes are immutable; equal payloads share an entry), at most
// `budget_bytes` of SceneFootprints::bytes. Thread safe.
class FootprintCache {
 public:
  explicit FootprintCache(int64_t budget_bytes = kFootprintCacheBytes)
      : budget_(budget_bytes) {}
  static std::string KeyOf(const storage::SceneRecord& scene);
  std::shared_ptr<const SceneFootprints> Find(const std::string& key);
  // An entry larger than the whole budget is not kept.
  void Insert(const std::string& key,
              std::shared_ptr<const SceneFootprints> value);

 private:
  using Entry = std::pair<std::string, std::shared_ptr<const SceneFootprints>>;
  std::mutex mu_;
  const int64_t budget_;
  int64_t bytes_ = 0;
  std::list<Entry> lru_;  // most recent first
  std::unordered_map<std::string, std::list<Entry>::iterator> index_;
};

// The RPC: authorizes, checks the request, answers from the cache or
// computes on `executor` (inline when null). `deps`, `executor` and
// `cache` must outlive the call (the service owns them).
grpc::ServerUnaryReactor* ServeSceneFootprints(
    const ServiceDeps& deps, IngestExecutor* executor, FootprintCache* cache,
    grpc::CallbackServerContext* ctx, const v1::GetSceneFootprintsRequest* req,
    v1::GetSceneFootprintsResponse* resp);

}  // namespace vantage::server
