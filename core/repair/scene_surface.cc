#include "core/repair/scene_surface.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/pcl_adapter/pcl_adapter.h"
#include "core/repair/height_field.h"
#include "core/routing/obstacle_avoidance.h"

namespace vantage::repair {

namespace {

constexpr uint8_t kClassLowNoise = 7, kClassHighNoise = 18;

absl::Status Cancelled() { return absl::CancelledError("cancelled"); }

// The scene raster (filled): the DSM method's scene, and the grid of the
// inclined-roof normals in both methods.
absl::StatusOr<HeightField> SceneRaster(
    const std::vector<Eigen::Vector3d>& points, const std::vector<bool>& use,
    double cell_m, const CancelToken& cancel) {
  ASSIGN_OR_RETURN(HeightField g, EmptyGrid(points, cell_m, cell_m));
  RETURN_IF_ERROR(RasterizeMax(points, use, g, cancel));
  RETURN_IF_ERROR(FillEmpty(g, FillRule::kMedian, cancel));
  return g;
}

// The dsm method's obstacle surface: the max raster of the returns, gaps
// filled high, dilated exactly by the ball of radius r, meshed on its
// corners' maxima (height_field.h). Independent of the scene raster, so the
// fan-in of a district job builds it alone (docs/district.md).
absl::StatusOr<geometry::TriangleMesh> DilatedDsm(
    const geometry::PointCloud& cloud, const std::vector<bool>& use,
    const SurfaceParams& p, double r, const CancelToken& cancel) {
  // The dilated raster is padded by r so the dilation of the outermost
  // points is inside it.
  ASSIGN_OR_RETURN(HeightField g, EmptyGrid(cloud.points, p.dilated_cell_m,
                                            r + p.dilated_cell_m));
  RETURN_IF_ERROR(RasterizeMax(cloud.points, use, g, cancel));
  RETURN_IF_ERROR(FillEmpty(g, FillRule::kMax, cancel));
  ASSIGN_OR_RETURN(const HeightField d, DilateByBall(g, r, cancel));
  return MeshHeightField(d, HeightFieldMeshing::kMaxCorners, p.wall_jump_m,
                         cancel);
}

// Which points make a surface (not noise); InvalidArgument for fewer than
// 16.
absl::StatusOr<std::vector<bool>> UsablePoints(
    const geometry::PointCloud& cloud) {
  std::vector<bool> use(cloud.size(), true);
  size_t n = 0;
  for (size_t i = 0; i < cloud.size(); ++i) {
    use[i] = i >= cloud.classification.size() ||
             !IsNoiseClass(cloud.classification[i]);
    n += use[i];
  }
  if (n < 16)
    return absl::InvalidArgumentError(StrCat(
        "the scene surface needs at least 16 non-noise points, got ", n));
  return use;
}

absl::Status BuildDsm(const geometry::PointCloud& cloud,
                      const std::vector<bool>& use, const HeightField& scene,
                      const SurfaceParams& p, double r,
                      const CancelToken& cancel, ProgressSink& progress,
                      SceneSurface& out) {
  progress.Report("surface", 0.2, "scene mesh");
  ASSIGN_OR_RETURN(out.scene,
                   MeshHeightField(scene, HeightFieldMeshing::kSlopedWithWalls,
                                   p.wall_jump_m, cancel));
  progress.Report("surface", 0.5, "dilation");
  ASSIGN_OR_RETURN(out.dilated, DilatedDsm(cloud, use, p, r, cancel));
  return absl::OkStatus();
}

absl::Status BuildPoisson(const std::vector<Eigen::Vector3d>& pts,
                          const SurfaceParams& p, double r,
                          const CancelToken& cancel, ProgressSink& progress,
                          SceneSurface& out) {
  progress.Report("surface", 0.1, "normals");
  ASSIGN_OR_RETURN(const auto normals,
                   pcl_adapter::EstimateNormals(pts, p.normal_k));
  if (cancel.IsCancelled()) return Cancelled();
  progress.Report("surface", 0.3, "Poisson reconstruction");
  ASSIGN_OR_RETURN(auto raw, pcl_adapter::PoissonSurface(
                                 pts, normals, p.poisson_depth, cancel));
  out.scene = TrimToData(raw, pts, p.trim_cell_m, p.trim_margin_m);
  if (out.scene.triangles.empty())
    return absl::InternalError("the trimmed Poisson surface is empty");
  // Outward for the surface samples' normals and for the dilation alike.
  OrientOutward(out.scene);
  progress.Report("surface", 0.6, "dilation");
  std::vector<Eigen::Vector3d> vnormals;
  const std::vector<Eigen::Vector3d> shifted =
      routing::OffsetVertices(out.scene, r, &vnormals);
  ASSIGN_OR_RETURN(
      auto raw_dilated,
      pcl_adapter::PoissonSurface(shifted, vnormals, p.poisson_depth, cancel));
  out.dilated =
      TrimToData(raw_dilated, shifted, p.trim_cell_m, p.trim_margin_m);
  if (out.dilated.triangles.empty())
    return absl::InternalError("the trimmed dilated surface is empty");
  OrientOutward(out.dilated);
  return absl::OkStatus();
}

}  // namespace

bool IsNoiseClass(uint8_t cls) {
  return cls == kClassLowNoise || cls == kClassHighNoise;
}

absl::StatusOr<SceneSurface> BuildSceneSurface(
    const geometry::PointCloud& cloud, const SurfaceParams& params,
    double safety_distance_m, const CancelToken& cancel,
    ProgressSink& progress) {
  if (!(safety_distance_m > 0))
    return absl::InvalidArgumentError("safety distance must be > 0");
  ASSIGN_OR_RETURN(const std::vector<bool> use, UsablePoints(cloud));
  std::vector<Eigen::Vector3d> pts;  // usable points (Poisson input)
  progress.Report("surface", 0.0, "raster");
  ASSIGN_OR_RETURN(HeightField raster,
                   SceneRaster(cloud.points, use, params.dsm_cell_m, cancel));
  SceneSurface out;
  if (params.method == SurfaceParams::Method::kDsm) {
    RETURN_IF_ERROR(BuildDsm(cloud, use, raster, params, safety_distance_m,
                             cancel, progress, out));
  } else {
    for (size_t i = 0; i < cloud.size(); ++i)
      if (use[i]) pts.push_back(cloud.points[i]);
    RETURN_IF_ERROR(
        BuildPoisson(pts, params, safety_distance_m, cancel, progress, out));
  }
  if (cancel.IsCancelled()) return Cancelled();
  ASSIGN_OR_RETURN(out.normals, PointNormals::Create(
                                    cloud.points, use, raster, params.normal_k,
                                    params.normal_wall_probe_m));
  return out;
}

absl::StatusOr<geometry::TriangleMesh> BuildObstacleSurface(
    const geometry::PointCloud& cloud, const SurfaceParams& params,
    double safety_distance_m, const CancelToken& cancel,
    ProgressSink& progress) {
  if (params.method != SurfaceParams::Method::kDsm) {
    // Poisson's dilation is a reconstruction of the offset scene surface.
    ASSIGN_OR_RETURN(
        SceneSurface s,
        BuildSceneSurface(cloud, params, safety_distance_m, cancel, progress));
    return std::move(s.dilated);
  }
  if (!(safety_distance_m > 0))
    return absl::InvalidArgumentError("safety distance must be > 0");
  ASSIGN_OR_RETURN(const std::vector<bool> use, UsablePoints(cloud));
  progress.Report("surface", 0.0, "obstacle raster");
  ASSIGN_OR_RETURN(geometry::TriangleMesh m,
                   DilatedDsm(cloud, use, params, safety_distance_m, cancel));
  if (cancel.IsCancelled()) return Cancelled();
  return m;
}

geometry::TriangleMesh TrimToData(const geometry::TriangleMesh& mesh,
                                  const std::vector<Eigen::Vector3d>& points,
                                  double cell_m, double margin_m) {
  struct KeyHash {
    size_t operator()(const std::pair<int64_t, int64_t>& k) const {
      return std::hash<int64_t>()(k.first * 73856093) ^
             std::hash<int64_t>()(k.second * 19349663);
    }
  };
  using Key = std::pair<int64_t, int64_t>;
  std::unordered_map<Key, std::pair<double, double>, KeyHash> range;
  const auto key = [&](const Eigen::Vector3d& p) {
    return Key{static_cast<int64_t>(std::floor(p.x() / cell_m)),
               static_cast<int64_t>(std::floor(p.y() / cell_m))};
  };
  for (const auto& p : points) {
    auto [it, inserted] = range.emplace(key(p), std::make_pair(p.z(), p.z()));
    if (!inserted) {
      it->second.first = std::min(it->second.first, p.z());
      it->second.second = std::max(it->second.second, p.z());
    }
  }
  geometry::TriangleMesh out;
  std::vector<int> remap(mesh.vertices.size(), -1);
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d c = (mesh.vertices[static_cast<size_t>(t[0])] +
                               mesh.vertices[static_cast<size_t>(t[1])] +
                               mesh.vertices[static_cast<size_t>(t[2])]) /
                              3.0;
    const Key k = key(c);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int64_t dj = -1; dj <= 1; ++dj) {
      for (int64_t di = -1; di <= 1; ++di) {
        const auto it = range.find({k.first + di, k.second + dj});
        if (it == range.end()) continue;
        lo = std::min(lo, it->second.first);
        hi = std::max(hi, it->second.second);
      }
    }
    if (!std::isfinite(lo) || c.z() < lo - margin_m || c.z() > hi + margin_m)
      continue;
    Eigen::Vector3i u;
    for (int j = 0; j < 3; ++j) {
      int& m = remap[static_cast<size_t>(t[j])];
      if (m < 0) {
        m = static_cast<int>(out.vertices.size());
        out.vertices.push_back(mesh.vertices[static_cast<size_t>(t[j])]);
      }
      u[j] = m;
    }
    out.triangles.push_back(u);
  }
  return out;
}

