#include "core/report/footprints.h"

#include <cmath>
#include <cstdint>
#include <map>
#include <utility>

namespace vantage::report {

namespace {

using Vec2 = Eigen::Vector2d;

geometry::Ring2 Project(const std::vector<Eigen::Vector3d>& ring) {
  geometry::Ring2 out;
  out.reserve(ring.size());
  for (const auto& p : ring) out.emplace_back(p.x(), p.y());
  return out;
}

// A vertex position rounded to the millimetre, for matching edges.
using Key = std::pair<int64_t, int64_t>;
Key KeyOf(const Vec2& p) {
  return {static_cast<int64_t>(std::llround(p.x() * 1000)),
          static_cast<int64_t>(std::llround(p.y() * 1000))};
}

// Counts undirected plan edges; the ones seen once are a boundary (an edge
// two faces or triangles share is inside the footprint).
class EdgeCounter {
 public:
  void Add(const Vec2& a, const Vec2& b) {
    const Key ka = KeyOf(a), kb = KeyOf(b);
    if (ka == kb) return;
    auto key = ka < kb ? std::make_pair(ka, kb) : std::make_pair(kb, ka);
    auto [it, inserted] = edges_.try_emplace(key, 0, std::make_pair(a, b));
    ++it->second.first;
  }
  void AddRing(const geometry::Ring2& ring) {
    for (size_t i = 0; i < ring.size(); ++i)
      Add(ring[i], ring[(i + 1) % ring.size()]);
  }
  void Boundary(std::vector<std::vector<Vec2>>* out) const {
    for (const auto& [key, count_and_edge] : edges_) {
      if (count_and_edge.first != 1) continue;
      out->push_back(
          {count_and_edge.second.first, count_and_edge.second.second});
    }
  }

 private:
  std::map<std::pair<Key, Key>, std::pair<int, std::pair<Vec2, Vec2>>> edges_;
};

// Adds a face's projection: its outer ring to the fill, every ring's edges
// to the counter. Holes are left out of the fill (the union fill has none;
// a courtyard is rare in a footprint), the outline still shows them.
void AddFace(const geometry::Polygon3& polygon, PlanFootprints* out,
             EdgeCounter* edges) {
  for (size_t i = 0; i < polygon.size(); ++i) {
    geometry::Ring2 ring = Project(polygon[i]);
    if (ring.size() < 3) continue;
    edges->AddRing(ring);
    if (i == 0) out->fill.push_back(std::move(ring));
  }
}

}  // namespace

PlanFootprints CityModelFootprints(const io::CityModel& model) {
  PlanFootprints out;
  for (const io::CityBuilding& b : model.buildings) {
    // Per building: a ground surface stored as several polygons (or as
    // triangles) outlines as one footprint.
    EdgeCounter edges;
    bool any_ground = false;
    for (const io::CityFace& f : b.faces) {
      if (f.type != io::SurfaceType::kGround) continue;
      AddFace(f.polygon, &out, &edges);
      any_ground = true;
    }
    if (!any_ground) {
      for (const io::CityFace& f : b.faces) {
        if (f.type == io::SurfaceType::kRoof) AddFace(f.polygon, &out, &edges);
      }
    }
    edges.Boundary(&out.outline);
  }
  return out;
}

PlanFootprints MeshFootprints(const geometry::TriangleMesh& mesh) {
  PlanFootprints out;
  EdgeCounter edges;
  const auto n = static_cast<int>(mesh.vertices.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& f = mesh.triangles[t];
    if ((f.array() < 0).any() || (f.array() >= n).any()) continue;
    if (mesh.Normal(t).z() <= 0.05) continue;
    geometry::Ring2 tri;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& v = mesh.vertices[static_cast<size_t>(f[k])];
      tri.emplace_back(v.x(), v.y());
    }
    edges.AddRing(tri);
    out.fill.push_back(std::move(tri));
  }
  edges.Boundary(&out.outline);
  return out;
}

geometry::Ring2 ExtentRing(const Eigen::Vector2d& min,
                           const Eigen::Vector2d& max) {
  if (!(min.array() <= max.array()).all()) return {};
  return {min, {max.x(), min.y()}, max, {min.x(), max.y()}};
}

}  // namespace vantage::report
