#include "core/detect/error_detection.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "core/geometry/sampling.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace vantage::detect {
namespace {

using ::vantage::testing::SharedData;

// Independent even-odd test (no helpers from the code under test).
bool InRings(const std::vector<geometry::Ring2>& rings, double x, double y) {
  bool in = false;
  for (const auto& r : rings) {
    for (size_t i = 0, j = r.size() - 1; i < r.size(); j = i++) {
      if ((r[i].y() > y) != (r[j].y() > y) &&
          x < (r[j].x() - r[i].x()) * (y - r[i].y()) / (r[j].y() - r[i].y()) +
                  r[i].x()) {
        in = !in;
      }
    }
  }
  return in;
}

struct Square {
  Eigen::Vector2d lo, hi;
  bool Contains(double x, double y) const {
    return x >= lo.x() && x <= hi.x() && y >= lo.y() && y <= hi.y();
  }
};

double IoU(const Square& sq, const std::vector<geometry::Ring2>& roi) {
  int inter = 0, uni = 0;
  for (double x = sq.lo.x() - 4; x <= sq.hi.x() + 4; x += 0.05) {
    for (double y = sq.lo.y() - 4; y <= sq.hi.y() + 4; y += 0.05) {
      const bool a = sq.Contains(x, y), b = InRings(roi, x, y);
      inter += a && b;
      uni += a || b;
    }
  }
  return uni == 0 ? 0 : static_cast<double>(inter) / uni;
}

// Share of the region that lies inside the square (0.05 m samples).
double InsideFraction(const Square& sq,
                      const std::vector<geometry::Ring2>& roi) {
  int in = 0, all = 0;
  for (double x = sq.lo.x() - 50; x <= sq.hi.x() + 50; x += 0.05) {
    for (double y = sq.lo.y() - 50; y <= sq.hi.y() + 50; y += 0.05) {
      if (!InRings(roi, x, y)) continue;
      ++all;
      in += sq.Contains(x, y);
    }
  }
  return all == 0 ? 0 : static_cast<double>(in) / all;
}

bool InRoofPlan(const io::CityBuilding& b, double x, double y) {
  for (size_t t = 0; t < b.mesh.triangles.size(); ++t) {
    if (b.faces[static_cast<size_t>(b.face_of_triangle[t])].type !=
        io::SurfaceType::kRoof)
      continue;
    const auto& f = b.mesh.triangles[t];
    const double tx0 =
        std::min({b.mesh.vertices[f[0]].x(), b.mesh.vertices[f[1]].x(),
                  b.mesh.vertices[f[2]].x()});
    const double tx1 =
        std::max({b.mesh.vertices[f[0]].x(), b.mesh.vertices[f[1]].x(),
                  b.mesh.vertices[f[2]].x()});
    if (x < tx0 || x > tx1) continue;
    const Eigen::Vector2d a = b.mesh.vertices[f[0]].head<2>(),
                          p = b.mesh.vertices[f[1]].head<2>(),
                          c = b.mesh.vertices[f[2]].head<2>();
    const auto side = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v,
                         double px, double py) {
      return (v.x() - u.x()) * (py - u.y()) - (v.y() - u.y()) * (px - u.x());
    };
    const double d1 = side(a, p, x, y), d2 = side(p, c, x, y),
                 d3 = side(c, a, x, y);
    if ((d1 >= 0 && d2 >= 0 && d3 >= 0) || (d1 <= 0 && d2 <= 0 && d3 <= 0))
      return true;
  }
  return false;
}

// A 5 x 5 m (or, on small roofs, 4 x 4 or 3 x 3 m) square inside the roof of
// `b` in plan, with a 0.25 m margin, searched on a 0.5 m grid, or nullopt.
std::optional<Square> FitSquare(const io::CityBuilding& b) {
  for (const double size : {5.0, 4.0, 3.0}) {
    const double h = size / 2;
    for (double cx = b.bbox.min.x() + h; cx <= b.bbox.max.x() - h; cx += 0.5) {
      for (double cy = b.bbox.min.y() + h; cy <= b.bbox.max.y() - h;
           cy += 0.5) {
        const Square sq{{cx - h, cy - h}, {cx + h, cy + h}};
        bool inside = true;
        for (double x = sq.lo.x() - 0.25;
             x <= sq.hi.x() + 0.25 + 1e-9 && inside; x += 0.25) {
          for (double y = sq.lo.y() - 0.25;
               y <= sq.hi.y() + 0.25 + 1e-9 && inside; y += 0.25) {
            inside = InRoofPlan(b, x, y);
          }
        }
        if (inside) return sq;
      }
    }
  }
  return std::nullopt;
}

