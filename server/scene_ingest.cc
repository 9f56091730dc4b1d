#include "server/scene_ingest.h"

#include <fmt/ranges.h>

#include <fstream>
#include <set>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/geometry/aabb.h"
#include "core/io/scene_format.h"
#include "core/io/waypoints_io.h"
#include "server/convert.h"

namespace vantage::server {

namespace {

const std::set<std::string>& FormatsOf(storage::SceneKind kind) {
  static const std::set<std::string> kWaypoints = {"csv", "geojson"};
  static const std::set<std::string> kPointCloud = {"las", "laz", "ply", "pcd"};
  static const std::set<std::string> kCity = {"cityjson", "cityjsonseq"};
  static const std::set<std::string> kMesh = {"obj", "ply"};
  switch (kind) {
    case storage::SceneKind::kWaypoints: return kWaypoints;
    case storage::SceneKind::kPointCloud: return kPointCloud;
    case storage::SceneKind::kCityModel: return kCity;
    case storage::SceneKind::kMesh: return kMesh;
  }
  return kWaypoints;
}

void SetBbox(const geometry::Aabb& box, v1::SceneStats* stats) {
  if (box.empty()) return;
  auto* b = stats->mutable_bbox();
  b->mutable_min()->set_x(box.min.x());
  b->mutable_min()->set_y(box.min.y());
  b->mutable_min()->set_z(box.min.z());
  b->mutable_max()->set_x(box.max.x());
  b->mutable_max()->set_y(box.max.y());
  b->mutable_max()->set_z(box.max.z());
}

absl::StatusOr<v1::SceneStats> WaypointStats(const std::string& format, const std::string& path) {
  ASSIGN_OR_RETURN(const io::WaypointFormat f, io::ParseWaypointFormat(format));
  ASSIGN_OR_RETURN(const std::vector<io::Waypoint> wps, io::ReadWaypointsFile(path, f));
  geometry::Aabb box;
  for (const auto& w : wps) box.Extend(w.position);
  v1::SceneStats stats;
  SetBbox(box, &stats);
  stats.set_element_count(static_cast<int64_t>(wps.size()));
  (*stats.mutable_counts())["waypoints"] = static_cast<int64_t>(wps.size());
  return stats;
}

}  // namespace

absl::StatusOr<IngestResult> IngestScene(storage::SceneKind kind, std::string format,
                                         const std::string& name, const std::string& path) {
  if (format.empty()) {
    std::ifstream in(path, std::ios::binary);
    std::string head(512, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<size_t>(in.gcount()));
    ASSIGN_OR_RETURN(format, io::InferSceneFormat(name, head));
  }
  format = ToLower(format);
  const auto& allowed = FormatsOf(kind);
  if (!allowed.contains(format)) {
    return absl::InvalidArgumentError(StrCat("format '", format, "' is not a ", SceneKindName(kind),
                                             " format (allowed: ", fmt::format("{}", fmt::join(allowed, ", ")), ")"));
  }
  IngestResult out;
  out.format = format;
  switch (kind) {
    case storage::SceneKind::kWaypoints: {
      ASSIGN_OR_RETURN(out.stats, WaypointStats(format, path));
      return out;
    }
    default:
      return absl::UnimplementedError(
          StrCat(SceneKindName(kind), " scenes are not supported by this vantaged yet"));
  }
}

}  // namespace vantage::server
