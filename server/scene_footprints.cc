#include "server/scene_footprints.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/common/params.h"
#include "core/common/status_macros.h"
#include "core/common/status_reason.h"
#include "core/common/strings.h"
#include "core/geo/crs_transformer.h"
#include "core/geo/geodesy.h"
#include "core/io/camera_poses.h"
#include "core/io/cityjson_reader.h"
#include "core/io/las_reader.h"
#include "core/io/waypoints_io.h"
#include "core/mission/formats/import.h"
#include "core/pcl_adapter/pcl_io.h"
#include "core/reconstruct/target_mesh.h"
#include "core/report/footprints.h"
#include "server/convert.h"
#include "server/ingest_executor.h"
#include "server/reactors.h"

namespace vantage::server {

namespace {

using Vec2 = Eigen::Vector2d;
using report::FeatureShape;
using report::SceneFeature;

// Tracing memory per triangle facing up, worst case (a triangle soup: three
// vertices of its own in the weld map and three edges, sorted and kept).
constexpr int64_t kTraceBytesPerTriangle = 450;

int64_t FeatureBytes(const SceneFeature& f) {
  int64_t rings = 1;
  for (const auto& p : f.polygons)
    rings += static_cast<int64_t>(p.rings.size());
  return 16 * f.VertexCount() + static_cast<int64_t>(f.id.size()) + 16 * rings +
         16;
}

// The vertex weld of the tracing: a millimetre, or about one in degrees.
double WeldOf(const std::string& crs) {
  if (geo::IsLocalCrs(crs)) return 1e-3;
  const auto geographic = geo::IsGeographicCrs(crs);
  return geographic.ok() && *geographic ? 1e-8 : 1e-3;
}

absl::StatusOr<v1::SceneStats> StatsOf(const storage::SceneRecord& scene) {
  v1::SceneStats stats;
  RETURN_IF_ERROR(FromJson(scene.stats_json, &stats, true));
  return stats;
}

int64_t CountOf(const v1::SceneStats& stats, const std::string& key) {
  const auto it = stats.counts().find(key);
  return it == stats.counts().end() ? 0 : std::max<int64_t>(it->second, 0);
}

// The bbox rectangle as the one feature; none when the stats have none.
void BboxFeature(const v1::SceneStats& stats, SceneFootprints* out) {
  out->source = v1::FOOTPRINT_SOURCE_BBOX;
  out->features.clear();
  if (!stats.has_bbox()) return;
  geometry::Ring2 ring =
      report::ExtentRing(Vec2(stats.bbox().min().x(), stats.bbox().min().y()),
                         Vec2(stats.bbox().max().x(), stats.bbox().max().y()));
  if (ring.empty()) return;
  SceneFeature f;
  f.id = "bbox";
  f.polygons.push_back({{std::move(ring)}});
  out->features.push_back(std::move(f));
}

// Streams the points into a coverage grid (LAS / LAZ batch by batch; PLY
// and PCD are read whole, as their validation did).
absl::Status PointCoverage(const storage::SceneRecord& scene,
                           const std::string& path, const v1::SceneStats& stats,
                           const CancelToken& cancel, SceneFootprints* out) {
  const Vec2 min(stats.bbox().min().x(), stats.bbox().min().y());
  const Vec2 max(stats.bbox().max().x(), stats.bbox().max().y());
  // About three mean point spacings over the bbox: a cell holds ~9 points
  // where the cloud is, so a gap is a real one.
  const double n =
      std::max<double>(1, static_cast<double>(stats.element_count()));
  const double area = (max - min).cwiseMax(Vec2::Zero()).prod();
  report::CoverageGrid grid(min, max, 3 * std::sqrt(area / n));
  if (scene.format == "las" || scene.format == "laz") {
    ASSIGN_OR_RETURN(auto reader, io::LasReader::Open(path));
    std::vector<io::LasPoint> batch;
    while (true) {
      if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
      batch.clear();
      ASSIGN_OR_RETURN(const size_t got, reader->ReadBatch(1 << 16, &batch));
      if (got == 0) break;
      for (const auto& p : batch) grid.Add(p.position.head<2>());
    }
  } else {
    ASSIGN_OR_RETURN(const geometry::PointCloud pc,
                     pcl_adapter::ReadPointCloudFile(path, scene.format));
    for (const auto& p : pc.points) grid.Add(p.head<2>());
  }
  SceneFeature f;
  f.id = "coverage";
  f.polygons = grid.Outline();
  if (f.polygons.empty() || f.VertexCount() > kMaxCoverageVertices) {
    BboxFeature(stats, out);
    return absl::OkStatus();
  }
  out->source = v1::FOOTPRINT_SOURCE_POINT_COVERAGE;
  out->features.push_back(std::move(f));
  return absl::OkStatus();
}

absl::Status Compute(const storage::SceneRecord& scene, const std::string& path,
                     const CancelToken& cancel, SceneFootprints* out) {
  const double weld = WeldOf(scene.crs);
  switch (scene.kind) {
    case storage::SceneKind::kCityModel: {
      ASSIGN_OR_RETURN(const io::CityModel model, io::ReadCityJsonFile(path));
      if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
      out->source = v1::FOOTPRINT_SOURCE_BUILDINGS;
      ASSIGN_OR_RETURN(out->features,
                       report::BuildingFeatures(model, weld, cancel));
      return absl::OkStatus();
    }
    case storage::SceneKind::kMesh: {
      ASSIGN_OR_RETURN(
          const reconstruct::TargetMesh target,
          reconstruct::LoadTargetMesh(path, scene.format, {}, cancel));
      auto features = report::MeshFeatures(
          target.mesh, kMaxMeshFootprintTriangles, weld, cancel);
      if (absl::IsResourceExhausted(features.status())) {
        ASSIGN_OR_RETURN(const v1::SceneStats stats, StatsOf(scene));
        BboxFeature(stats, out);
        return absl::OkStatus();
      }
      if (!features.ok()) return features.status();
      out->source = v1::FOOTPRINT_SOURCE_MESH_SILHOUETTE;
      out->features = *std::move(features);
      return absl::OkStatus();
    }
    case storage::SceneKind::kPointCloud: {
      ASSIGN_OR_RETURN(const v1::SceneStats stats, StatsOf(scene));
      if (!stats.has_bbox()) {
        BboxFeature(stats, out);
        return absl::OkStatus();
      }
      return PointCoverage(scene, path, stats, cancel, out);
    }
    case storage::SceneKind::kWaypoints: {
      ASSIGN_OR_RETURN(const io::WaypointFormat format,
                       io::ParseWaypointFormat(scene.format));
      ASSIGN_OR_RETURN(const io::WaypointFile file,
                       mission::formats::ReadSceneWaypointsFile(path, format));
      out->source = v1::FOOTPRINT_SOURCE_WAYPOINT_PATH;
      if (file.waypoints.empty()) return absl::OkStatus();
      SceneFeature f;
      f.id = "path";
      f.shape = file.waypoints.size() == 1 ? FeatureShape::kPoint
                                           : FeatureShape::kLineString;
      for (const auto& w : file.waypoints) {
        if (f.path.size() >= kMaxFootprintPathVertices) {
          out->capped = true;
          break;
        }
        f.path.push_back(w.position.head<2>());
      }
      out->features.push_back(std::move(f));
      return absl::OkStatus();
    }
    case storage::SceneKind::kCameras: {
      ASSIGN_OR_RETURN(const std::vector<io::CameraPoseRecord> cams,
                       io::ReadCameraPosesFile(path));
      out->source = v1::FOOTPRINT_SOURCE_CAMERA_POSITIONS;
      for (const auto& c : cams) {
        SceneFeature f;
        f.id = c.id;
        f.shape = FeatureShape::kPoint;
        f.path.push_back(c.position.head<2>());
        out->features.push_back(std::move(f));
      }
      return absl::OkStatus();
    }
  }
  return absl::InternalError("unknown scene kind");
}

void ToProto(const geometry::Ring2& ring, v1::PlanRing* out) {
  out->mutable_x()->Reserve(static_cast<int>(ring.size()));
  out->mutable_y()->Reserve(static_cast<int>(ring.size()));
  for (const auto& p : ring) {
    out->add_x(p.x());
    out->add_y(p.y());
  }
}

void ToProto(const SceneFeature& f, v1::SceneFootprint* out) {
  out->set_id(f.id);
  switch (f.shape) {
    case FeatureShape::kPolygon:
      out->set_geometry(v1::FOOTPRINT_GEOMETRY_POLYGON);
      for (const auto& p : f.polygons) {
        auto* poly = out->add_polygons();
        for (const auto& r : p.rings) ToProto(r, poly->add_rings());
      }
      return;
    case FeatureShape::kLineString:
      out->set_geometry(v1::FOOTPRINT_GEOMETRY_LINE_STRING);
      ToProto(f.path, out->mutable_path());
      return;
    case FeatureShape::kPoint:
      out->set_geometry(v1::FOOTPRINT_GEOMETRY_POINT);
      ToProto(f.path, out->mutable_path());
      return;
  }
}

// A unary reactor whose cancellation (the client went away, the deadline
// passed) reaches the computation through a CancelToken.
class FootprintsReactor final : public grpc::ServerUnaryReactor {
 public:
  const CancelToken& cancel() const { return cancel_; }
  void OnCancel() override { cancel_.Cancel(); }
  void OnDone() override { delete this; }

