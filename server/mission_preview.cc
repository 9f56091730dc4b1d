#include "server/mission_preview.h"

#include <algorithm>
#include <ctime>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "core/common/params.h"
#include "core/common/status_macros.h"
#include "core/common/status_reason.h"
#include "core/common/strings.h"
#include "core/geo/crs_transformer.h"
#include "core/io/cityjson_reader.h"
#include "core/mission/mission_io.h"
#include "core/reconstruct/target_mesh.h"
#include "core/report/footprints.h"
#include "core/report/preview.h"
#include "server/convert.h"
#include "server/ingest_executor.h"
#include "server/job_pipeline.h"
#include "vantage/v1/job.pb.h"
#include "vantage/v1/scene.pb.h"

namespace vantage::server {

namespace {

using Vec2 = Eigen::Vector2d;

// Horizontal positions from one scene's CRS into the planning CRS (the
// identity when they are equivalent or both LOCAL).
class PlanTransform {
 public:
  static absl::StatusOr<PlanTransform> Make(const std::string& from,
                                            const std::string& to) {
    PlanTransform t;
    if (geo::IsLocalCrs(from) || geo::IsLocalCrs(to)) {
      if (geo::IsLocalCrs(from) != geo::IsLocalCrs(to)) {
        return absl::FailedPreconditionError("one CRS is LOCAL");
      }
      return t;
    }
    ASSIGN_OR_RETURN(const bool same, geo::HorizontalCrsEquivalent(from, to));
    if (same) return t;
    ASSIGN_OR_RETURN(auto tr, geo::CrsTransformer::Horizontal(from, to));
    t.transformer_ = std::shared_ptr<geo::CrsTransformer>(std::move(tr));
    return t;
  }

  absl::StatusOr<Vec2> Apply(const Vec2& p) const {
    if (transformer_ == nullptr) return p;
    ASSIGN_OR_RETURN(const Eigen::Vector3d q,
                     transformer_->Transform(Eigen::Vector3d(p.x(), p.y(), 0)));
    return Vec2(q.x(), q.y());
  }
  absl::Status ApplyAll(std::vector<Vec2>* pts) const {
    if (transformer_ == nullptr) return absl::OkStatus();
    for (auto& p : *pts) {
      ASSIGN_OR_RETURN(p, Apply(p));
    }
    return absl::OkStatus();
  }