// Airborne LiDAR sees only the top surface: drops the sampled points that
// lie more than 0.2 m under another roof triangle of the model (city models
// such as Zurich's have building parts whose roofs overhang others; a
// sampler that keeps points under them plants errors no survey has).
geometry::PointCloud TopSurfaceOnly(const io::CityModel& model,
                                    const geometry::PointCloud& cloud) {
  struct Tri {
    Eigen::Vector3d a, b, c;
  };
  constexpr double kCell = 2.0;
  std::map<std::pair<int64_t, int64_t>, std::vector<Tri>> grid;
  for (const auto& b : model.buildings) {
    for (size_t t = 0; t < b.mesh.triangles.size(); ++t) {
      if (b.faces[static_cast<size_t>(b.face_of_triangle[t])].type !=
          io::SurfaceType::kRoof)
        continue;
      const auto& f = b.mesh.triangles[t];
      const Tri tri{b.mesh.vertices[static_cast<size_t>(f[0])],
                    b.mesh.vertices[static_cast<size_t>(f[1])],
                    b.mesh.vertices[static_cast<size_t>(f[2])]};
      const double x0 = std::min({tri.a.x(), tri.b.x(), tri.c.x()});
      const double x1 = std::max({tri.a.x(), tri.b.x(), tri.c.x()});
      const double y0 = std::min({tri.a.y(), tri.b.y(), tri.c.y()});
      const double y1 = std::max({tri.a.y(), tri.b.y(), tri.c.y()});
      for (auto i = static_cast<int64_t>(std::floor(x0 / kCell));
           i <= static_cast<int64_t>(std::floor(x1 / kCell)); ++i) {
        for (auto j = static_cast<int64_t>(std::floor(y0 / kCell));
             j <= static_cast<int64_t>(std::floor(y1 / kCell)); ++j)
          grid[{i, j}].push_back(tri);
      }
    }
  }
  geometry::PointCloud out;
  for (size_t k = 0; k < cloud.size(); ++k) {
    const Eigen::Vector3d& p = cloud.points[k];
    bool covered = false;
    const auto it =
        grid.find({static_cast<int64_t>(std::floor(p.x() / kCell)),
                   static_cast<int64_t>(std::floor(p.y() / kCell))});
    if (it != grid.end()) {
      for (const Tri& t : it->second) {
        // Barycentric plan containment and the triangle's height there.
        const double d = (t.b.y() - t.c.y()) * (t.a.x() - t.c.x()) +
                         (t.c.x() - t.b.x()) * (t.a.y() - t.c.y());
        if (std::abs(d) < 1e-12) continue;
        const double l1 = ((t.b.y() - t.c.y()) * (p.x() - t.c.x()) +
                           (t.c.x() - t.b.x()) * (p.y() - t.c.y())) /
                          d;
        const double l2 = ((t.c.y() - t.a.y()) * (p.x() - t.c.x()) +
                           (t.a.x() - t.c.x()) * (p.y() - t.c.y())) /
                          d;
        const double l3 = 1 - l1 - l2;
        if (l1 < 0 || l2 < 0 || l3 < 0) continue;
        if (l1 * t.a.z() + l2 * t.b.z() + l3 * t.c.z() > p.z() + 0.2) {
          covered = true;
          break;
        }
      }
    }
    if (!covered) out.Add(p, cloud.classification[k]);
  }
  return out;
}

class PlantedErrors : public ::testing::TestWithParam<const char*> {};

