// End-to-end `repair` scenario benchmark: stage times and peak memory on the
// real Delft sample and on synthetic districts of N buildings (LoD2 roofs of
// the 3D BAG sample tiled on a 25 m grid, an AHN-like LiDAR sampled from
// them, every 4th roof with a planted +1 m error). One scenario per process,
// so peak RSS is that scenario's:
//   repair_bench --real | --buildings N [--depth D]
// Also: --detours, the ray-scan detour vs OMPL on the tall-building scene.

#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "core/geometry/sampling.h"
#include "core/io/cityjson_reader.h"
#include "core/io/las_reader.h"
#include "core/ompl_planner/ompl_planner.h"
#include "core/repair/repair_pipeline.h"
#include "core/routing/obstacle_avoidance.h"

using namespace vantage;

namespace {

double PeakRssMb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;
}

std::string Shared(const std::string& rel) {
  return std::string(VANTAGE_SHARED_DATA) + "/" + rel;
}

void Report(const char* name, size_t buildings, size_t points,
            const repair::RepairResult& r, double total) {
  std::printf(
      "%-10s buildings %5zu points %8zu | rois %4zu clusters %3zu viewpoints "
      "%5zu | route local %.0f m "
      "(%.2f s) ga %.0f m (%.2f s) | detoured legs %d | total %.1f s peak %.0f "
      "MB |",
      name, buildings, points, r.detection.rois.size(), r.clusters.size(),
      r.viewpoints.size(), r.local_search_length_m, r.local_search_time_s,
      r.ga_length_m, r.ga_time_s, r.avoidance.colliding_legs, total,
      PeakRssMb());
  for (const auto& [stage, s] : r.stage_seconds)
    std::printf(" %s %.2f", stage.c_str(), s);
  std::printf("\n");
}

int RunReal(int depth) {
  auto m = io::ReadCityJsonFile(Shared("ahn3-delft/delft_lod1.city.json"));
  auto c =
      io::ReadLasFile(Shared("ahn3-delft/ahn3_crop_84880_447480_100m.las"));
  if (!m.ok() || !c.ok()) return 1;
  repair::RepairParams p;
  p.surface.poisson_depth = depth;
  p.ga.time_budget_s = 30;
  NullProgressSink sink;
  const auto t0 = std::chrono::steady_clock::now();
  auto r = repair::RunRepair(*m, *c, "EPSG:7415", p, NeverCancelled(), sink);
  if (!r.ok()) {
    std::fprintf(stderr, "%s\n", std::string(r.status().message()).c_str());
    return 1;
  }
  Report("delft", m->buildings.size(), c->size(), *r,
         std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
             .count());
  for (const auto& row : r->table) {
    std::printf(
        "  cluster %d: %zu ROIs, relative height %.1f m, overlap %.0f %%, %d "
        "viewpoints (%d for inclined roofs), "
        "visibility %.1f %%\n",
        row.cluster, row.rois.size(), row.relative_height_m, 100 * row.overlap,
        row.viewpoints, row.kept_for_inclined_roofs, 100 * row.visibility_rate);
  }
  return 0;
}