size_t OrientOutward(geometry::TriangleMesh& mesh) {
  const size_t nv = mesh.vertices.size(), nt = mesh.triangles.size();
  std::vector<uint32_t> parent(nv);
  std::iota(parent.begin(), parent.end(), 0u);
  const auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& t : mesh.triangles) {
    const uint32_t a = find(static_cast<uint32_t>(t[0]));
    for (int k = 1; k < 3; ++k) {
      const uint32_t b = find(static_cast<uint32_t>(t[k]));
      if (a != b) parent[b] = a;
    }
  }
  // Per component: volume sum, area-weighted n_z, area, open edge count.
  struct Comp {
    double volume = 0, up = 0, area = 0;
    bool closed = true;
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    bool has_origin = false;
  };
  std::unordered_map<uint32_t, Comp> comps;
  std::unordered_map<uint64_t, int> edges;  // undirected edge -> uses
  edges.reserve(3 * nt);
  std::vector<uint32_t> comp_of(nt);
  for (size_t i = 0; i < nt; ++i) {
    const auto& t = mesh.triangles[i];
    comp_of[i] = find(static_cast<uint32_t>(t[0]));
    Comp& c = comps[comp_of[i]];
    const Eigen::Vector3d& a = mesh.vertices[static_cast<size_t>(t[0])];
    if (!c.has_origin) {
      c.origin = a;
      c.has_origin = true;
    }
    const Eigen::Vector3d pa = a - c.origin,
                          pb = mesh.vertices[static_cast<size_t>(t[1])] -
                               c.origin,
                          pc = mesh.vertices[static_cast<size_t>(t[2])] -
                               c.origin;
    const Eigen::Vector3d n = (pb - pa).cross(pc - pa);  // 2 * area
    c.volume += pa.dot(pb.cross(pc));
    c.up += n.z();
    c.area += n.norm();
    for (int k = 0; k < 3; ++k) {
      uint64_t u = static_cast<uint32_t>(t[k]),
               v = static_cast<uint32_t>(t[(k + 1) % 3]);
      if (u > v) std::swap(u, v);
      ++edges[(u << 32) | v];
    }
  }
  // An edge used once is a border; a closed component has none. Mark the
  // components that have one.
  for (const auto& [e, uses] : edges) {
    if (uses == 2) continue;
    comps[find(static_cast<uint32_t>(e >> 32))].closed = false;
  }
  double majority = 0;
  for (const auto& [id, c] : comps)
    if (!c.closed) majority += c.up;
  std::unordered_map<uint32_t, bool> flip;
  for (const auto& [id, c] : comps) {
    if (c.closed) {
      flip[id] = c.volume < 0;
    } else if (std::abs(c.up) >= 0.1 * c.area) {
      flip[id] = c.up < 0;
    } else {
      flip[id] = majority < 0;
    }
  }
  size_t flipped = 0;
  for (size_t i = 0; i < nt; ++i) {
    if (!flip[comp_of[i]]) continue;
    std::swap(mesh.triangles[i][1], mesh.triangles[i][2]);
    ++flipped;
  }
  return flipped;
}

}  // namespace vantage::repair