TEST_P(PlantedErrors, FindsBothPlantedRoisAndNothingElse) {
  auto model = io::ReadCityJsonFile(SharedData(GetParam()));
  ASSERT_OK(model);
  std::mt19937_64 rng(7);
  // AHN-like roof sample: 12 pts/m^2, 3 cm noise, class 6; ground around.
  geometry::PointCloud cloud;
  for (const auto& b : model->buildings) {
    std::vector<bool> roof(b.mesh.triangles.size());
    for (size_t t = 0; t < roof.size(); ++t) {
      roof[t] = b.faces[static_cast<size_t>(b.face_of_triangle[t])].type ==
                io::SurfaceType::kRoof;
    }
    for (const auto& p :
         geometry::SampleTriangles(b.mesh, roof, 12.0, 0.03, rng))
      cloud.Add(p, 6);
  }
  cloud = TopSurfaceOnly(*model, cloud);
  // Ground (class 2) around every building, 2 pts/m^2.
  for (const auto& b : model->buildings) {
    std::uniform_real_distribution<double> ux(b.bbox.min.x() - 5,
                                              b.bbox.max.x() + 5);
    std::uniform_real_distribution<double> uy(b.bbox.min.y() - 5,
                                              b.bbox.max.y() + 5);
    const double area = (b.bbox.max.x() - b.bbox.min.x() + 10) *
                        (b.bbox.max.y() - b.bbox.min.y() + 10);
    for (int k = 0; k < static_cast<int>(area * 2); ++k)
      cloud.Add({ux(rng), uy(rng), b.bbox.min.z()}, 2);
  }
  // Plant: a no-data patch on one building, a +1 m patch on another.
  int a = -1, b = -1;
  Square sa, sb;
  for (size_t i = 0; i < model->buildings.size() && b < 0; ++i) {
    const auto sq = FitSquare(model->buildings[i]);
    if (!sq) continue;
    if (a < 0) {
      a = static_cast<int>(i);
      sa = *sq;
    } else {
      b = static_cast<int>(i);
      sb = *sq;
    }
  }
  ASSERT_GE(b, 0) << "no two roofs with room for a 5 x 5 m patch";
  geometry::PointCloud planted;
  for (size_t k = 0; k < cloud.size(); ++k) {
    Eigen::Vector3d p = cloud.points[k];
    if (cloud.classification[k] == 6 && sa.Contains(p.x(), p.y())) continue;
    if (cloud.classification[k] == 6 && sb.Contains(p.x(), p.y())) p.z() += 1.0;
    planted.Add(p, cloud.classification[k]);
  }

  NullProgressSink sink;
  auto res = DetectModelErrors(*model, planted, DetectionParams(),
                               NeverCancelled(), sink);
  ASSERT_OK(res);
  const std::string ida = model->buildings[static_cast<size_t>(a)].id;
  const std::string idb = model->buildings[static_cast<size_t>(b)].id;
  int found_a = 0, found_b = 0;
  for (const Roi& r : res->rois) {
    if (r.building_id == ida) {
      ++found_a;
      EXPECT_EQ(r.kind, ErrorKind::kNoData);
      EXPECT_GE(IoU(sa, r.polygon), 0.8) << GetParam();
      EXPECT_GT(r.buffered_area_m2, r.area_m2);
      RecordProperty("no_data_iou", std::to_string(IoU(sa, r.polygon)));
    } else if (r.building_id == idb) {
      ++found_b;
      EXPECT_EQ(r.kind, ErrorKind::kOutlier);
      EXPECT_GE(IoU(sb, r.polygon), 0.8) << GetParam();
      // Raised 1 m: the orthogonal offset is cos(slope) m, above the model.
      EXPECT_GT(r.mean_deviation_m, 0.5);
      EXPECT_LT(r.mean_deviation_m, 1.1);
      RecordProperty("outlier_iou", std::to_string(IoU(sb, r.polygon)));
    } else if (InsideFraction(sa, r.polygon) > 0.5 ||
               InsideFraction(sb, r.polygon) > 0.5) {
      // A building part inside the planted patch (a roof box on the roof,
      // as Zurich's parts are) sees the same error: right, not a false
      // alarm.
    } else {
      ADD_FAILURE() << "ROI on untouched building " << r.building_id << " ("
                    << ErrorKindName(r.kind) << ", " << r.area_m2
                    << " m^2, dev " << r.mean_deviation_m << " max "
                    << r.max_deviation_m << " pts " << r.point_count << " z "
                    << r.min_roof_height_m << ".." << r.max_roof_height_m
                    << ") in " << GetParam();
    }
  }
  EXPECT_EQ(found_a, 1) << GetParam();
  EXPECT_EQ(found_b, 1) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(
    RealLod2, PlantedErrors,
    ::testing::Values("lod2/multi_lod_3dbag.city.json",
                      "lod2/denhaag_subset_lod2.city.json",
                      "lod2/zurich_subset_lod2.city.json",
                      "lod2/rotterdam_subset_lod2.city.json"));

// A 1 x 3 m dormer (raised 1.5 m) the model lacks: two 0.5 m cells wide,
// it survives the default opening (a 2 x 2 cell square) wherever it sits on
// the grid; the old 3 x 3 cell opening (radius 0.75 m) erased it at some
// offsets (every error narrower than 1.5 m).
TEST(DetectModelErrors, TheOpeningKeepsAOneMetreDormer) {
  auto model =
      io::ReadCityJsonFile(SharedData("lod2/multi_lod_3dbag.city.json"));
  ASSERT_OK(model);
  const io::CityBuilding* host = nullptr;
  Square sq;
  for (const auto& b : model->buildings) {
    const auto fit = FitSquare(b);
    if (fit && fit->hi.x() - fit->lo.x() >= 5.0 - 1e-9) {
      host = &b;
      sq = *fit;
      break;
    }
  }
  ASSERT_NE(host, nullptr);
  std::mt19937_64 rng(11);
  geometry::PointCloud base;
  for (const auto& b : model->buildings) {
    std::vector<bool> roof(b.mesh.triangles.size());
    for (size_t t = 0; t < roof.size(); ++t) {
      roof[t] = b.faces[static_cast<size_t>(b.face_of_triangle[t])].type ==
                io::SurfaceType::kRoof;
    }
    for (const auto& p :
         geometry::SampleTriangles(b.mesh, roof, 40.0, 0.03, rng))
      base.Add(p, 6);
  }
  int old_missed = 0;
  for (const double shift : {0.0, 0.13, 0.27, 0.38}) {
    SCOPED_TRACE(shift);
    const Square dormer{{sq.lo.x() + 2 + shift, sq.lo.y() + 1},
                        {sq.lo.x() + 3 + shift, sq.lo.y() + 4}};
    geometry::PointCloud cloud;
    for (size_t k = 0; k < base.size(); ++k) {
      Eigen::Vector3d p = base.points[k];
      if (dormer.Contains(p.x(), p.y())) p.z() += 1.5;
      cloud.Add(p, 6);
    }
    const auto found = [&](double radius) {
      DetectionParams params;
      params.opening_radius_m = radius;
      NullProgressSink sink;
      auto res =
          DetectModelErrors(*model, cloud, params, NeverCancelled(), sink);
      EXPECT_OK(res);
      int hits = 0;
      if (!res.ok()) return 0;
      for (const Roi& r : res->rois) {
        if (getenv("DEBUG_DORMER"))
          printf("r=%.2f shift roi %s kind %d area %.2f iou %.2f\n", radius,
                 r.building_id.c_str(), static_cast<int>(r.kind), r.area_m2,
                 IoU(dormer, r.polygon));
        if (r.building_id == host->id && r.kind == ErrorKind::kOutlier &&
            IoU(dormer, r.polygon) > 0.4)
          ++hits;
      }
      return hits;
    };
    EXPECT_EQ(found(DetectionParams().opening_radius_m), 1);
    old_missed += found(0.75) == 0;
  }
  EXPECT_GT(old_missed, 0) << "the oracle: 3 x 3 cells erase the dormer";
}

TEST(DetectModelErrors, ValidatesParams) {
  io::CityModel m;
  geometry::PointCloud c;
  DetectionParams p;
  p.cell_size_m = 0;
  NullProgressSink sink;
  EXPECT_THAT(
      DetectModelErrors(m, c, p, NeverCancelled(), sink),
      ::vantage::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                   ::testing::HasSubstr("cell_size_m")));
}

