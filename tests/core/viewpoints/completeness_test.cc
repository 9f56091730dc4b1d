#include "core/viewpoints/completeness.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "tests/support/status_matchers.h"
#include "tests/support/test_buildings.h"

namespace vantage::viewpoints {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::StatusIs;
using visibility::SampleState;
using visibility::SurfaceSample;

// Uniform random points on the mesh, about one per spacing^2 of area, each
// with its facet's normal; downward-facing ones marked kDownward. (Not
// PoissonDiskSample: that is another stage's, and this test should not
// depend on it.)
std::vector<SurfaceSample> UniformSamples(const geometry::TriangleMesh& mesh,
                                          double spacing, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<SurfaceSample> out;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const double expected = mesh.Area(t) / (spacing * spacing);
    int count = static_cast<int>(expected);
    if (u(rng) < expected - count) ++count;
    const auto& f = mesh.triangles[t];
    const Eigen::Vector3d &a = mesh.vertices[f[0]], &b = mesh.vertices[f[1]],
                          &c = mesh.vertices[f[2]];
    for (int i = 0; i < count; ++i) {
      double r1 = u(rng), r2 = u(rng);
      if (r1 + r2 > 1) {
        r1 = 1 - r1;
        r2 = 1 - r2;
      }
      SurfaceSample s;
      s.position = a + r1 * (b - a) + r2 * (c - a);
      s.normal = mesh.Normal(t);
      s.facet = static_cast<int32_t>(t);
      if (s.normal.z() < -0.5) s.state = SampleState::kDownward;
      out.push_back(s);
    }
  }
  return out;
}

// The L-shaped building's south facade (y = 0, x 0..40, z 0..15) has a
// 10 x 6 m window of no DIM points: x 15..25, z 4..10.
bool InCut(const Eigen::Vector3d& p, double grow) {
  return std::abs(p.y()) < 1e-6 + std::max(grow, 0.0) && p.x() > 15 - grow &&
         p.x() < 25 + grow && p.z() > 4 - grow && p.z() < 10 + grow;
}

// A synthetic dense-matching cloud of the building: points every ~0.12 m
// on walls and roof (never the floor, which no camera sees), 5 mm noise,
// the cut window left out.
std::vector<Eigen::Vector3d> DimCloud(const geometry::TriangleMesh& mesh) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0, 0.005);
  std::vector<Eigen::Vector3d> out;
  for (const SurfaceSample& s : UniformSamples(mesh, 0.12, 5)) {
    if (s.state == SampleState::kDownward || InCut(s.position, 0)) continue;
    out.push_back(s.position +
                  Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  }
  return out;
}

TEST(AnalyzeCompleteness, FindsTheFacadeRegionTheCloudLacksAndOnlyIt) {
  const geometry::TriangleMesh mesh = testing::LShapedBuilding(2.0);
  const std::vector<SurfaceSample> samples = UniformSamples(mesh, 0.5, 1);
  const std::vector<Eigen::Vector3d> dim = DimCloud(mesh);
  NullProgressSink progress;
  const auto r = AnalyzeCompleteness(samples, dim, CompletenessParams{},
                                     NeverCancelled(), progress);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->incomplete.size(), samples.size());
  int inside = 0, inside_found = 0, outside_found = 0;
  for (size_t i = 0; i < samples.size(); ++i) {
    const Eigen::Vector3d& p = samples[i].position;
    if (InCut(p, -0.5)) {
      ++inside;
      inside_found += r->incomplete[i];
      EXPECT_EQ(r->region[i], 0) << p.transpose();
    }
    if (r->incomplete[i] && !InCut(p, 0.5)) {
      ++outside_found;
      ADD_FAILURE() << "incomplete outside the cut: " << p.transpose()
                    << " f_h " << r->hole_index[i];
    }
    if (samples[i].state == SampleState::kDownward) {
      EXPECT_EQ(r->incomplete[i], 0);  // no DIM points, but no target
    }
  }
  EXPECT_GT(inside, 150);
  EXPECT_EQ(inside_found, inside);
  EXPECT_EQ(outside_found, 0);
  EXPECT_EQ(r->region_count, 1);
  EXPECT_EQ(r->incomplete_count,
            std::count(r->incomplete.begin(), r->incomplete.end(), 1));
  EXPECT_EQ(std::count(r->vegetation.begin(), r->vegetation.end(), 1), 0);
}

