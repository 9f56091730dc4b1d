#include "server/scene_ingest.h"

#include <fmt/ranges.h>

#include <cmath>
#include <fstream>
#include <map>
#include <set>

#include "core/common/status_macros.h"
#include "core/common/status_reason.h"
#include "core/common/strings.h"
#include "core/geo/crs_transformer.h"
#include "core/geometry/aabb.h"
#include "core/io/camera_poses.h"
#include "core/io/cityjson_reader.h"
#include "core/io/las_reader.h"
#include "core/io/obj_reader.h"
#include "core/io/off_reader.h"
#include "core/io/scene_format.h"
#include "core/io/waypoints_io.h"
#include "core/mission/formats/import.h"
#include "core/pcl_adapter/pcl_io.h"
#include "server/convert.h"

namespace vantage::server {

namespace {

const std::set<std::string>& FormatsOf(storage::SceneKind kind) {
  static const std::set<std::string> kWaypoints = {
      "csv",      "geojson",    "qgc-plan", "mavlink-wpl",
      "dji-wpml", "litchi-csv", "kml"};
  static const std::set<std::string> kPointCloud = {"las", "laz", "ply", "pcd"};
  static const std::set<std::string> kCity = {"cityjson", "cityjsonseq"};
  static const std::set<std::string> kMesh = {"obj", "off", "ply"};
  static const std::set<std::string> kCameras = {"csv", "txt"};
  switch (kind) {
    case storage::SceneKind::kWaypoints:
      return kWaypoints;
    case storage::SceneKind::kPointCloud:
      return kPointCloud;
    case storage::SceneKind::kCityModel:
      return kCity;
    case storage::SceneKind::kMesh:
      return kMesh;
    case storage::SceneKind::kCameras:
      return kCameras;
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

// Mission formats (qgc-plan, ...) state WGS84: their CRS goes to
// *file_crs for CheckDeclaredCrs, as LasStats does.
absl::StatusOr<v1::SceneStats> WaypointStats(const std::string& format,
                                             const std::string& path,
                                             std::string* file_crs) {
  ASSIGN_OR_RETURN(const io::WaypointFormat f, io::ParseWaypointFormat(format));
  ASSIGN_OR_RETURN(io::WaypointFile file,
                   mission::formats::ReadSceneWaypointsFile(path, f));
  *file_crs = file.crs;
  const std::vector<io::Waypoint>& wps = file.waypoints;
  geometry::Aabb box;
  for (const auto& w : wps) box.Extend(w.position);
  v1::SceneStats stats;
  SetBbox(box, &stats);
  stats.set_element_count(static_cast<int64_t>(wps.size()));
  (*stats.mutable_counts())["waypoints"] = static_cast<int64_t>(wps.size());
  return stats;
}

// Streams the whole file: the header's bbox and counts are not trusted.
absl::StatusOr<v1::SceneStats> LasStats(const std::string& path,
                                        std::string* file_crs) {
  ASSIGN_OR_RETURN(auto reader, io::LasReader::Open(path));
  geometry::Aabb box;
  std::map<int, int64_t> classes;
  std::vector<io::LasPoint> batch;
  int64_t n = 0;
  while (true) {
    batch.clear();
    ASSIGN_OR_RETURN(const size_t got, reader->ReadBatch(1 << 16, &batch));
    if (got == 0) break;
    for (const auto& p : batch) {
      box.Extend(p.position);
      ++classes[p.classification];
    }
    n += static_cast<int64_t>(got);
  }
  if (n == 0) return absl::InvalidArgumentError("LAS file holds no points");
  v1::SceneStats stats;
  SetBbox(box, &stats);
  stats.set_element_count(n);
  auto& counts = *stats.mutable_counts();
  counts["points"] = n;
  for (const auto& [c, k] : classes) counts[StrCat("class_", c)] = k;
  counts["point_format"] = reader->header().point_format;
  const io::LasHeader& h = reader->header();
  if (h.epsg) counts["file_epsg"] = *h.epsg;
  // The WKT is the fuller statement (LAS 1.4 makes it the CRS record of
  // point formats 6-10), the GeoTIFF key the fallback.
  if (!h.wkt.empty()) {
    *file_crs = h.wkt;
  } else if (h.epsg) {
    *file_crs = StrCat("EPSG:", *h.epsg);
  }
  return stats;
}

absl::StatusOr<v1::SceneStats> CityStats(const std::string& path,
                                         std::string* file_crs) {
  ASSIGN_OR_RETURN(const io::CityModel model, io::ReadCityJsonFile(path));
  if (model.buildings.empty()) {
    return absl::InvalidArgumentError(
        "the city model has no Building or BuildingPart with geometry");
  }
  v1::SceneStats stats;
  SetBbox(model.bbox, &stats);
  stats.set_element_count(static_cast<int64_t>(model.buildings.size()));
  auto& counts = *stats.mutable_counts();
  int64_t triangles = 0, roofs = 0;
  for (const auto& b : model.buildings) {
    triangles += static_cast<int64_t>(b.mesh.triangles.size());
    for (const auto& f : b.faces) roofs += f.type == io::SurfaceType::kRoof;
  }
  counts["buildings_with_geometry"] =
      static_cast<int64_t>(model.buildings.size());
  counts["vertices"] = model.vertex_count;
  counts["triangles"] = triangles;
  counts["roof_faces"] = roofs;
  for (const auto& [type, k] : model.object_counts)
    counts[StrCat("objects_", type)] = k;
  if (!model.crs.empty()) {
    if (const auto code = ParseInt(model.crs.substr(5)))
      counts["file_epsg"] = *code;
    *file_crs = model.crs;
  }
  return stats;
}

absl::StatusOr<v1::SceneStats> ObjStats(const std::string& path) {
  ASSIGN_OR_RETURN(const io::ObjMesh m, io::ReadObjFile(path));
  geometry::Aabb box;
  for (const auto& v : m.mesh.vertices) box.Extend(v);
  v1::SceneStats stats;
  SetBbox(box, &stats);
  stats.set_element_count(static_cast<int64_t>(m.mesh.triangles.size()));
  auto& counts = *stats.mutable_counts();
  counts["triangles"] = static_cast<int64_t>(m.mesh.triangles.size());
  counts["vertices"] = static_cast<int64_t>(m.mesh.vertices.size());
  counts["groups"] = static_cast<int64_t>(m.groups.size());
  return stats;
}

// OFF and PLY meshes: the whole mesh is read, so a file that ingests is
// one a reconstruct job can load.
absl::StatusOr<v1::SceneStats> MeshStats(const std::string& format,
                                         const std::string& path) {
  geometry::TriangleMesh mesh;
  if (format == "off") {
    ASSIGN_OR_RETURN(mesh, io::ReadOffFile(path));
  } else {
    ASSIGN_OR_RETURN(mesh, pcl_adapter::ReadMeshFile(path));
  }
  geometry::Aabb box;
  for (const auto& v : mesh.vertices) box.Extend(v);
  v1::SceneStats stats;
  SetBbox(box, &stats);
  stats.set_element_count(static_cast<int64_t>(mesh.triangles.size()));
  auto& counts = *stats.mutable_counts();
  counts["triangles"] = static_cast<int64_t>(mesh.triangles.size());
  counts["vertices"] = static_cast<int64_t>(mesh.vertices.size());
  return stats;
}

// Camera poses state no CRS (Metashape's "# CoordinateSystem" comment is
// not read): the declared one applies, as for vantage's waypoint CSV.
absl::StatusOr<v1::SceneStats> CameraStats(const std::string& path) {
  ASSIGN_OR_RETURN(const std::vector<io::CameraPoseRecord> cams,
                   io::ReadCameraPosesFile(path));
  geometry::Aabb box;
  int64_t with_intrinsics = 0;
  for (const auto& c : cams) {
    box.Extend(c.position);
    with_intrinsics += c.intrinsics.has_value();
  }
  v1::SceneStats stats;
  SetBbox(box, &stats);
  stats.set_element_count(static_cast<int64_t>(cams.size()));
  auto& counts = *stats.mutable_counts();
  counts["cameras"] = static_cast<int64_t>(cams.size());
  counts["with_intrinsics"] = with_intrinsics;
  return stats;
}

}  // namespace

absl::StatusOr<std::string> InferFormat(storage::SceneKind kind,
                                        const std::string& name,
                                        const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string head(512, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  if (kind == storage::SceneKind::kCameras) {
    return io::InferCameraPoseFormat(name, head);
  }
  ASSIGN_OR_RETURN(std::string format, io::InferSceneFormat(name, head));
  // A JSON document whose head does not name its type: the kind decides
  // (a city model's "type" may come after megabytes of CityObjects).
  if (format == "geojson" && kind == storage::SceneKind::kCityModel)
    format = "cityjson";
  return ToLower(format);
}

absl::StatusOr<IngestResult> IngestScene(storage::SceneKind kind,
                                         std::string format,
                                         const std::string& name,
                                         const std::string& path) {
  if (format.empty()) {
    ASSIGN_OR_RETURN(format, InferFormat(kind, name, path));
  }
  format = ToLower(format);
  const auto& allowed = FormatsOf(kind);
  if (!allowed.contains(format)) {
    return absl::InvalidArgumentError(StrCat(
        "format '", format, "' is not a ", SceneKindName(kind),
        " format (allowed: ", fmt::format("{}", fmt::join(allowed, ", ")),
        ")"));
  }
  IngestResult out;
  out.format = format;
  switch (kind) {
    case storage::SceneKind::kWaypoints: {
      ASSIGN_OR_RETURN(out.stats, WaypointStats(format, path, &out.file_crs));
      return out;
    }
    case storage::SceneKind::kPointCloud: {
      if (format == "las" || format == "laz") {
        // LasReader decodes LAZ transparently, chunk by chunk.
        ASSIGN_OR_RETURN(out.stats, LasStats(path, &out.file_crs));
        return out;
      }
      if (format == "ply" || format == "pcd") {
        ASSIGN_OR_RETURN(const geometry::PointCloud pc,
                         pcl_adapter::ReadPointCloudFile(path, format));
        geometry::Aabb box;
        for (const auto& p : pc.points) box.Extend(p);
        SetBbox(box, &out.stats);
        out.stats.set_element_count(static_cast<int64_t>(pc.size()));
        (*out.stats.mutable_counts())["points"] =
            static_cast<int64_t>(pc.size());
        return out;
      }
      break;
    }
    case storage::SceneKind::kCityModel: {
      ASSIGN_OR_RETURN(out.stats, CityStats(path, &out.file_crs));
      return out;
    }
    case storage::SceneKind::kMesh: {
      if (format == "obj") {
        ASSIGN_OR_RETURN(out.stats, ObjStats(path));
        return out;
      }
      if (format == "off" || format == "ply") {
        ASSIGN_OR_RETURN(out.stats, MeshStats(format, path));
        return out;
      }
      break;
    }
    case storage::SceneKind::kCameras: {
      // "csv" and "txt" (Metashape, Pix4D exports) are one parser.
      ASSIGN_OR_RETURN(out.stats, CameraStats(path));
      return out;
    }
  }
  return absl::UnimplementedError(StrCat(
      format, " ", SceneKindName(kind),
      " scenes are not readable by this vantaged yet (meshes: OBJ, OFF, PLY)"));
}

absl::Status CheckDeclaredCrs(const std::string& declared,
                              const IngestResult& ingest) {
  if (ingest.file_crs.empty() || geo::IsLocalCrs(declared) ||
      !ingest.stats.has_bbox()) {
    return absl::OkStatus();
  }
  const auto& b = ingest.stats.bbox();
  const std::vector<Eigen::Vector2d> corners = {{b.min().x(), b.min().y()},
                                                {b.max().x(), b.min().y()},
                                                {b.max().x(), b.max().y()},
                                                {b.min().x(), b.max().y()}};
  const absl::StatusOr<double> apart =
      geo::MaxHorizontalDisagreementM(ingest.file_crs, declared, corners);
  // `declared` was validated, so an error means PROJ cannot read what the
  // file wrote: nothing to compare with.
  if (!apart.ok() || *apart <= kCrsAgreementM) return absl::OkStatus();
  const std::string how =
      std::isfinite(*apart)
          ? StrCat("its bbox corners land up to ",
                   fmt::format("{:.0f}", *apart), " m apart")
          : std::string("its bbox corners cannot be read in both");
  return WithReason(absl::InvalidArgumentError(
                        StrCat("metadata.crs ", geo::DescribeCrs(declared),
                               " contradicts the CRS the file states, ",
                               geo::DescribeCrs(ingest.file_crs), ": ", how,
                               " (declare the file's CRS, or fix the file)")),
                    "CRS_CONTRADICTS_FILE");
}

}  // namespace vantage::server