TEST(DetectModelErrors, NoDataOnlyInsideTheSurveyCoverage) {
  auto model =
      io::ReadCityJsonFile(SharedData("lod2/multi_lod_3dbag.city.json"));
  ASSERT_OK(model);
  NullProgressSink sink;
  // Without any point nothing is covered: no ROI at all.
  auto none = DetectModelErrors(*model, geometry::PointCloud(),
                                DetectionParams(), NeverCancelled(), sink);
  ASSERT_OK(none);
  EXPECT_TRUE(none->rois.empty());
  // Ground points all around but none on the roofs: every roof is no-data.
  geometry::PointCloud ground;
  for (double x = model->bbox.min.x() - 20; x <= model->bbox.max.x() + 20;
       x += 0.5) {
    for (double y = model->bbox.min.y() - 20; y <= model->bbox.max.y() + 20;
         y += 0.5) {
      bool on_building = false;
      for (const auto& b : model->buildings) {
        on_building |= x >= b.bbox.min.x() - 1 && x <= b.bbox.max.x() + 1 &&
                       y >= b.bbox.min.y() - 1 && y <= b.bbox.max.y() + 1;
      }
      if (!on_building) ground.Add({x, y, 0}, 2);
    }
  }
  auto all = DetectModelErrors(*model, ground, DetectionParams(),
                               NeverCancelled(), sink);
  ASSERT_OK(all);
  EXPECT_GE(all->rois.size(), model->buildings.size() / 2);
  for (const auto& r : all->rois) EXPECT_EQ(r.kind, ErrorKind::kNoData);
  for (const auto& b : all->buildings)
    EXPECT_EQ(b.no_data_cells, b.covered_cells);
}

