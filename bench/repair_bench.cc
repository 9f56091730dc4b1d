// End-to-end `repair` scenario benchmark: stage times and peak memory on the
// real Delft sample and on synthetic districts of N buildings (LoD2 roofs of
// the 3D BAG sample tiled on a 25 m grid, an AHN-like LiDAR sampled from
// them, every 4th roof with a planted +1 m error), or of a given area at
// 15 points/m^2 (1,000 buildings per km^2). One scenario per process, so
// peak RSS is that scenario's (and the Poisson child's, reported apart):
//   repair_bench --real [FILE.las] | --buildings N | --district-km2 A
//                [--surface dsm|poisson] [--depth D] [--dsm-cell M]
// Every scenario also reports the scene surface (triangles of the scene and
// dilated meshes) and the flight's minimum clearance to the non-ground
// LiDAR returns, measured on the raw points (a bucket grid and exact
// point-segment distances), not through the meshes.
// Also: --detours, the ray-scan detour vs OMPL on the tall-building scene.

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <thread>

#include "core/geometry/grid_index.h"
#include "core/geometry/sampling.h"
#include "core/io/cityjson_reader.h"
#include "core/io/las_reader.h"
#include "core/ompl_planner/ompl_planner.h"
#include "core/pcl_adapter/pcl_adapter.h"
#include "core/repair/repair_pipeline.h"
#include "core/repair/scene_surface.h"
#include "core/routing/obstacle_avoidance.h"
#include "core/viewpoints/inclined_roofs.h"

using namespace vantage;

namespace {

double PeakRssMb(int who = RUSAGE_SELF) {
  rusage ru{};
  getrusage(who, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;
}

// CPU seconds of this process and its reaped children (the Poisson
// child): the machine is shared, so wall times vary with its load.
double CpuSeconds() {
  double s = 0;
  for (const int who : {RUSAGE_SELF, RUSAGE_CHILDREN}) {
    rusage ru{};
    getrusage(who, &ru);
    s += static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  }
  return s;
}

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
      .count();
}

// Remembers the last message of the surface stage (its triangle counts).
class SurfaceSink final : public ProgressSink {
 public:
  void Report(std::string_view stage, double fraction,
              std::string_view message) override {
    if (stage == "surface" && fraction >= 1.0) surface = message;
    this->stage = std::string(stage) + " " + std::string(message);
  }
  std::string surface, stage;
};

// Distance from p to the segment a-b, metres.
double SegmentDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                       const Eigen::Vector3d& b) {
  const Eigen::Vector3d d = b - a;
  const double len2 = d.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0;
  return (a + t * d - p).norm();
}

// The flight's minimum distance to the LiDAR returns that are neither
// ground (2) nor noise (7, 18), capped at `cap` metres (nothing closer).
// Independent of the meshes: every return within `cap` of a leg's plan
// projection is tested exactly.
struct Clearance {
  double min_m = 0;
  int legs = 0, legs_below = 0;  // legs closer than the safety distance
};
Clearance FlightClearance(const mission::Mission& m,
                          const geometry::PointCloud& cloud, double safety_m,
                          double cap) {
  constexpr double kBucket = 4.0;
  std::vector<Eigen::Vector3d> obstacles;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const uint8_t c = cloud.classification[i];
    if (c != 2 && c != 7 && c != 18) obstacles.push_back(cloud.points[i]);
  }
  const geometry::GridIndex2 index(obstacles, kBucket);
  Clearance out;
  out.min_m = cap;
  std::vector<Eigen::Vector3d> path;
  for (const auto& w : m.waypoints) path.push_back(w.position);
  if (m.closed && path.size() > 1) path.push_back(path.front());
  for (size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector3d &a = path[i - 1], &b = path[i];
    double leg = cap;
    // Walk the leg in bucket-sized steps; query the box around each step.
    const double len = (b - a).head<2>().norm();
    const int steps = std::max(1, static_cast<int>(std::ceil(len / kBucket)));
    std::vector<uint32_t> seen;
    for (int k = 0; k <= steps; ++k) {
      const Eigen::Vector2d c =
          (a + (b - a) * (static_cast<double>(k) / steps)).head<2>();
      const Eigen::Vector2d r(cap + kBucket, cap + kBucket);
      index.ForEachNear(c - r, c + r, [&](uint32_t j) { seen.push_back(j); });
    }
    std::sort(seen.begin(), seen.end());
    seen.erase(std::unique(seen.begin(), seen.end()), seen.end());
    for (const uint32_t j : seen)
      leg = std::min(leg, SegmentDistance(obstacles[j], a, b));
    ++out.legs;
    out.legs_below += leg < safety_m;
    out.min_m = std::min(out.min_m, leg);
  }
  return out;
}

