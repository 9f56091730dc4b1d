#include "core/reconstruct/target_mesh.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/io/cityjson_reader.h"
#include "core/io/obj_reader.h"
#include "core/io/off_reader.h"
#include "core/pcl_adapter/pcl_io.h"

namespace vantage::reconstruct {

namespace {

using geometry::TriangleMesh;

// Vertices with bitwise-equal coordinates are one vertex for connectivity:
// CityJSON shares vertices by index and its triangulation keeps the
// coordinates, and mesh files repeat exact coordinates across faces.
struct VecHash {
  size_t operator()(const Eigen::Vector4d& v) const {
    uint64_t h = 1469598103934665603ull;
    for (int k = 0; k < 4; ++k) {
      const double d = v[k] == 0 ? 0.0 : v[k];  // -0 == 0
      uint64_t bits;
      std::memcpy(&bits, &d, sizeof bits);
      h = (h ^ bits) * 1099511628211ull;
      h ^= h >> 29;
    }
    return static_cast<size_t>(h);
  }
};

int Find(std::vector<int>& parent, int i) {
  while (parent[static_cast<size_t>(i)] != i) {
    parent[static_cast<size_t>(i)] =
        parent[static_cast<size_t>(parent[static_cast<size_t>(i)])];
    i = parent[static_cast<size_t>(i)];
  }
  return i;
}

// Crossings of the ray o + t d (t > 1e-9) with triangle abc (Moller-
// Trumbore).
bool RayHits(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
             const Eigen::Vector3d& a, const Eigen::Vector3d& b,
             const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a;
  const Eigen::Vector3d p = d.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-18) return false;
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = o - a;
  const double u = s.dot(p) * inv;
  if (u < 0 || u > 1) return false;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = d.dot(q) * inv;
  if (v < 0 || u + v > 1) return false;
  return e2.dot(q) * inv > 1e-9;
}

struct OrientStats {
  int shells = 0;
  int flipped = 0;
  int open = 0;
};

// Orients every connected shell of `mesh` outward, in place.
//
// A shell whose every edge is shared by an even number of its triangles is
// closed: its signed volume (sum of a . (b x c) / 6 over its triangles,
// relative to one of its vertices for precision) is negative exactly when
// it is wound inward. CityJSON LoD2 shells are often closed only
// geometrically (T-junctions where a wall meets two roof faces), so for
// the others a ray-parity vote decides: from the centroids of a few of the
// shell's largest triangles a ray along +n and one along -n are cast
// against the shell; for a (geometrically) closed surface exactly one of
// them crosses it an odd number of times, the one into the interior. A
// shell where no sample shows that asymmetry is open and keeps its
// winding. Cost: O(n) plus 2 * kVotes rays of O(shell size) per shell.
// `building[t]` keeps the buildings apart: row houses share wall
// positions, but each is its own shell.
absl::Status OrientShells(TriangleMesh& mesh, const std::vector<int>& building,
                          OrientStats* stats, const CancelToken& cancel) {
  const size_t nt = mesh.triangles.size();
  std::vector<int> building_of_vertex(mesh.vertices.size(), 0);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k)
      building_of_vertex[static_cast<size_t>(mesh.triangles[t][k])] =
          building[t];
  std::unordered_map<Eigen::Vector4d, int, VecHash> ids;
  ids.reserve(mesh.vertices.size());
  std::vector<int> weld(mesh.vertices.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector4d key(mesh.vertices[i].x(), mesh.vertices[i].y(),
                              mesh.vertices[i].z(), building_of_vertex[i]);
    weld[i] = ids.emplace(key, static_cast<int>(ids.size())).first->second;
  }
  std::vector<int> parent(ids.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& t : mesh.triangles) {
    const int a = Find(parent, weld[static_cast<size_t>(t[0])]);
    for (int k = 1; k < 3; ++k) {
      const int b = Find(parent, weld[static_cast<size_t>(t[k])]);
      if (a != b) parent[static_cast<size_t>(b)] = a;
    }
  }
  // Triangles grouped by shell.
  std::unordered_map<int, int> shell_of_root;
  std::vector<std::vector<int>> shells;
  for (size_t t = 0; t < nt; ++t) {
    const int root =
        Find(parent, weld[static_cast<size_t>(mesh.triangles[t][0])]);
    auto [it, inserted] =
        shell_of_root.emplace(root, static_cast<int>(shells.size()));
    if (inserted) shells.emplace_back();
    shells[static_cast<size_t>(it->second)].push_back(static_cast<int>(t));
  }
  stats->shells += static_cast<int>(shells.size());
  std::unordered_map<uint64_t, int> edges;
  for (const auto& shell : shells) {
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    edges.clear();
    for (const int t : shell) {
      const auto& f = mesh.triangles[static_cast<size_t>(t)];
      for (int k = 0; k < 3; ++k) {
        const uint64_t a =
            static_cast<uint32_t>(weld[static_cast<size_t>(f[k])]);
        const uint64_t b =
            static_cast<uint32_t>(weld[static_cast<size_t>(f[(k + 1) % 3])]);
        if (a == b) continue;
        ++edges[std::min(a, b) << 32 | std::max(a, b)];
      }
    }
    bool closed = true;
    for (const auto& [e, n] : edges) closed &= n % 2 == 0;
    const auto v = [&](int t, int k) -> const Eigen::Vector3d& {
      return mesh.vertices[static_cast<size_t>(
          mesh.triangles[static_cast<size_t>(t)][k])];
    };
    bool flip = false;
    if (closed) {
      const Eigen::Vector3d ref = v(shell[0], 0);
      double vol = 0;
      for (const int t : shell)
        vol += (v(t, 0) - ref).dot((v(t, 1) - ref).cross(v(t, 2) - ref));
      flip = vol < 0;
    } else {
      constexpr size_t kVotes = 9;
      std::vector<int> big = shell;
      const size_t take = std::min(kVotes, big.size());
      std::partial_sort(big.begin(), big.begin() + static_cast<long>(take),
                        big.end(), [&](int a, int b) {
                          return mesh.Area(static_cast<size_t>(a)) >
                                 mesh.Area(static_cast<size_t>(b));
                        });
      int inward = 0, outward = 0;
      for (size_t s = 0; s < take; ++s) {
        const int t0 = big[s];
        const Eigen::Vector3d n = mesh.Normal(static_cast<size_t>(t0));
        if (n.isZero()) continue;
        const Eigen::Vector3d c = (v(t0, 0) + v(t0, 1) + v(t0, 2)) / 3.0;
        // A slight tilt keeps the rays off the edges of axis-aligned
        // faces, where a crossing would count twice.
        const Eigen::Vector3d tilt =
            1e-3 * Eigen::Vector3d(0.31, 0.57, 0.23 + 0.1 * s);
        int up = 0, down = 0;
        for (const int t : shell) {
          if (t == t0) continue;
          up += RayHits(c, n + tilt, v(t, 0), v(t, 1), v(t, 2));
          down += RayHits(c, -n + tilt, v(t, 0), v(t, 1), v(t, 2));
        }
        if (up % 2 == down % 2) continue;  // no evidence: open here
        (up % 2 == 1 ? inward : outward) += 1;
      }
      if (inward + outward == 0) {
        ++stats->open;
      } else {
        flip = inward > outward;
      }
    }
    if (flip) {
      ++stats->flipped;
      for (const int t : shell)
        std::swap(mesh.triangles[static_cast<size_t>(t)][1],
                  mesh.triangles[static_cast<size_t>(t)][2]);
    }
  }
  return absl::OkStatus();
}