TEST(DetectModelErrors, HonoursCancel) {
  auto model =
      io::ReadCityJsonFile(SharedData("lod2/multi_lod_3dbag.city.json"));
  CancelToken cancel;
  cancel.Cancel();
  NullProgressSink sink;
  EXPECT_THAT(
      DetectModelErrors(*model, geometry::PointCloud(), DetectionParams(),
                        cancel, sink),
      ::vantage::testing::StatusIs(absl::StatusCode::kCancelled, ::testing::_));
}

}  // namespace
}  // namespace vantage::detect

#include "core/io/las_reader.h"

namespace vantage::detect {
namespace {

// Real data: the Delft LoD1 model against the AHN3 LiDAR it was built from.
// Oracle independent of the detector: per building, the class-6 points over
// its roof in plan; a roof they match (95 % within 0.3 m of the flat LoD1
// roof) must get no ROI, a roof they contradict (a quarter of them more
// than 1.5 m off) must get an outlier ROI.
TEST(DetectModelErrors, DelftFlatRoofsThatMatchGetNoRoiPitchedOnesDo) {
  auto model =
      io::ReadCityJsonFile(SharedData("ahn3-delft/delft_lod1.city.json"));
  auto cloud = io::ReadLasFile(
      SharedData("ahn3-delft/ahn3_crop_84880_447480_100m.las"), {6});
  ASSERT_OK(model);
  ASSERT_OK(cloud);
  NullProgressSink sink;
  auto res = DetectModelErrors(*model, *cloud, DetectionParams(),
                               NeverCancelled(), sink);
  ASSERT_OK(res);
  int matching = 0, contradicting = 0;
  for (const auto& b : model->buildings) {
    double roof_z = -1e9;
    for (const auto& f : b.faces) {
      if (f.type == io::SurfaceType::kRoof)
        roof_z = std::max(roof_z, f.polygon[0][0].z());
    }
    int n = 0, close = 0, far = 0;
    for (const auto& p : cloud->points) {
      if (p.x() < b.bbox.min.x() || p.x() > b.bbox.max.x() ||
          p.y() < b.bbox.min.y() || p.y() > b.bbox.max.y())
        continue;
      if (!InRoofPlan(b, p.x(), p.y())) continue;
      ++n;
      close += std::abs(p.z() - roof_z) < 0.3;
      far += std::abs(p.z() - roof_z) > 1.5;
    }
    if (n < 100) continue;  // outside the LiDAR crop or tiny
    int rois = 0, outliers = 0;
    for (const auto& r : res->rois) {
      if (r.building_id != b.id) continue;
      ++rois;
      outliers += r.kind == ErrorKind::kOutlier;
    }
    if (close >= 0.95 * n) {
      ++matching;
      EXPECT_EQ(rois, 0) << b.id << " matches its LiDAR (" << close << "/" << n
                         << ")";
    } else if (far >= 0.25 * n) {
      ++contradicting;
      EXPECT_GE(outliers, 1)
          << b.id << " has " << far << "/" << n << " points > 1.5 m off";
    }
  }
  EXPECT_GT(contradicting, 10);
  RecordProperty("matching_roofs", matching);
  RecordProperty("contradicting_roofs", contradicting);
}

}  // namespace
}  // namespace vantage::detect
