#include "core/geometry/sampling.h"

#include <cmath>

namespace vantage::geometry {

std::vector<Eigen::Vector3d> SampleTriangles(
    const TriangleMesh& mesh, const std::vector<bool>& use_triangle,
    double density, double noise_sigma_m, std::mt19937_64& rng) {
  std::vector<Eigen::Vector3d> out;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> noise(
      0.0, noise_sigma_m > 0 ? noise_sigma_m : 1.0);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (!use_triangle.empty() && !use_triangle[t]) continue;
    const double area = mesh.Area(t);
    if (area <= 0) continue;
    std::poisson_distribution<int> count(area * density);
    const int n = count(rng);
    const auto& f = mesh.triangles[t];
    const Eigen::Vector3d& a = mesh.vertices[static_cast<size_t>(f[0])];
    const Eigen::Vector3d& b = mesh.vertices[static_cast<size_t>(f[1])];
    const Eigen::Vector3d& c = mesh.vertices[static_cast<size_t>(f[2])];
    for (int k = 0; k < n; ++k) {
      double r1 = u(rng), r2 = u(rng);
      if (r1 + r2 > 1) {
        r1 = 1 - r1;
        r2 = 1 - r2;
      }
      Eigen::Vector3d p = a + r1 * (b - a) + r2 * (c - a);
      if (noise_sigma_m > 0) p.z() += noise(rng);
      out.push_back(p);
    }
  }
  return out;
}

}  // namespace vantage::geometry
