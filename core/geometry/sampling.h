#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <vector>

#include "core/geometry/mesh.h"

namespace vantage::geometry {

// Uniform random points on the triangles of `mesh` selected by
// `use_triangle` (all if empty), `density` points per m^2 (Poisson count
// per triangle), with N(0, noise_sigma_m) added to z: an airborne-LiDAR-like
// sample of a model, for tests, benchmarks and synthetic scenes.
std::vector<Eigen::Vector3d> SampleTriangles(
    const TriangleMesh& mesh, const std::vector<bool>& use_triangle,
    double density, double noise_sigma_m, std::mt19937_64& rng);

}  // namespace vantage::geometry
