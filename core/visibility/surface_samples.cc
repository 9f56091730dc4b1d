#include "core/visibility/surface_samples.h"

namespace vantage::visibility {

std::vector<SurfacePoint> SampleSurface(
    const geometry::TriangleMesh& mesh,
    const std::vector<geometry::Ring2>& region, double density,
    std::mt19937_64& rng) {
  std::vector<SurfacePoint> out;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& f = mesh.triangles[t];
    const Eigen::Vector3d& a = mesh.vertices[static_cast<size_t>(f[0])];
    const Eigen::Vector3d& b = mesh.vertices[static_cast<size_t>(f[1])];
    const Eigen::Vector3d& c = mesh.vertices[static_cast<size_t>(f[2])];
    if (!region.empty() &&
        !geometry::Contains(region, ((a + b + c) / 3).head<2>()))
      continue;
    const double area = mesh.Area(t);
    if (area <= 0) continue;
    // Expected count area * density: the integer part always, the
    // fraction with that probability (keeps tiny triangles unbiased).
    const double expect = area * density;
    int n = static_cast<int>(expect);
    if (u(rng) < expect - n) ++n;
    const Eigen::Vector3d normal = mesh.Normal(t);
    for (int k = 0; k < n; ++k) {
      double r1 = u(rng), r2 = u(rng);
      if (r1 + r2 > 1) {
        r1 = 1 - r1;
        r2 = 1 - r2;
      }
      out.push_back({a + r1 * (b - a) + r2 * (c - a), normal});
    }
  }
  return out;
}

}  // namespace vantage::visibility
