#include "tests/support/test_buildings.h"

#include <algorithm>
#include <cmath>

#include "core/geometry/triangulate.h"

namespace vantage::testing {

namespace {

int AddVertex(geometry::TriangleMesh* m, const Eigen::Vector3d& v) {
  m->vertices.push_back(v);
  return static_cast<int>(m->vertices.size()) - 1;
}

// A planar quad a-b-c-d (counter-clockwise seen from outside) split into
// nu x nv cells, two triangles each.
void AddQuad(geometry::TriangleMesh* m, const Eigen::Vector3d& a,
             const Eigen::Vector3d& b, const Eigen::Vector3d& d,
             double max_edge_m) {
  const Eigen::Vector3d u = b - a, v = d - a;
  const int nu =
      max_edge_m > 0
          ? std::max(1, static_cast<int>(std::ceil(u.norm() / max_edge_m)))
          : 1;
  const int nv =
      max_edge_m > 0
          ? std::max(1, static_cast<int>(std::ceil(v.norm() / max_edge_m)))
          : 1;
  const int base = static_cast<int>(m->vertices.size());
  for (int j = 0; j <= nv; ++j) {
    for (int i = 0; i <= nu; ++i) {
      AddVertex(m, a + u * (static_cast<double>(i) / nu) +
                       v * (static_cast<double>(j) / nv));
    }
  }
  const auto at = [&](int i, int j) { return base + j * (nu + 1) + i; };
  for (int j = 0; j < nv; ++j) {
    for (int i = 0; i < nu; ++i) {
      m->triangles.emplace_back(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      m->triangles.emplace_back(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  }
}

// Splits a triangle into 4^k by edge midpoints until its longest edge is
// at most max_edge_m.
void AddTriangle(geometry::TriangleMesh* m, const Eigen::Vector3d& a,
                 const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                 double max_edge_m) {
  const double longest =
      std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
  if (max_edge_m <= 0 || longest <= max_edge_m) {
    const int i = AddVertex(m, a), j = AddVertex(m, b), k = AddVertex(m, c);
    m->triangles.emplace_back(i, j, k);
    return;
  }
  const Eigen::Vector3d ab = 0.5 * (a + b), bc = 0.5 * (b + c),
                        ca = 0.5 * (c + a);
  AddTriangle(m, a, ab, ca, max_edge_m);
  AddTriangle(m, ab, b, bc, max_edge_m);
  AddTriangle(m, ca, bc, c, max_edge_m);
  AddTriangle(m, ab, bc, ca, max_edge_m);
}

// The cap (roof or floor) of a prism at height z, facing up or down.
void AddCap(geometry::TriangleMesh* m, const PlanRing& outer,
            const std::vector<PlanRing>& holes, double z, bool up,
            double max_edge_m) {
  geometry::Polygon3 poly;
  const auto lift = [z](const PlanRing& r) {
    std::vector<Eigen::Vector3d> out;
    for (const auto& p : r) out.emplace_back(p.x(), p.y(), z);
    return out;
  };
  poly.push_back(lift(outer));
  for (const auto& h : holes) poly.push_back(lift(h));
  std::vector<Eigen::Vector3d> all;
  for (const auto& r : poly) all.insert(all.end(), r.begin(), r.end());
  const auto tris = geometry::TriangulatePolygon(poly);
  if (!tris.ok()) return;
  for (const auto& t : *tris) {
    // The triangulation is oriented like the outer ring (counter-clockwise
    // from above: facing up).
    if (up) {
      AddTriangle(m, all[t[0]], all[t[1]], all[t[2]], max_edge_m);
    } else {
      AddTriangle(m, all[t[0]], all[t[2]], all[t[1]], max_edge_m);
    }
  }
}

// Walls along a ring: outward for a counter-clockwise ring (the right-hand
// side of each edge is outside).
void AddWalls(geometry::TriangleMesh* m, const PlanRing& ring, double z0,
              double z1, double max_edge_m) {
  for (size_t i = 0; i < ring.size(); ++i) {
    const Eigen::Vector2d& p = ring[i];
    const Eigen::Vector2d& q = ring[(i + 1) % ring.size()];
    AddQuad(m, {p.x(), p.y(), z0}, {q.x(), q.y(), z0}, {p.x(), p.y(), z1},
            max_edge_m);
  }
}

PlanRing Rect(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

}  // namespace

void AddPrism(geometry::TriangleMesh* mesh, const PlanRing& outer,
              const std::vector<PlanRing>& holes, double z0, double z1,
              double max_edge_m) {
  AddCap(mesh, outer, holes, z1, true, max_edge_m);
  AddCap(mesh, outer, holes, z0, false, max_edge_m);
  AddWalls(mesh, outer, z0, z1, max_edge_m);
  // A clockwise hole ring walked as given puts the courtyard on the
  // right-hand side: walls face into the courtyard.
  for (const auto& h : holes) AddWalls(mesh, h, z0, z1, max_edge_m);
}

geometry::TriangleMesh LShapedBuilding(double max_edge_m) {
  geometry::TriangleMesh m;
  const PlanRing l = {{0, 0}, {40, 0}, {40, 12}, {12, 12}, {12, 30}, {0, 30}};
  AddPrism(&m, l, {}, 0, 15, max_edge_m);
  return m;
}

geometry::TriangleMesh CourtyardBuilding(double max_edge_m) {
  geometry::TriangleMesh m;
  PlanRing hole = Rect(12, 12, 28, 28);
  std::reverse(hole.begin(), hole.end());  // clockwise
  AddPrism(&m, Rect(0, 0, 40, 40), {hole}, 0, 14, max_edge_m);
  return m;
}

geometry::TriangleMesh OverhangBuilding(double max_edge_m) {
  geometry::TriangleMesh m;
  AddPrism(&m, Rect(5, 5, 25, 25), {}, 0, 6, max_edge_m);
  AddPrism(&m, Rect(0, 0, 30, 30), {}, 6, 14, max_edge_m);
  return m;
}

geometry::TriangleMesh TowerAndHall(double max_edge_m) {
  geometry::TriangleMesh m;
  AddPrism(&m, Rect(0, 0, 12, 12), {}, 0, 60, max_edge_m);
  AddPrism(&m, Rect(22, -6, 72, 19), {}, 0, 8, max_edge_m);
  return m;
}

void AddGround(geometry::TriangleMesh* mesh, double cx, double cy,
               double half_size_m, double max_edge_m) {
  AddQuad(mesh, {cx - half_size_m, cy - half_size_m, 0},
          {cx + half_size_m, cy - half_size_m, 0},
          {cx - half_size_m, cy + half_size_m, 0}, max_edge_m);
}

}  // namespace vantage::testing