 private:
  std::shared_ptr<geo::CrsTransformer> transformer_;
};

report::RoutePointKind KindOf(mission::WaypointRole role) {
  switch (role) {
    case mission::WaypointRole::kTakeoff:
      return report::RoutePointKind::kTakeoff;
    case mission::WaypointRole::kSurvey:
      return report::RoutePointKind::kSurvey;
    case mission::WaypointRole::kReturn:
      return report::RoutePointKind::kReturn;
    case mission::WaypointRole::kTransit:
      return report::RoutePointKind::kTransit;
  }
  return report::RoutePointKind::kTransit;
}

// The mission indices a job stored (artifacts "mission/<k>"), ascending.
absl::StatusOr<std::vector<int>> MissionIndices(storage::Store& store,
                                                const std::string& job_id) {
  ASSIGN_OR_RETURN(const auto infos, store.ListArtifacts(job_id));
  std::vector<int> out;
  for (const auto& a : infos) {
    if (!a.name.starts_with("mission/")) continue;
    const auto k = ParseInt(std::string_view(a.name).substr(8));
    if (k.has_value() && *k >= 0 && *k < (1 << 20) &&
        MissionArtifactName(static_cast<int>(*k)) == a.name) {
      out.push_back(static_cast<int>(*k));
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string UtcMinute(int64_t ms) {
  const std::time_t t = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", &tm);
  return buf;
}

// Adds one scene's footprints or extent, transformed into the planning
// CRS; returns a note instead when it cannot be drawn.
std::optional<std::string> AddScene(const storage::SceneRecord& scene,
                                    const storage::BlobStore& blobs,
                                    const std::string& planning_crs,
                                    report::PreviewInput* in) {
  if (scene.kind == storage::SceneKind::kWaypoints ||
      scene.kind == storage::SceneKind::kCameras) {
    return std::nullopt;
  }
  const auto t = PlanTransform::Make(scene.crs, planning_crs);
  if (!t.ok()) {
    return StrCat("scene ", scene.id, " (", geo::DescribeCrs(scene.crs),
                  ") not drawn: no transformation to ",
                  geo::DescribeCrs(planning_crs));
  }
  const auto note = [&](const absl::Status& s) {
    return StrCat("scene ", scene.id, " not drawn: ", s.message());
  };
  report::PlanFootprints fp;
  switch (scene.kind) {
    case storage::SceneKind::kPointCloud: {
      v1::SceneStats stats;
      if (absl::Status s = FromJson(scene.stats_json, &stats, true); !s.ok())
        return note(s);
      if (!stats.has_bbox()) return std::nullopt;
      geometry::Ring2 ring = report::ExtentRing(
          Vec2(stats.bbox().min().x(), stats.bbox().min().y()),
          Vec2(stats.bbox().max().x(), stats.bbox().max().y()));
      if (ring.empty()) return std::nullopt;
      if (absl::Status s = t->ApplyAll(&ring); !s.ok()) return note(s);
      in->extents.push_back(std::move(ring));
      return std::nullopt;
    }
    case storage::SceneKind::kCityModel: {
      const auto model = io::ReadCityJsonFile(blobs.PathOf(scene.blob_id));
      if (!model.ok()) return note(model.status());
      fp = report::CityModelFootprints(*model);
      break;
    }
    case storage::SceneKind::kMesh: {
      const auto mesh = reconstruct::LoadTargetMesh(
          blobs.PathOf(scene.blob_id), scene.format, {}, CancelToken());
      if (!mesh.ok()) return note(mesh.status());
      fp = report::MeshFootprints(mesh->mesh);
      break;
    }
    case storage::SceneKind::kWaypoints:
    case storage::SceneKind::kCameras:
      return std::nullopt;
  }
  for (auto& ring : fp.fill) {
    if (absl::Status s = t->ApplyAll(&ring); !s.ok()) return note(s);
    in->footprint_fill.push_back(std::move(ring));
  }
  for (auto& line : fp.outline) {
    if (absl::Status s = t->ApplyAll(&line); !s.ok()) return note(s);
    in->footprint_outline.push_back(std::move(line));
  }
  return std::nullopt;
}

// The ROIs of a repair job (rois.json), from the city model's CRS.
absl::Status AddRois(storage::Store& store, const std::string& job_id,
                     const PlanTransform& t, report::PreviewInput* in) {
  auto art = store.GetArtifact(job_id, "rois.json");
  if (absl::IsNotFound(art.status())) return absl::OkStatus();
  if (!art.ok()) return art.status();
  v1::RepairRois rois;
  RETURN_IF_ERROR(FromJson(art->data, &rois, true));
  for (const auto& r : rois.rois()) {
    report::PreviewRoi roi;
    for (const auto& ring : r.polygon()) {
      geometry::Ring2 pts;
      const int n = std::min(ring.x_size(), ring.y_size());
      for (int i = 0; i < n; ++i) pts.emplace_back(ring.x(i), ring.y(i));
      RETURN_IF_ERROR(t.ApplyAll(&pts));
      roi.rings.push_back(std::move(pts));
    }
    in->rois.push_back(std::move(roi));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<PreviewSize> CheckPreviewSize(int width_px, int height_px) {
  PreviewSize s;
  if (width_px != 0) s.width_px = width_px;
  if (height_px != 0) s.height_px = height_px;
  const auto check = [](std::string_view field, int v) -> absl::Status {
    if (v < kMinPreviewSidePx || v > kMaxPreviewSidePx) {
      return params::FieldError(
          std::string(field),
          StrCat("must be in ", kMinPreviewSidePx, "..", kMaxPreviewSidePx,
                 " (0: the default), got ", v));
    }
    return absl::OkStatus();
  };
  RETURN_IF_ERROR(check("width_px", s.width_px));
  RETURN_IF_ERROR(check("height_px", s.height_px));
  return s;
}

int64_t EstimatePreviewBytes(storage::Store& store, const std::string& job_id,
                             const PreviewSize& size) {
  // The ARGB surface, the hatch and the PNG (at most as large again).
  int64_t bytes = int64_t{8} * size.width_px * size.height_px + (4 << 20);
  const auto job = store.GetJob(job_id);
  if (!job.ok()) return bytes;
  for (const std::string& id : job->scene_ids) {
    const auto scene = store.GetScene(id);
    if (!scene.ok()) continue;
    if (scene->kind == storage::SceneKind::kCityModel ||
        scene->kind == storage::SceneKind::kMesh) {
      bytes += EstimateIngestBytes(scene->format, scene->size_bytes);
    }
  }
  return bytes;
}

absl::StatusOr<storage::JobRecord> SucceededJob(storage::Store& store,
                                                const std::string& job_id,
                                                std::string_view why) {
  auto found = store.GetJob(job_id);
  if (!found.ok()) {
    return absl::IsNotFound(found.status())
               ? WithReason(found.status(), "JOB_NOT_FOUND")
               : found.status();
  }
  if (found->state != storage::JobState::kSucceeded) {
    return absl::FailedPreconditionError(
        StrCat("job '", job_id, "' is ", storage::JobStateName(found->state),
               "; ", why));
  }
  return found;
}

absl::StatusOr<JobPreview> RenderJobPreview(storage::Store& store,
                                            const storage::BlobStore& blobs,
                                            const std::string& job_id,
                                            const PreviewSize& size) {
  ASSIGN_OR_RETURN(const storage::JobRecord job,
                   SucceededJob(store, job_id,
                                "it has no missions to preview until it "
                                "SUCCEEDED"));
  ASSIGN_OR_RETURN(const std::vector<int> indices,
                   MissionIndices(store, job_id));
  if (indices.empty()) {
    return absl::FailedPreconditionError(
        StrCat("job '", job_id, "' has no missions to preview"));
  }
  std::vector<mission::Mission> missions;
  for (const int k : indices) {
    ASSIGN_OR_RETURN(const storage::Artifact art,
                     store.GetArtifact(job_id, MissionArtifactName(k)));
    auto m = mission::MissionFromJson(art.data);
    if (!m.ok()) {
      return absl::DataLossError(
          StrCat("stored mission ", k, " unreadable: ", m.status().message()));
    }
    missions.push_back(*std::move(m));
  }
  const std::string planning_crs = missions.front().crs;

  report::PreviewInput in;
  in.title = StrCat(job.id, " \u00b7 ", job.type);
  in.crs = planning_crs;
  std::vector<std::string> notes;
  for (const auto& [key, value] : job.labels) {
    if (key.starts_with("vantage.")) continue;
    notes.push_back(StrCat(key, "=", value));
  }
  if (job.finished_at_ms > 0)
    notes.push_back(StrCat("planned ", UtcMinute(job.finished_at_ms)));

  // Scenes: footprints / extents. The first scene's CRS is the one a
  // repair job's ROIs are in (its city model).
  std::string first_crs;
  for (size_t i = 0; i < job.scene_ids.size(); ++i) {
    const auto scene = store.GetScene(job.scene_ids[i]);
    if (!scene.ok()) {
      if (!absl::IsNotFound(scene.status())) return scene.status();
      notes.push_back(StrCat("scene ", job.scene_ids[i], " deleted"));
      continue;
    }
    if (i == 0) first_crs = scene->crs;
    if (auto note = AddScene(*scene, blobs, planning_crs, &in)) {
      notes.push_back(*std::move(note));
    }
  }
  if (!first_crs.empty()) {
    if (auto t = PlanTransform::Make(first_crs, planning_crs); t.ok()) {
      RETURN_IF_ERROR(AddRois(store, job_id, *t, &in));
    }
  }

  for (const mission::Mission& m : missions) {
    report::PreviewRoute r;
    r.uav_index = m.uav_index;
    for (const mission::MissionWaypoint& w : m.waypoints) {
      const Vec2 p(w.position.x(), w.position.y());
      r.points.push_back({p, KindOf(w.role)});
      if (w.role == mission::WaypointRole::kSurvey) {
        ++r.survey_waypoints;
        in.viewpoints.push_back({p, m.uav_index});
      }
    }
    r.home = Vec2(m.home.position.x(), m.home.position.y());
    r.length_m = m.length_m;
    r.flight_time_s = m.flight_time_s;
    r.sortie_count = m.sortie_count;
    in.routes.push_back(std::move(r));
  }
  for (size_t i = 0; i < notes.size(); ++i) {
    in.subtitle += StrCat(i == 0 ? "" : " \u00b7 ", notes[i]);
  }

  report::PreviewOptions o;
  o.width_px = size.width_px;
  o.height_px = size.height_px;
  ASSIGN_OR_RETURN(std::string png, report::RenderPreview(in, o));
  JobPreview out;
  out.png = std::move(png);
  out.width_px = size.width_px;
  out.height_px = size.height_px;
  out.filename = StrCat(job.id, ".preview.png");
  return out;
}

}  // namespace vantage::server