// A triangle with a repeated vertex or (numerically) no area: its normal
// is undefined, so no sample or view can use it.
bool Degenerate(const TriangleMesh& m, size_t t) {
  const auto& f = m.triangles[t];
  if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) return true;
  const Eigen::Vector3d& a = m.vertices[static_cast<size_t>(f[0])];
  const Eigen::Vector3d e1 = m.vertices[static_cast<size_t>(f[1])] - a;
  const Eigen::Vector3d e2 = m.vertices[static_cast<size_t>(f[2])] - a;
  const double longest2 =
      std::max({e1.squaredNorm(), e2.squaredNorm(), (e2 - e1).squaredNorm()});
  // Twice the area below 1e-9 of the longest edge squared: a needle
  // flatter than a nanometre per metre, or a point.
  return !(e1.cross(e2).norm() > 1e-9 * longest2) || longest2 == 0;
}

// `n` 0: the reader stopped at the cap.
absl::Status TooMany(size_t n, size_t max) {
  return absl::InvalidArgumentError(StrCat(
      "the target mesh has ", n == 0 ? StrCat("more than ", max) : StrCat(n),
      " triangles; at most ", max, " are accepted (max_triangles)"));
}

}  // namespace

absl::StatusOr<TargetMesh> LoadTargetMesh(const std::string& path,
                                          const std::string& format,
                                          const TargetMeshOptions& options,
                                          const CancelToken& cancel) {
  TargetMesh out;
  // The mesh as read, with the building of each triangle and whether it
  // is a ground face (kept only with include_ground, after orientation:
  // dropping the floor first would open every shell).
  TriangleMesh raw;
  std::vector<int> building;
  std::vector<uint8_t> ground;
  if (format == "cityjson" || format == "cityjsonseq") {
    ASSIGN_OR_RETURN(io::CityModel model, io::ReadCityJsonFile(path));
    if (cancel.IsCancelled()) return absl::CancelledError("cancelled");
    size_t total = 0;
    for (const auto& b : model.buildings) total += b.mesh.triangles.size();
    if (total > options.max_triangles)
      return TooMany(total, options.max_triangles);
    raw.vertices.reserve(static_cast<size_t>(model.vertex_count));
    raw.triangles.reserve(total);
    for (auto& b : model.buildings) {
      if (b.mesh.triangles.empty()) continue;
      const int id = static_cast<int>(out.building_ids.size());
      out.building_ids.push_back(b.id);
      const int base = static_cast<int>(raw.vertices.size());
      raw.vertices.insert(raw.vertices.end(), b.mesh.vertices.begin(),
                          b.mesh.vertices.end());
      for (size_t t = 0; t < b.mesh.triangles.size(); ++t) {
        raw.triangles.push_back(b.mesh.triangles[t] +
                                Eigen::Vector3i::Constant(base));
        building.push_back(id);
        const int face =
            t < b.face_of_triangle.size() ? b.face_of_triangle[t] : -1;
        ground.push_back(face >= 0 &&
                         static_cast<size_t>(face) < b.faces.size() &&
                         b.faces[static_cast<size_t>(face)].type ==
                             io::SurfaceType::kGround);
      }
    }
    out.building_count = static_cast<int>(out.building_ids.size());
  } else if (format == "obj" || format == "off" || format == "ply") {
    if (format == "obj") {
      io::ObjOptions o;
      o.max_triangles = options.max_triangles;
      auto m = io::ReadObjFile(path, o);
      if (m.status().code() == absl::StatusCode::kResourceExhausted)
        return TooMany(0, options.max_triangles);
      if (!m.ok()) return m.status();
      raw = std::move(m->mesh);
    } else if (format == "off") {
      io::OffOptions o;
      o.max_triangles = options.max_triangles;
      auto m = io::ReadOffFile(path, o);
      if (m.status().code() == absl::StatusCode::kResourceExhausted)
        return TooMany(0, options.max_triangles);
      if (!m.ok()) return m.status();
      raw = *std::move(m);
    } else {
      ASSIGN_OR_RETURN(raw, pcl_adapter::ReadMeshFile(path));
    }
    if (raw.triangles.size() > options.max_triangles)
      return TooMany(raw.triangles.size(), options.max_triangles);
    out.building_ids.push_back("mesh");
    out.building_count = 1;
    building.assign(raw.triangles.size(), 0);
    ground.assign(raw.triangles.size(), 0);
  } else {
    return absl::InvalidArgumentError(
        StrCat("target mesh format '", format,
               "' is not one of cityjson, cityjsonseq, obj, ply, off"));
  }
  if (raw.triangles.empty())
    return absl::InvalidArgumentError("the target model has no triangles");
  if (cancel.IsCancelled()) return absl::CancelledError("cancelled");

  // The datum: the lowest vertex of the model as read (ground faces
  // included: they carry the building's foot).
  out.ground_z = std::numeric_limits<double>::infinity();
  for (const auto& t : raw.triangles)
    for (int k = 0; k < 3; ++k)
      out.ground_z =
          std::min(out.ground_z, raw.vertices[static_cast<size_t>(t[k])].z());

  OrientStats orient;
  RETURN_IF_ERROR(OrientShells(raw, building, &orient, cancel));
  out.flipped_shells = orient.flipped;

  // Keep non-degenerate triangles (and ground ones only when asked),
  // compacting the vertices.
  std::vector<int> remap(raw.vertices.size(), -1);
  int ground_dropped = 0;
  for (size_t t = 0; t < raw.triangles.size(); ++t) {
    if (ground[t] && !options.include_ground) {
      ++ground_dropped;
      continue;
    }
    if (Degenerate(raw, t)) {
      ++out.degenerate_dropped;
      continue;
    }
    Eigen::Vector3i f;
    for (int k = 0; k < 3; ++k) {
      int& r = remap[static_cast<size_t>(raw.triangles[t][k])];
      if (r < 0) {
        r = static_cast<int>(out.mesh.vertices.size());
        out.mesh.vertices.push_back(
            raw.vertices[static_cast<size_t>(raw.triangles[t][k])]);
      }
      f[k] = r;
    }
    out.mesh.triangles.push_back(f);
    out.building_of_triangle.push_back(building[t]);
  }
  if (out.mesh.triangles.empty()) {
    return absl::InvalidArgumentError(
        StrCat("the target model has no usable triangles (",
               out.degenerate_dropped, " degenerate, ", ground_dropped,
               " ground faces without include_ground)"));
  }
  if (orient.flipped > 0) {
    out.notes.push_back(StrCat(orient.flipped, " of ", orient.shells,
                               " shells were wound inward and are flipped"));
  }
  if (orient.open > 0) {
    out.notes.push_back(StrCat(orient.open, " of ", orient.shells,
                               " shells are open surfaces: their winding is "
                               "the file's"));
  }
  if (out.degenerate_dropped > 0) {
    out.notes.push_back(
        StrCat(out.degenerate_dropped, " degenerate triangles dropped"));
  }
  if (ground_dropped > 0) {
    out.notes.push_back(StrCat(ground_dropped,
                               " ground-surface triangles left out "
                               "(include_ground)"));
  }
  return out;
}

}  // namespace vantage::reconstruct