std::string Shared(const std::string& rel) {
  return std::string(VANTAGE_SHARED_DATA) + "/" + rel;
}

void Report(const char* name, size_t buildings, size_t points,
            const repair::RepairResult& r, double total,
            const repair::RepairParams& p, const std::string& surface,
            const geometry::PointCloud& cloud) {
  Clearance c;
  c.min_m = std::numeric_limits<double>::infinity();
  for (const auto& m : r.fleet.missions) {
    const Clearance one = FlightClearance(m, cloud, p.safety_distance_m, 50.0);
    c.legs += one.legs;
    c.legs_below += one.legs_below;
    c.min_m = std::min(c.min_m, one.min_m);
  }
  std::printf(
      "%-10s surface %s: %s | flight clearance to non-ground returns: "
      "min %.2f m, %d of %d legs under the %.1f m safety distance\n",
      name,
      p.surface.method == repair::SurfaceParams::Method::kDsm ? "dsm"
                                                              : "poisson",
      surface.c_str(), c.min_m, c.legs_below, c.legs, p.safety_distance_m);
  std::printf(
      "%-10s buildings %5zu points %8zu | rois %4zu clusters %3zu viewpoints "
      "%5zu | %zu drone(s) flight %.0f m makespan %.0f s (solver %.2f s, "
      "%lld legs queried, %lld detoured) | detoured legs %d | total %.1f s "
      "(cpu %.1f s) peak %.0f MB (Poisson child %.0f MB) |",
      name, buildings, points, r.detection.rois.size(), r.clusters.size(),
      r.viewpoints.size(), r.fleet.missions.size(), r.flight_length_m,
      r.fleet.makespan_s, r.fleet.plan.solve_time_s,
      static_cast<long long>(r.fleet.obstacle_stats.legs_queried),
      static_cast<long long>(r.fleet.obstacle_stats.detours),
      r.fleet.colliding_legs, total, CpuSeconds(), PeakRssMb(),
      PeakRssMb(RUSAGE_CHILDREN));
  for (const auto& [stage, s] : r.stage_seconds)
    std::printf(" %s %.2f", stage.c_str(), s);
  std::printf("\n");
}

// --cancel-after S: cancel the job S seconds in and report how long it
// took to stop (and in which stage it was).
double g_cancel_after_s = 0;

