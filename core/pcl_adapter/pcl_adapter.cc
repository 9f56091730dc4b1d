#include "core/pcl_adapter/pcl_adapter.h"

#include <fcntl.h>
#include <pcl/features/normal_3d.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/surface/poisson.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <unordered_map>

#include "core/common/strings.h"

namespace vantage::pcl_adapter {

namespace {

Eigen::Vector3d Centre(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d lo = points[0], hi = points[0];
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return 0.5 * (lo + hi);
}

// PCL's Poisson code (PoissonRecon) printf()s diagnostics such as "Vertex
// pair not in list" to stdout; vantaged's stdout is not a log. Silence fd 1
// for the duration (process-wide; serialised so concurrent reconstructions
// restore it correctly).
class StdoutSilencer {
 public:
  StdoutSilencer() : lock_(Mutex()) {
    std::fflush(stdout);
    saved_ = ::dup(1);
    const int devnull = ::open("/dev/null", O_WRONLY);
    if (devnull >= 0) {
      ::dup2(devnull, 1);
      ::close(devnull);
    }
  }
  ~StdoutSilencer() {
    std::fflush(stdout);
    if (saved_ >= 0) {
      ::dup2(saved_, 1);
      ::close(saved_);
    }
  }

 private:
  static std::mutex& Mutex() {
    static std::mutex* m = new std::mutex();
    return *m;
  }
  std::lock_guard<std::mutex> lock_;
  int saved_ = -1;
};

}  // namespace

absl::StatusOr<std::vector<Eigen::Vector3d>> EstimateNormals(
    const std::vector<Eigen::Vector3d>& points, int k) {
  if (k < 3)
    return absl::InvalidArgumentError("normal estimation needs k >= 3");
  if (points.size() < static_cast<size_t>(k)) {
    return absl::InvalidArgumentError(
        StrCat("normal estimation needs at least ", k, " points"));
  }
  const Eigen::Vector3d c = Centre(points);
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->reserve(points.size());
  for (const auto& p : points) {
    const Eigen::Vector3d q = p - c;
    cloud->push_back(pcl::PointXYZ(static_cast<float>(q.x()),
                                   static_cast<float>(q.y()),
                                   static_cast<float>(q.z())));
  }
  pcl::PointCloud<pcl::Normal> normals;
  try {
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    ne.setInputCloud(cloud);
    ne.setSearchMethod(std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
    ne.setKSearch(k);
    ne.setViewPoint(0, 0, 1e6);  // orient towards the sky
    ne.compute(normals);
  } catch (const std::exception& e) {
    return absl::InternalError(StrCat("PCL normal estimation: ", e.what()));
  }
  std::vector<Eigen::Vector3d> out(points.size(), Eigen::Vector3d::UnitZ());
  for (size_t i = 0; i < points.size() && i < normals.size(); ++i) {
    const auto& n = normals[i];
    Eigen::Vector3d v(n.normal_x, n.normal_y, n.normal_z);
    if (!v.allFinite() || v.norm() < 0.5) continue;
    v.normalize();
    if (v.z() < 0) v = -v;
    out[i] = v;
  }
  // "Up" says nothing for walls (|n_z| ~ 0): orient them towards the lower
  // side of the scene's height field (max z in 1 m columns) 2 m away on
  // either side - the roof behind a wall is inside, the street in front of
  // it lower - so Poisson sees one consistent outward field.
  std::unordered_map<int64_t, float> top;
  const auto key = [](double x, double y) {
    return (static_cast<int64_t>(std::floor(x)) << 32) ^
           (static_cast<int64_t>(std::floor(y)) & 0xffffffff);
  };
  for (const auto& p : points) {
    auto [it, inserted] =
        top.emplace(key(p.x(), p.y()), static_cast<float>(p.z()));
    if (!inserted) it->second = std::max(it->second, static_cast<float>(p.z()));
  }
  const auto height = [&](const Eigen::Vector3d& q) {
    const auto it = top.find(key(q.x(), q.y()));
    return it == top.end() ? -std::numeric_limits<float>::infinity()
                           : it->second;
  };
  for (size_t i = 0; i < out.size(); ++i) {
    Eigen::Vector3d& v = out[i];
    if (std::abs(v.z()) > 0.5) continue;
    const Eigen::Vector3d h(v.x(), v.y(), 0);
    if (h.norm() < 1e-6) continue;
    const Eigen::Vector3d step = 2.0 * h.normalized();
    if (height(points[i] + step) > height(points[i] - step)) v = -v;
  }
  return out;
}

absl::StatusOr<geometry::TriangleMesh> PoissonSurface(
    const std::vector<Eigen::Vector3d>& points,
    const std::vector<Eigen::Vector3d>& normals, int depth) {
  if (points.size() < 16)
    return absl::InvalidArgumentError(
        "Poisson reconstruction needs at least 16 points");
  if (normals.size() != points.size())
    return absl::InvalidArgumentError("one normal per point");
  if (depth < 4 || depth > 12)
    return absl::InvalidArgumentError("Poisson depth must be in 4..12");
  const Eigen::Vector3d c = Centre(points);
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointNormal>>();
  cloud->reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    pcl::PointNormal pn;
    const Eigen::Vector3d q = points[i] - c;
    pn.x = static_cast<float>(q.x());
    pn.y = static_cast<float>(q.y());
    pn.z = static_cast<float>(q.z());
    pn.normal_x = static_cast<float>(normals[i].x());
    pn.normal_y = static_cast<float>(normals[i].y());
    pn.normal_z = static_cast<float>(normals[i].z());
    cloud->push_back(pn);
  }
  pcl::PolygonMesh mesh;
  try {
    pcl::Poisson<pcl::PointNormal> poisson;
    poisson.setDepth(depth);
    poisson.setInputCloud(cloud);
    StdoutSilencer quiet;
    poisson.reconstruct(mesh);
  } catch (const std::exception& e) {
    return absl::InternalError(StrCat("PCL Poisson: ", e.what()));
  }
  pcl::PointCloud<pcl::PointXYZ> verts;
  pcl::fromPCLPointCloud2(mesh.cloud, verts);
  geometry::TriangleMesh out;
  out.vertices.reserve(verts.size());
  for (const auto& v : verts)
    out.vertices.push_back(Eigen::Vector3d(v.x, v.y, v.z) + c);
  for (const auto& poly : mesh.polygons) {
    if (poly.vertices.size() < 3) continue;
    for (size_t k = 1; k + 1 < poly.vertices.size(); ++k) {
      out.triangles.emplace_back(static_cast<int>(poly.vertices[0]),
                                 static_cast<int>(poly.vertices[k]),
                                 static_cast<int>(poly.vertices[k + 1]));
    }
  }
  if (out.triangles.empty())
    return absl::InternalError("Poisson reconstruction produced no triangles");
  return out;
}

}  // namespace vantage::pcl_adapter