TEST(AnalyzeCompleteness, ATreeBeforeAHoleIsVegetationNotIncomplete) {
  const geometry::TriangleMesh mesh = testing::LShapedBuilding(2.0);
  const std::vector<SurfaceSample> samples = UniformSamples(mesh, 0.5, 1);
  std::vector<Eigen::Vector3d> dim = DimCloud(mesh);
  // The tree: a noisy blob filling the space 0.05..1.2 m in front of the
  // cut window, as dense matching of foliage gives (random normals).
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> x(14.5, 25.5), y(-1.2, -0.05),
      z(3.5, 10.5);
  for (int i = 0; i < 60000; ++i) dim.emplace_back(x(rng), y(rng), z(rng));
  NullProgressSink progress;
  const auto r = AnalyzeCompleteness(samples, dim, CompletenessParams{},
                                     NeverCancelled(), progress);
  ASSERT_TRUE(r.ok()) << r.status();
  int inside = 0, vegetation = 0, holes = 0;
  for (size_t i = 0; i < samples.size(); ++i) {
    if (!InCut(samples[i].position, 0)) continue;
    ++inside;
    vegetation += r->vegetation[i];
    holes += r->hole_index[i] < 0.05 * 16;
    EXPECT_EQ(r->incomplete[i], 0) << samples[i].position.transpose();
  }
  EXPECT_GT(inside, 150);
  EXPECT_EQ(vegetation, inside);
  // Eq. 1 alone takes most of them for holes (the blob's normals are
  // random); eq. 2 is what keeps them from being planned for.
  EXPECT_GT(holes, inside / 2);
  std::printf("cut samples %d, holes by eq. 1 %d, vegetation %d\n", inside,
              holes, vegetation);
  EXPECT_EQ(r->incomplete_count, 0);
  EXPECT_EQ(r->region_count, 0);
}

TEST(AnalyzeCompleteness, HoleIndexOfAMatchingPlaneIsTheSumOfTheWeights) {
  // A perfect grid plane through the sample with the sample's normal: every
  // exp(-(1 - n_p . n_s)^2 / sigma_s) is 1, so f_h = sum of w(d).
  std::vector<Eigen::Vector3d> dim;
  for (int i = -20; i <= 20; ++i) {
    for (int j = -20; j <= 20; ++j) dim.emplace_back(0.1 * i, 0.1 * j, 0.0);
  }
  SurfaceSample s;
  s.position = Eigen::Vector3d(0.013, 0.027, 0.0);
  s.normal = Eigen::Vector3d::UnitZ();
  CompletenessParams params;
  params.min_region_samples = 1;
  std::vector<double> d;
  for (const auto& p : dim) d.push_back((p - s.position).norm());
  std::sort(d.begin(), d.end());
  d.resize(static_cast<size_t>(params.knn));
  double expected = 0;
  for (double di : d) expected += std::exp(-4 * di / d.back());
  NullProgressSink progress;
  auto r =
      AnalyzeCompleteness({&s, 1}, dim, params, NeverCancelled(), progress);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_NEAR(r->hole_index[0], expected, 1e-4 * expected);
  EXPECT_EQ(r->incomplete[0], 0);
  EXPECT_NEAR(r->curvature_index[0], 0, 1e-3);  // a plane: r_p = 0

  // The same plane seen from the other side: the DIM normals follow the
  // nearest sample, so a downward-facing sample matches as well.
  s.normal = -Eigen::Vector3d::UnitZ();
  r = AnalyzeCompleteness({&s, 1}, dim, params, NeverCancelled(), progress);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->hole_index[0], expected, 1e-4 * expected);

  // A sample tilted 60 deg from the plane: (1 - 0.5)^2 / 0.018 makes each
  // term e^-13.9; a hole.
  s.normal = Eigen::Vector3d(std::sin(M_PI / 3), 0, std::cos(M_PI / 3));
  r = AnalyzeCompleteness({&s, 1}, dim, params, NeverCancelled(), progress);
  ASSERT_TRUE(r.ok());
  EXPECT_LT(r->hole_index[0], 1e-3);
  EXPECT_EQ(r->incomplete[0], 1);

  // Farther than max_distance_m from every DIM point: a hole outright.
  s.normal = Eigen::Vector3d::UnitZ();
  s.position = Eigen::Vector3d(0, 0, 1.5);
  r = AnalyzeCompleteness({&s, 1}, dim, params, NeverCancelled(), progress);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->hole_index[0], 0.f);
  EXPECT_EQ(r->incomplete[0], 1);
  EXPECT_EQ(r->region[0], 0);
  EXPECT_EQ(r->region_count, 1);
}

