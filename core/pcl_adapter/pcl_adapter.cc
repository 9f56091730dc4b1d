#include "core/pcl_adapter/pcl_adapter.h"

#include <fcntl.h>
#include <pcl/features/normal_3d.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/surface/poisson.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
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

// The reconstruction proper, in the child process: the mesh relative to
// the cloud's centre, or an error message.
struct RawMesh {
  std::vector<float> xyz;
  std::vector<int32_t> tri;
};

absl::StatusOr<RawMesh> RunPoisson(
    const pcl::PointCloud<pcl::PointNormal>::Ptr& cloud, int depth) {
  pcl::PolygonMesh mesh;
  try {
    pcl::Poisson<pcl::PointNormal> poisson;
    poisson.setDepth(depth);
    poisson.setInputCloud(cloud);
    poisson.reconstruct(mesh);
  } catch (const std::exception& e) {
    return absl::InternalError(StrCat("PCL Poisson: ", e.what()));
  }
  pcl::PointCloud<pcl::PointXYZ> verts;
  pcl::fromPCLPointCloud2(mesh.cloud, verts);
  RawMesh out;
  out.xyz.reserve(3 * verts.size());
  for (const auto& v : verts) {
    out.xyz.push_back(v.x);
    out.xyz.push_back(v.y);
    out.xyz.push_back(v.z);
  }
  for (const auto& poly : mesh.polygons) {
    if (poly.vertices.size() < 3) continue;
    for (size_t k = 1; k + 1 < poly.vertices.size(); ++k) {
      out.tri.push_back(static_cast<int32_t>(poly.vertices[0]));
      out.tri.push_back(static_cast<int32_t>(poly.vertices[k]));
      out.tri.push_back(static_cast<int32_t>(poly.vertices[k + 1]));
    }
  }
  return out;
}

bool WriteAll(int fd, const void* data, size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<size_t>(w);
  }
  return true;
}

// Child side; never returns. Message: 'M' u64 nv u64 nt float[3 nv]
// int32[3 nt], or 'E' u64 len bytes.
[[noreturn]] void PoissonChild(
    int fd, const pcl::PointCloud<pcl::PointNormal>::Ptr& cloud, int depth) {
  // PoissonRecon printf()s diagnostics ("Vertex pair not in list") to
  // stdout; vantaged's stdout is not a log. Only this process's fd 1.
  const int devnull = ::open("/dev/null", O_WRONLY);
  if (devnull >= 0) ::dup2(devnull, 1);
  const auto r = RunPoisson(cloud, depth);
  bool ok;
  if (r.ok()) {
    const uint64_t nv = r->xyz.size() / 3, nt = r->tri.size() / 3;
    ok = WriteAll(fd, "M", 1) && WriteAll(fd, &nv, 8) && WriteAll(fd, &nt, 8) &&
         WriteAll(fd, r->xyz.data(), r->xyz.size() * sizeof(float)) &&
         WriteAll(fd, r->tri.data(), r->tri.size() * sizeof(int32_t));
  } else {
    const std::string msg(r.status().message());
    const uint64_t n = msg.size();
    ok = WriteAll(fd, "E", 1) && WriteAll(fd, &n, 8) &&
         WriteAll(fd, msg.data(), msg.size());
  }
  ::_exit(ok ? 0 : 1);
}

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
    const std::vector<Eigen::Vector3d>& normals, int depth,
    const CancelToken& cancel) {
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
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0)
    return absl::InternalError(StrCat("pipe: ", std::strerror(errno)));
  std::fflush(nullptr);  // the child must not flush our buffers again
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return absl::InternalError(StrCat("fork: ", std::strerror(errno)));
  }
  if (pid == 0) {
    // Die with the caller's thread (a crashed or killed server leaves no
    // reconstruction running).
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(1);
    ::close(fds[0]);
    PoissonChild(fds[1], cloud, depth);
  }
  ::close(fds[1]);
  const auto reap = [&](bool kill) {
    if (kill) ::kill(pid, SIGKILL);
    int st = 0;
    while (::waitpid(pid, &st, 0) < 0 && errno == EINTR) {
    }
    ::close(fds[0]);
    return st;
  };
  std::string buf;
  std::vector<char> chunk(1 << 16);
  for (;;) {
    if (cancel.IsCancelled()) {
      reap(true);
      return absl::CancelledError("cancelled");
    }
    pollfd pfd{fds[0], POLLIN, 0};
    const int pr = ::poll(&pfd, 1, 10);
    if (pr < 0 && errno != EINTR) {
      const int err = errno;
      reap(true);
      return absl::InternalError(StrCat("poll: ", std::strerror(err)));
    }
    if (pr <= 0) continue;
    const ssize_t n = ::read(fds[0], chunk.data(), chunk.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      reap(true);
      return absl::InternalError(StrCat("read: ", std::strerror(err)));
    }
    if (n == 0) break;
    buf.append(chunk.data(), static_cast<size_t>(n));
  }
  const int st = reap(false);
  const auto u64 = [&](size_t at) {
    uint64_t v = 0;
    if (buf.size() >= at + 8) std::memcpy(&v, buf.data() + at, 8);
    return v;
  };
  if (buf.size() >= 9 && buf[0] == 'E')
    return absl::InternalError(buf.substr(9, u64(1)));
  if (!WIFEXITED(st) || WEXITSTATUS(st) != 0 || buf.size() < 17 ||
      buf[0] != 'M') {
    return absl::InternalError(StrCat("Poisson reconstruction process failed (",
                                      WIFSIGNALED(st)
                                          ? StrCat("signal ", WTERMSIG(st))
                                          : StrCat("exit ", WEXITSTATUS(st)),
                                      ")"));
  }
  const uint64_t nv = u64(1), nt = u64(9);
  if (buf.size() != 17 + nv * 12 + nt * 12)
    return absl::InternalError("Poisson reconstruction: truncated result");
  geometry::TriangleMesh out;
  out.vertices.reserve(nv);
  const char* p = buf.data() + 17;
  for (uint64_t i = 0; i < nv; ++i, p += 12) {
    float f[3];
    std::memcpy(f, p, 12);
    out.vertices.push_back(Eigen::Vector3d(f[0], f[1], f[2]) + c);
  }
  out.triangles.reserve(nt);
  for (uint64_t i = 0; i < nt; ++i, p += 12) {
    int32_t t[3];
    std::memcpy(t, p, 12);
    if (std::min({t[0], t[1], t[2]}) < 0 ||
        static_cast<uint64_t>(std::max({t[0], t[1], t[2]})) >= nv)
      return absl::InternalError("Poisson reconstruction: bad vertex index");
    out.triangles.emplace_back(t[0], t[1], t[2]);
  }
  if (out.triangles.empty())
    return absl::InternalError("Poisson reconstruction produced no triangles");
  return out;
}

}  // namespace vantage::pcl_adapter
