#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace vantage::geometry {

// Indexed triangle mesh in a scene CRS, metres. Triangles are
// counter-clockwise seen from the side their normal points to.
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;

  Eigen::Vector3d Normal(size_t t) const {  // unit; zero for degenerate
    const auto& f = triangles[t];
    const Eigen::Vector3d n = (vertices[f[1]] - vertices[f[0]])
                                  .cross(vertices[f[2]] - vertices[f[0]]);
    const double len = n.norm();
    return len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
  }
  double Area(size_t t) const {
    const auto& f = triangles[t];
    return 0.5 * (vertices[f[1]] - vertices[f[0]])
                     .cross(vertices[f[2]] - vertices[f[0]])
                     .norm();
  }
};

}  // namespace vantage::geometry