int RunSynthetic(int n, int depth) {
  auto tmpl = io::ReadCityJsonFile(Shared("lod2/multi_lod_3dbag.city.json"));
  if (!tmpl.ok()) return 1;
  io::CityModel model;
  const int side = static_cast<int>(std::ceil(std::sqrt(n)));
  std::mt19937_64 rng(42);
  geometry::PointCloud cloud;
  for (int i = 0; i < n; ++i) {
    io::CityBuilding b =
        tmpl->buildings[static_cast<size_t>(i) % tmpl->buildings.size()];
    const Eigen::Vector3d shift =
        Eigen::Vector3d((i % side) * 25.0, (i / side) * 25.0, 0) -
        Eigen::Vector3d(b.bbox.min.x(), b.bbox.min.y(), 0);
    b.id += "-" + std::to_string(i);
    for (auto& f : b.faces) {
      for (auto& ring : f.polygon) {
        for (auto& p : ring) p += shift;
      }
    }
    for (auto& v : b.mesh.vertices) v += shift;
    b.bbox.min += shift;
    b.bbox.max += shift;
    std::vector<bool> roof(b.mesh.triangles.size());
    for (size_t t = 0; t < roof.size(); ++t)
      roof[t] = b.faces[static_cast<size_t>(b.face_of_triangle[t])].type ==
                io::SurfaceType::kRoof;
    const Eigen::Vector2d c = 0.5 * (b.bbox.min + b.bbox.max).head<2>();
    for (auto p : geometry::SampleTriangles(b.mesh, roof, 12.0, 0.03, rng)) {
      if (i % 4 == 0 && (p.head<2>() - c).norm() < 2.0)
        p.z() += 1.0;  // planted error
      cloud.Add(p, 6);
    }
    model.bbox.Extend(b.bbox.min);
    model.bbox.Extend(b.bbox.max);
    model.buildings.push_back(std::move(b));
  }
  std::uniform_real_distribution<double> ux(model.bbox.min.x() - 10,
                                            model.bbox.max.x() + 10);
  std::uniform_real_distribution<double> uy(model.bbox.min.y() - 10,
                                            model.bbox.max.y() + 10);
  const double area = (model.bbox.max.x() - model.bbox.min.x() + 20) *
                      (model.bbox.max.y() - model.bbox.min.y() + 20);
  for (int k = 0; k < static_cast<int>(area); ++k)
    cloud.Add({ux(rng), uy(rng), model.bbox.min.z()}, 2);
  repair::RepairParams p;
  p.surface.poisson_depth = depth;
  p.ga.time_budget_s = 30;
  NullProgressSink sink;
  const auto t0 = std::chrono::steady_clock::now();
  auto r =
      repair::RunRepair(model, cloud, "EPSG:28992", p, NeverCancelled(), sink);
  if (!r.ok()) {
    std::fprintf(stderr, "%s\n", std::string(r.status().message()).c_str());
    return 1;
  }
  Report("synthetic", model.buildings.size(), cloud.size(), *r,
         std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
             .count());
  return 0;
}

int RunDetours() {
  geometry::TriangleMesh mesh;
  const auto add_box = [&](Eigen::Vector3d lo, Eigen::Vector3d hi) {
    const int base = static_cast<int>(mesh.vertices.size());
    for (int k = 0; k < 8; ++k)
      mesh.vertices.emplace_back(k & 1 ? hi.x() : lo.x(),
                                 k & 2 ? hi.y() : lo.y(),
                                 k & 4 ? hi.z() : lo.z());
    const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6},
                          {0, 1, 4}, {1, 5, 4}, {2, 6, 3}, {3, 6, 7},
                          {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
    for (const auto& t : f)
      mesh.triangles.emplace_back(base + t[0], base + t[1], base + t[2]);
  };
  add_box({-5, -5, 0}, {25, 25, 65});
  add_box({-200, -200, -1}, {200, 200, 0});
  auto rc = visibility::RayCaster::Create(mesh);
  const Eigen::Vector3d a(-50, 10, 30), b(70, 10, 30);
  const double optimum = 2 * std::hypot(45.0, 15.0) + 30.0;
  const auto t0 = std::chrono::steady_clock::now();
  auto d = routing::FindDetour(**rc, a, b, routing::DetourParams(),
                               NeverCancelled());
  const double td =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  std::printf(
      "detour scene (60 m tower, 5 m inflation): analytic optimum %.1f m\n",
      optimum);
  std::printf("  ray scan: %.1f m (%.1f %% over optimum) in %.4f s\n",
              d->length_m, 100 * (d->length_m / optimum - 1), td);
  for (const double budget : {0.5, 2.0, 10.0}) {
    ompl_planner::OmplParams p;
    p.time_budget_s = budget;
    auto o = ompl_planner::PlanClearPath(**rc, a, b, p, NeverCancelled());
    std::printf(
        "  OMPL RRT* %4.1f s budget: %s %.1f m (%.1f %% over optimum)\n",
        budget,
        o->outcome == ompl_planner::PlanOutcome::kExact ? "exact"
                                                        : "no exact path",
        o->length_m, 100 * (o->length_m / optimum - 1));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int depth = 8;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--depth" && i + 1 < argc)
      depth = std::atoi(argv[++i]);
  }
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--real") return RunReal(depth);
    if (a == "--buildings" && i + 1 < argc)
      return RunSynthetic(std::atoi(argv[i + 1]), depth);
    if (a == "--detours") return RunDetours();
  }
  std::fprintf(
      stderr,
      "usage: repair_bench --real | --buildings N | --detours [--depth D]\n");
  return 2;
}