 private:
  CancelToken cancel_;
};

}  // namespace

absl::Status CheckFootprintsRequest(const v1::GetSceneFootprintsRequest& req) {
  if (req.max_features() < 0 || req.max_features() > kMaxFootprintFeatures) {
    return params::FieldError(
        "max_features",
        StrCat("must be in 0..", kMaxFootprintFeatures,
               " (0: ", kMaxFootprintFeatures, "), got ", req.max_features()));
  }
  if (!(req.simplify_m() >= 0 && req.simplify_m() <= kMaxFootprintSimplifyM)) {
    return params::FieldError("simplify_m",
                              StrCat("must be in 0..", kMaxFootprintSimplifyM,
                                     " m, got ", req.simplify_m()));
  }
  return absl::OkStatus();
}

int64_t EstimateFootprintBytes(const storage::SceneRecord& scene) {
  int64_t bytes = EstimateIngestBytes(scene.format, scene.size_bytes);
  if (bytes == INT64_MAX) return bytes;
  if (scene.kind == storage::SceneKind::kMesh) {
    const auto stats = StatsOf(scene);
    const int64_t triangles =
        stats.ok() ? CountOf(*stats, "triangles")
                   : static_cast<int64_t>(kMaxMeshFootprintTriangles);
    bytes += std::min<int64_t>(triangles, kMaxMeshFootprintTriangles) *
             kTraceBytesPerTriangle;
  }
  return bytes + kMaxFootprintEntryBytes;
}

absl::StatusOr<SceneFootprints> ComputeSceneFootprints(
    const storage::SceneRecord& scene, const storage::BlobStore& blobs,
    const CancelToken& cancel) {
  SceneFootprints out;
  const absl::Status s =
      Compute(scene, blobs.PathOf(scene.blob_id), cancel, &out);
  if (absl::IsCancelled(s)) return s;
  if (!s.ok()) {
    // The payload parsed when it was uploaded.
    return absl::DataLossError(
        StrCat("stored scene ", scene.id, " unreadable: ", s.message()));
  }
  out.total_features = static_cast<int64_t>(out.features.size());
  int64_t bytes = 0;
  size_t keep = 0;
  for (; keep < out.features.size() && keep < kMaxFootprintFeatures; ++keep) {
    const int64_t b = FeatureBytes(out.features[keep]);
    if (bytes + b > kMaxFootprintEntryBytes) break;
    bytes += b;
  }
  if (keep < out.features.size()) {
    out.features.resize(keep);
    out.capped = true;
  }
  out.bytes = bytes + 256;
  return out;
}

void FillFootprintsResponse(const storage::SceneRecord& scene,
                            const SceneFootprints& fp,
                            const v1::GetSceneFootprintsRequest& req,
                            v1::GetSceneFootprintsResponse* resp) {
  resp->set_scene_id(scene.id);
  resp->set_kind(SceneKindToProto(scene.kind));
  resp->set_crs(scene.crs);
  resp->set_source(fp.source);
  const size_t limit = static_cast<size_t>(
      req.max_features() > 0 ? req.max_features() : kMaxFootprintFeatures);
  int64_t bytes = 0, vertices = 0;
  bool cut = false;
  for (const SceneFeature& f : fp.features) {
    if (static_cast<size_t>(resp->footprints_size()) >= limit) {
      cut = true;
      break;
    }
    SceneFeature g = f;
    report::SimplifyFeature(req.simplify_m(), &g);
    const int64_t b = FeatureBytes(g);
    if (bytes + b > kMaxFootprintAnswerBytes) {
      cut = true;
      break;
    }
    bytes += b;
    vertices += g.VertexCount();
    ToProto(g, resp->add_footprints());
  }
  resp->set_feature_count(resp->footprints_size());
  resp->set_total_feature_count(
      static_cast<int32_t>(std::min<int64_t>(fp.total_features, INT32_MAX)));
  resp->set_truncated(cut || fp.capped);
  resp->set_vertex_count(vertices);
}

std::string FootprintCache::KeyOf(const storage::SceneRecord& scene) {
  // The CRS decides the weld (degrees or metres).
  return StrCat(scene.sha256, "|", SceneKindName(scene.kind), "|", scene.format,
                "|", scene.crs);
}

std::shared_ptr<const SceneFootprints> FootprintCache::Find(
    const std::string& key) {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = index_.find(key);
  if (it == index_.end()) return nullptr;
  lru_.splice(lru_.begin(), lru_, it->second);
  return it->second->second;
}

void FootprintCache::Insert(const std::string& key,
                            std::shared_ptr<const SceneFootprints> value) {
  if (value == nullptr || value->bytes > budget_) return;
  std::lock_guard<std::mutex> lock(mu_);
  if (const auto it = index_.find(key); it != index_.end()) {
    bytes_ -= it->second->second->bytes;
    lru_.erase(it->second);
    index_.erase(it);
  }
  bytes_ += value->bytes;
  lru_.emplace_front(key, std::move(value));
  index_[key] = lru_.begin();
  while (bytes_ > budget_ && !lru_.empty()) {
    bytes_ -= lru_.back().second->bytes;
    index_.erase(lru_.back().first);
    lru_.pop_back();
  }
}

grpc::ServerUnaryReactor* ServeSceneFootprints(
    const ServiceDeps& deps, IngestExecutor* executor, FootprintCache* cache,
    grpc::CallbackServerContext* ctx, const v1::GetSceneFootprintsRequest* req,
    v1::GetSceneFootprintsResponse* resp) {
  if (auto who = deps.gate->Authorize(ctx); !who.ok()) {
    return FinishUnary(ctx, who.status());
  }
  if (absl::Status s = CheckFootprintsRequest(*req); !s.ok()) {
    return FinishUnary(ctx, s);
  }
  auto scene = deps.store->GetScene(req->scene_id());
  if (!scene.ok()) {
    return FinishUnary(ctx, absl::IsNotFound(scene.status())
                                ? WithReason(scene.status(), "SCENE_NOT_FOUND")
                                : scene.status());
  }
  const std::string key = FootprintCache::KeyOf(*scene);
  if (auto hit = cache->Find(key)) {
    FillFootprintsResponse(*scene, *hit, *req, resp);
    return FinishUnary(ctx, absl::OkStatus());
  }
  auto* reactor = new FootprintsReactor();
  auto run = [&deps, cache, reactor, resp, key, rec = *scene, r = *req] {
    absl::StatusOr<SceneFootprints> fp =
        absl::CancelledError("the client went away");
    const auto t0 = std::chrono::steady_clock::now();
    // The readers return errors, but whatever throws must end this RPC,
    // not leave it open.
    try {
      if (!reactor->cancel().IsCancelled())
        fp = ComputeSceneFootprints(rec, *deps.blobs, reactor->cancel());
    } catch (const std::bad_alloc&) {
      fp = absl::ResourceExhaustedError("not enough memory for the footprints");
    } catch (const std::exception& e) {
      fp = absl::InternalError(StrCat("footprints failed: ", e.what()));
    }
    if (fp.ok()) {
      const double ms = std::chrono::duration<double, std::milli>(
                            std::chrono::steady_clock::now() - t0)
                            .count();
      spdlog::info("scene {}: {} footprints in {:.0f} ms", rec.id,
                   fp->total_features, ms);
      auto shared = std::make_shared<const SceneFootprints>(*std::move(fp));
      cache->Insert(key, shared);
      FillFootprintsResponse(rec, *shared, r, resp);
      reactor->Finish(grpc::Status::OK);
      return;
    }
    reactor->Finish(ToGrpc(fp.status()));
  };
  if (executor == nullptr) {
    run();
    return reactor;
  }
  const absl::Status queued =
      executor->Submit(EstimateFootprintBytes(*scene), std::move(run));
  if (!queued.ok()) reactor->Finish(ToGrpc(queued));
  return reactor;
}

}  // namespace vantage::server