int Run(const char* name, const io::CityModel& model,
        const geometry::PointCloud& cloud, const std::string& crs,
        repair::RepairParams p, bool table) {
  p.ga.time_budget_s = 30;
  SurfaceSink sink;
  CancelToken cancel;
  std::chrono::steady_clock::time_point cancelled_at;
  std::thread canceller;
  if (g_cancel_after_s > 0) {
    canceller = std::thread([&] {
      std::this_thread::sleep_for(
          std::chrono::duration<double>(g_cancel_after_s));
      cancelled_at = std::chrono::steady_clock::now();
      cancel.Cancel();
    });
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto r = repair::RunRepair(model, cloud, crs, p, cancel, sink);
  const double total = Since(t0);
  if (canceller.joinable()) {
    canceller.join();
    std::printf(
        "%-10s cancelled %.2f s in (stage %s): returned %s %.3f s "
        "after the cancel\n",
        name, g_cancel_after_s, sink.stage.c_str(),
        r.ok()
            ? "OK (finished first)"
            : std::string(absl::StatusCodeToString(r.status().code())).c_str(),
        Since(cancelled_at));
    return 0;
  }
  if (!r.ok()) {
    std::fprintf(stderr, "%s\n", std::string(r.status().message()).c_str());
    return 1;
  }
  Report(name, model.buildings.size(), cloud.size(), *r, total, p, sink.surface,
         cloud);
  if (!table) return 0;
  {
    // The paper's GA (scikit-opt variant, used by the job) against the
    // OX1 + elitist variant vantage had before, on the same stops.
    std::vector<Eigen::Vector3d> stops;
    for (const auto& v : r->viewpoints) stops.push_back(v.position);
    const routing::EuclideanCost cost(stops);
    routing::TspOptions topt;
    topt.seed = p.routing.seed;
    NullProgressSink quiet;
    std::printf("%-10s GA (closed tour) on the same %zu stops:", name,
                stops.size());
    for (const auto variant : {routing::GaOptions::Variant::kScikitOpt,
                               routing::GaOptions::Variant::kOx1Elitist}) {
      routing::GaOptions ga = p.ga;
      ga.seed = p.routing.seed;
      ga.variant = variant;
      ga.mutation_rate =
          variant == routing::GaOptions::Variant::kScikitOpt ? 0.001 : 0.3;
      auto route = routing::SolveTspGa(cost, ga, NeverCancelled(), quiet);
      if (route.ok())
        std::printf(" %s %.0f m (%.2f s)",
                    variant == routing::GaOptions::Variant::kScikitOpt
                        ? "scikit-opt"
                        : "ox1-elitist",
                    route->length, route->solve_time_s);
    }
    std::printf("\n");
  }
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

int RunReal(const std::string& las, const repair::RepairParams& p) {
  auto m = io::ReadCityJsonFile(Shared("ahn3-delft/delft_lod1.city.json"));
  const auto t0 = std::chrono::steady_clock::now();
  auto c = io::ReadLasFile(Shared("ahn3-delft/" + las));
  if (!m.ok() || !c.ok()) return 1;
  std::printf("delft      read %s: %zu points in %.2f s\n", las.c_str(),
              c->size(), Since(t0));
  return Run("delft", *m, *c, "EPSG:7415", p, true);
}

// `n` buildings of the 3D BAG sample on a grid of `spacing` metres; roofs
// sampled at `density` points/m^2 and ground (outside the footprints' boxes)
// at `ground_density`; every 4th roof with a planted +1 m error.
int RunSynthetic(const char* name, int n, double spacing, double density,
                 double ground_density, const repair::RepairParams& p) {
  auto tmpl = io::ReadCityJsonFile(Shared("lod2/multi_lod_3dbag.city.json"));
  if (!tmpl.ok()) return 1;
  const auto t0 = std::chrono::steady_clock::now();
  io::CityModel model;
  const int side = static_cast<int>(std::ceil(std::sqrt(n)));
  std::mt19937_64 rng(42);
  geometry::PointCloud cloud;
  std::vector<Eigen::Vector2d> lo, hi;  // footprint boxes
  for (int i = 0; i < n; ++i) {
    io::CityBuilding b =
        tmpl->buildings[static_cast<size_t>(i) % tmpl->buildings.size()];
    const Eigen::Vector3d shift =
        Eigen::Vector3d((i % side) * spacing, (i / side) * spacing, 0) -
        Eigen::Vector3d(b.bbox.min.x(), b.bbox.min.y(), 0);
    b.id += "-" + std::to_string(i);
    for (auto& f : b.faces) {
      for (auto& ring : f.polygon) {
        for (auto& q : ring) q += shift;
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
    for (auto q : geometry::SampleTriangles(b.mesh, roof, density, 0.03, rng)) {
      if (i % 4 == 0 && (q.head<2>() - c).norm() < 2.0)
        q.z() += 1.0;  // planted error
      cloud.Add(q, 6);
    }
    lo.push_back(b.bbox.min.head<2>());
    hi.push_back(b.bbox.max.head<2>());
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
  const geometry::GridIndex2 boxes(
      [&] {
        std::vector<Eigen::Vector3d> c;
        for (size_t k = 0; k < lo.size(); ++k)
          c.emplace_back(0.5 * (lo[k].x() + hi[k].x()),
                         0.5 * (lo[k].y() + hi[k].y()), 0);
        return c;
      }(),
      spacing);
  for (long k = 0; k < static_cast<long>(area * ground_density); ++k) {
    const Eigen::Vector3d q(ux(rng), uy(rng), model.bbox.min.z());
    bool inside = false;
    boxes.ForEachNear(q.head<2>() - Eigen::Vector2d(spacing, spacing),
                      q.head<2>() + Eigen::Vector2d(spacing, spacing),
                      [&](uint32_t b) {
                        inside |= (q.head<2>().array() > lo[b].array()).all() &&
                                  (q.head<2>().array() < hi[b].array()).all();
                      });
    if (!inside) cloud.Add(q, 2);
  }
  std::printf("%-10s generated %zu points over %.2f km^2 in %.1f s\n", name,
              cloud.size(), area / 1e6, Since(t0));
  return Run(name, model, cloud, "EPSG:28992", p, false);
}

// The scene of tests/core/repair (paper 000 sec. 2.5): two erroneous low
// roofs with a 60 m tower between them, so legs must pass it; roofs
// 12 pts/m^2, walls 3, ground 2; 4 x 4 m patches of the low roofs raised.
int RunTower(const repair::RepairParams& p) {
  struct B {
    Eigen::Vector3d lo, hi;
  };
  const std::vector<B> boxes = {{{-60, 0, 0}, {-50, 10, 5}},
                                {{70, 0, 0}, {80, 10, 5}},
                                {{0, -10, 0}, {20, 20, 60}}};
  std::string v, o;
  for (size_t i = 0; i < boxes.size(); ++i) {
    for (int k = 0; k < 8; ++k) {
      const auto& b = boxes[i];
      const bool hx = k == 1 || k == 2 || k == 5 || k == 6;
      const bool hy = k == 2 || k == 3 || k == 6 || k == 7;
      v += (i || k ? "," : "") + std::string("[") +
           std::to_string(hx ? b.hi.x() : b.lo.x()) + "," +
           std::to_string(hy ? b.hi.y() : b.lo.y()) + "," +
           std::to_string(k >= 4 ? b.hi.z() : b.lo.z()) + "]";
    }
    const int s = static_cast<int>(8 * i);
    const auto face = [&](int a, int b, int c, int d) {
      return "[[" + std::to_string(s + a) + "," + std::to_string(s + b) + "," +
             std::to_string(s + c) + "," + std::to_string(s + d) + "]]";
    };
    o += (i ? "," : "") + std::string("\"b") + std::to_string(i) +
         "\":{\"type\":\"Building\",\"geometry\":[{\"type\":\"Solid\",\"lod\":"
         "\"2.2\",\"boundaries\":[[" +
         face(0, 3, 2, 1) + "," + face(4, 5, 6, 7) + "," + face(0, 1, 5, 4) +
         "," + face(1, 2, 6, 5) + "," + face(2, 3, 7, 6) + "," +
         face(3, 0, 4, 7) +
         "]],\"semantics\":{\"surfaces\":[{\"type\":\"GroundSurface\"},{"
         "\"type\":\"RoofSurface\"},{\"type\":\"WallSurface\"}],\"values\":[["
         "0,1,2,2,2,2]]}}]}";
  }
  std::istringstream in(
      "{\"type\":\"CityJSON\",\"version\":\"2.0\","
      "\"vertices\":[" +
      v + "],\"CityObjects\":{" + o + "}}");
  auto model = io::ReadCityJson(in);
  if (!model.ok()) return 1;
  std::mt19937_64 rng(5);
  geometry::PointCloud cloud;
  for (const auto& b : model->buildings) {
    std::vector<bool> roof(b.mesh.triangles.size()),
        wall(b.mesh.triangles.size());
    for (size_t t = 0; t < roof.size(); ++t) {
      const auto type =
          b.faces[static_cast<size_t>(b.face_of_triangle[t])].type;
      roof[t] = type == io::SurfaceType::kRoof;
      wall[t] = type == io::SurfaceType::kWall;
    }
    const Eigen::Vector2d c = 0.5 * (b.bbox.min + b.bbox.max).head<2>();
    for (auto q : geometry::SampleTriangles(b.mesh, roof, 12.0, 0.03, rng)) {
      if (b.bbox.max.z() < 10 && (q.head<2>() - c).cwiseAbs().maxCoeff() < 2)
        q.z() += 1.5;
      cloud.Add(q, 6);
    }
    for (const auto& q :
         geometry::SampleTriangles(b.mesh, wall, 3.0, 0.03, rng))
      cloud.Add(q, 6);
  }
  std::uniform_real_distribution<double> ux(-100, 120), uy(-40, 50);
  for (int k = 0; k < 2 * 220 * 90; ++k) {
    const Eigen::Vector3d q(ux(rng), uy(rng), 0);
    bool inside = false;
    for (const auto& b : boxes)
      inside |= q.x() > b.lo.x() && q.x() < b.hi.x() && q.y() > b.lo.y() &&
                q.y() < b.hi.y();
    if (!inside) cloud.Add(q, 2);
  }
  return Run("tower", *model, cloud, "LOCAL", p, false);
}

// Inclined-roof cells (paper 000 sec. 2.2) of the Delft crop from PCL's
// kNN normals over every return (before) and from the raster kNN normals
// of the scene surface (now), on the building and unclassified returns.
int RunNormals(const std::string& las, const repair::SurfaceParams& sp) {
  auto c = io::ReadLasFile(Shared("ahn3-delft/" + las));
  if (!c.ok()) return 1;
  auto t0 = std::chrono::steady_clock::now();
  auto pcl = pcl_adapter::EstimateNormals(c->points, 12);
  const double t_pcl = Since(t0);
  NullProgressSink sink;
  auto surface = repair::BuildSceneSurface(*c, sp, 5.0, NeverCancelled(), sink);
  if (!pcl.ok() || !surface.ok()) return 1;
  std::vector<Eigen::Vector3d> pts, ours, theirs;
  std::vector<double> angles;
  t0 = std::chrono::steady_clock::now();
  for (size_t i = 0; i < c->size(); ++i) {
    const uint8_t cls = c->classification[i];
    if (cls != 1 && cls != 6) continue;
    pts.push_back(c->points[i]);
    ours.push_back(surface->normals.At(i));
  }
  const double t_ours = Since(t0);
  for (size_t i = 0, k = 0; i < c->size(); ++i) {
    const uint8_t cls = c->classification[i];
    if (cls != 1 && cls != 6) continue;
    theirs.push_back((*pcl)[i]);
    angles.push_back(
        std::acos(std::clamp(ours[k++].dot(theirs.back()), -1.0, 1.0)) * 180 /
        M_PI);
  }
  std::sort(angles.begin(), angles.end());
  const auto below = [&](double deg) {
    return 100.0 *
           static_cast<double>(
               std::lower_bound(angles.begin(), angles.end(), deg) -
               angles.begin()) /
           static_cast<double>(angles.size());
  };
  viewpoints::InclinedRoofParams ip;
  const auto a = viewpoints::OrientCells(pts, ours, {}, {}, ip);
  const auto b = viewpoints::OrientCells(pts, theirs, {}, {}, ip);
  // Cells by plan index (OrientCells drops cells of too few up-facing
  // points, so the two lists need not align).
  std::map<std::pair<long, long>, const viewpoints::OrientedCell*> by_key;
  const auto key = [&](const viewpoints::OrientedCell& cell) {
    return std::make_pair(
        std::lround(std::floor(cell.center.x() / ip.cell_size_m)),
        std::lround(std::floor(cell.center.y() / ip.cell_size_m)));
  };
  for (const auto& cell : b) by_key[key(cell)] = &cell;
  int common = 0, same = 0, steep_a = 0, steep_b = 0, steep_both = 0;
  for (const auto& cell : b)
    steep_b += cell.inclination_rad > ip.min_inclination_rad;
  for (const auto& cell : a) {
    const bool sa = cell.inclination_rad > ip.min_inclination_rad;
    steep_a += sa;
    const auto it = by_key.find(key(cell));
    if (it == by_key.end()) continue;
    ++common;
    same += cell.elevation_bin == it->second->elevation_bin &&
            cell.azimuth_bin == it->second->azimuth_bin;
    steep_both += sa && it->second->inclination_rad > ip.min_inclination_rad;
  }
  std::printf(
      "normals %s: %zu building/unclassified points; PCL kNN over all %zu "
      "returns %.2f s, raster kNN over the subset %.2f s; angle to PCL: "
      "median %.2f deg, %.1f %% < 1 deg, %.1f %% < 5 deg\n",
      las.c_str(), pts.size(), c->size(), t_pcl, t_ours,
      angles[angles.size() / 2], below(1), below(5));
  std::printf(
      "  1 x 1 m cells: %zu (PCL %zu, %d in both), same hemisphere bin %.1f "
      "%%; steep (> 60 deg) cells: raster %d, PCL %d, both %d\n",
      a.size(), b.size(), common, 100.0 * same / std::max(common, 1), steep_a,
      steep_b, steep_both);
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
  repair::RepairParams p;
  for (int i = 1; i + 1 < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--depth") p.surface.poisson_depth = std::atoi(argv[i + 1]);
    if (a == "--dsm-cell") p.surface.dsm_cell_m = std::atof(argv[i + 1]);
    if (a == "--cancel-after") g_cancel_after_s = std::atof(argv[i + 1]);
    // Fidelity variants for before/after comparisons (docs/repair.md).
    if (a == "--min-gain-rate")
      p.densify.min_gain_rate = std::atof(argv[i + 1]);
    if (a == "--opening-radius")
      p.detection.opening_radius_m = std::atof(argv[i + 1]);
    if (a == "--inclined-classes" && std::string(argv[i + 1]) == "all") {
      p.inclined.point_classes.clear();
      for (int c = 0; c < 256; ++c)
        p.inclined.point_classes.push_back(static_cast<uint8_t>(c));
    }
    if (a == "--surface")
      p.surface.method = std::string(argv[i + 1]) == "poisson"
                             ? repair::SurfaceParams::Method::kPoisson
                             : repair::SurfaceParams::Method::kDsm;
  }
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc && argv[i + 1][0] != '-';
    if (a == "--real")
      return RunReal(
          has_value ? argv[i + 1] : "ahn3_crop_84880_447480_100m.las", p);
    // The existing scenarios: 25 m grid, roofs 12 pts/m^2, ground 1/m^2.
    if (a == "--buildings" && has_value)
      return RunSynthetic("synthetic", std::atoi(argv[i + 1]), 25.0, 12.0, 1.0,
                          p);
    // A district of the given area at 15 pts/m^2 (roofs and ground alike),
    // 1,000 buildings per km^2.
    if (a == "--district-km2" && has_value) {
      const double km2 = std::atof(argv[i + 1]);
      const int n = std::max(1, static_cast<int>(std::lround(1000 * km2)));
      return RunSynthetic("district", n, 1000.0 / std::sqrt(1000.0), 15.0, 15.0,
                          p);
    }
    if (a == "--detours") return RunDetours();
    if (a == "--tower") return RunTower(p);
    if (a == "--normals")
      return RunNormals(
          has_value ? argv[i + 1] : "ahn3_crop_84880_447480_100m.las",
          p.surface);
  }
  std::fprintf(stderr,
               "usage: repair_bench --real [FILE.las] | --buildings N | "
               "--district-km2 A | --tower | --normals [FILE.las] | --detours "
               "[--surface dsm|poisson] [--depth D] [--dsm-cell M] "
               "[--cancel-after S] [--min-gain-rate R] [--opening-radius M] "
               "[--inclined-classes all]\n");
  return 2;
}