TEST(AnalyzeCompleteness, LinksIncompleteSamplesIntoRegionsAndDropsSmallOnes) {
  // Samples far from a small DIM plate: all holes. A row of 10 samples
  // 0.6 m apart is one region; one of 3 is dropped (min_region_samples 5);
  // two rows 5 m apart are two regions.
  std::vector<Eigen::Vector3d> dim = {
      {100, 100, 0}, {100.1, 100, 0}, {100, 100.1, 0}, {100.1, 100.1, 0}};
  std::vector<SurfaceSample> samples;
  auto row = [&](double y, int count) {
    for (int i = 0; i < count; ++i) {
      SurfaceSample s;
      s.position = Eigen::Vector3d(0.6 * i, y, 0);
      samples.push_back(s);
    }
  };
  row(0, 10);
  row(5, 7);
  row(10, 3);
  NullProgressSink progress;
  const auto r = AnalyzeCompleteness(samples, dim, CompletenessParams{},
                                     NeverCancelled(), progress);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->region_count, 2);
  EXPECT_EQ(r->incomplete_count, 17);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(r->region[i], 0);
  for (int i = 10; i < 17; ++i) EXPECT_EQ(r->region[i], 1);
  for (int i = 17; i < 20; ++i) {
    EXPECT_EQ(r->region[i], -1);
    EXPECT_EQ(r->incomplete[i], 0);
  }
}

TEST(AnalyzeCompleteness, RefusesBadParamsAndClouds) {
  std::vector<Eigen::Vector3d> dim = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  SurfaceSample s;
  NullProgressSink progress;
  auto run = [&](const CompletenessParams& p,
                 const std::vector<Eigen::Vector3d>& cloud) {
    return AnalyzeCompleteness({&s, 1}, cloud, p, NeverCancelled(), progress)
        .status();
  };
  EXPECT_OK(run({}, dim));
  const auto bad = [&](auto mutate, const char* what) {
    CompletenessParams p;
    mutate(p);
    EXPECT_THAT(run(p, dim),
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(what)));
  };
  bad([](auto& p) { p.knn = 0; }, "knn");
  bad([](auto& p) { p.normal_knn = 2; }, "normal_knn");
  bad([](auto& p) { p.sigma_s = 0; }, "sigma_s");
  bad([](auto& p) { p.sigma_s = NAN; }, "sigma_s");
  bad([](auto& p) { p.curvature_k = -1; }, "curvature_k");
  bad([](auto& p) { p.radius_m = INFINITY; }, "radius_m");
  bad([](auto& p) { p.max_distance_m = 0; }, "max_distance_m");
  bad([](auto& p) { p.region_link_m = -1; }, "region_link_m");
  bad([](auto& p) { p.hole_threshold = -0.1; }, "hole_threshold");
  bad([](auto& p) { p.curvature_threshold = 1.5; }, "curvature_threshold");
  bad([](auto& p) { p.min_region_samples = 0; }, "min_region_samples");
  EXPECT_THAT(run({}, {}), StatusIs(absl::StatusCode::kInvalidArgument,
                                    HasSubstr("at least 3 points")));
  EXPECT_THAT(run({}, {{0, 0, 0}, {1, 0, 0}}),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("at least 3 points")));
  EXPECT_THAT(run({}, {{0, 0, 0}, {1, 0, 0}, {0, NAN, 0}}),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("point 2 is not finite")));
  s.normal = Eigen::Vector3d(0, 0, 2);
  EXPECT_THAT(run({}, dim), StatusIs(absl::StatusCode::kInvalidArgument,
                                     HasSubstr("sample 0")));
  // No samples: nothing to analyse, an empty result.
  const auto empty = AnalyzeCompleteness({}, dim, CompletenessParams{},
                                         NeverCancelled(), progress);
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->hole_index.empty());
}

class CancelAfter final : public ProgressSink {
 public:
  CancelAfter(CancelToken* token, double at) : token_(token), at_(at) {}
  void Report(std::string_view stage, double fraction,
              std::string_view) override {
    EXPECT_EQ(stage, "completeness");
    EXPECT_GE(fraction, last_);
    last_ = fraction;
    if (fraction >= at_) token_->Cancel();
  }
  double last() const { return last_; }

 private:
  CancelToken* token_;
  double at_;
  double last_ = 0;
};

TEST(AnalyzeCompleteness, ReportsProgressAndHonoursCancel) {
  const geometry::TriangleMesh mesh = testing::LShapedBuilding(2.0);
  const std::vector<SurfaceSample> samples = UniformSamples(mesh, 0.5, 1);
  const std::vector<Eigen::Vector3d> dim = DimCloud(mesh);
  for (double at : {0.0, 0.2, 0.6}) {
    CancelToken token;
    CancelAfter sink(&token, at);
    EXPECT_THAT(
        AnalyzeCompleteness(samples, dim, CompletenessParams{}, token, sink),
        StatusIs(absl::StatusCode::kCancelled, HasSubstr("")))
        << at;
  }
  CancelToken token;
  CancelAfter sink(&token, 2.0);
  EXPECT_TRUE(
      AnalyzeCompleteness(samples, dim, CompletenessParams{}, token, sink)
          .ok());
  EXPECT_EQ(sink.last(), 1.0);
}

}  // namespace
}  // namespace vantage::viewpoints
