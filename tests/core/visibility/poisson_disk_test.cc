// Tests of core/visibility/poisson_disk (issue 9).
#include "core/visibility/poisson_disk.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "tests/support/status_matchers.h"
#include "tests/support/test_buildings.h"

namespace vantage::visibility {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::IsOk;
using ::vantage::testing::StatusIs;

std::vector<SurfaceSample> Sample(const geometry::TriangleMesh& mesh,
                                  double spacing, uint64_t seed = 1) {
  PoissonDiskParams p;
  p.spacing_m = spacing;
  p.seed = seed;
  NullProgressSink progress;
  auto s = PoissonDiskSample(mesh, p, NeverCancelled(), progress);
  EXPECT_THAT(s, IsOk());
  return s.ok() ? *s : std::vector<SurfaceSample>{};
}

double MeshArea(const geometry::TriangleMesh& m) {
  double a = 0;
  for (size_t t = 0; t < m.triangles.size(); ++t) a += m.Area(t);
  return a;
}

// Uniform random points on the surface by area (the test's own sampler).
std::vector<Eigen::Vector3d> RandomSurfacePoints(
    const geometry::TriangleMesh& m, int n, uint64_t seed) {
  std::vector<double> cdf;
  double a = 0;
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    a += m.Area(t);
    cdf.push_back(a);
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i) {
    const size_t t = static_cast<size_t>(
        std::lower_bound(cdf.begin(), cdf.end(), u(rng) * a) - cdf.begin());
    const auto& f = m.triangles[std::min(t, m.triangles.size() - 1)];
    double r1 = u(rng), r2 = u(rng);
    if (r1 + r2 > 1) {
      r1 = 1 - r1;
      r2 = 1 - r2;
    }
    const Eigen::Vector3d& p0 = m.vertices[f[0]];
    out.push_back(p0 + r1 * (m.vertices[f[1]] - p0) +
                  r2 * (m.vertices[f[2]] - p0));
  }
  return out;
}

TEST(PoissonDiskTest, NoTwoSamplesCloserThanTheSpacing) {
  for (const double max_edge : {0.0, 2.0}) {
    const auto mesh = testing::LShapedBuilding(max_edge);
    const double s = 1.3;
    const auto samples = Sample(mesh, s);
    ASSERT_GT(samples.size(), 500u);
    double closest = 1e9;
    for (size_t i = 0; i < samples.size(); ++i) {
      for (size_t j = i + 1; j < samples.size(); ++j) {
        closest = std::min(closest,
                           (samples[i].position - samples[j].position).norm());
      }
    }
    EXPECT_GE(closest, s) << "max_edge " << max_edge;
    // Maximal packing is tight: some pairs sit close to the limit.
    EXPECT_LT(closest, 1.05 * s);
  }
}

TEST(PoissonDiskTest, CoversTheSurfaceMaximally) {
  // Dart throwing on a presample no coarser than spacing / 2 leaves no
  // surface point farther than 1.5 spacings from a sample; random ones are
  // typically far closer.
  auto mesh = testing::CourtyardBuilding(3.0);
  testing::AddGround(&mesh, 20, 20, 30, 5.0);
  const double s = 1.0;
  const auto samples = Sample(mesh, s);
  const auto probes = RandomSurfacePoints(mesh, 4000, 7);
  std::vector<double> nearest;
  for (const auto& q : probes) {
    double best = 1e9;
    for (const auto& sm : samples)
      best = std::min(best, (sm.position - q).squaredNorm());
    nearest.push_back(std::sqrt(best));
  }
  std::sort(nearest.begin(), nearest.end());
  const double worst = nearest.back();
  const double p99 = nearest[nearest.size() * 99 / 100];
  const double median = nearest[nearest.size() / 2];
  EXPECT_LT(worst, 1.5 * s);
  EXPECT_LT(p99, 1.0 * s);
  EXPECT_LT(median, 0.6 * s);
  RecordProperty("worst_over_spacing", std::to_string(worst / s));
  RecordProperty("p99_over_spacing", std::to_string(p99 / s));
}

TEST(PoissonDiskTest, CountMatchesAMaximalPacking) {
  // Hexagonal packing, the densest at min distance s, needs sqrt(3)/2 s^2 a
  // sample; random sequential packing jams near 1.43 s^2 (2D jamming
  // density 0.547), a little later on a finite presample (~1.55 s^2); a
  // sparse but maximal set could need up to 2.6 s^2 (the hexagonal
  // covering). Not the overhang building: its storey's roof and the upper
  // block's floor overlap, coplanar, and share samples.
  for (const auto& mesh :
       {testing::LShapedBuilding(4.0), testing::TowerAndHall(4.0),
        testing::CourtyardBuilding(0.0)}) {
    const double s = 0.8;
    const auto samples = Sample(mesh, s);
    const double per_sample =
        MeshArea(mesh) / (static_cast<double>(samples.size()) * s * s);
    EXPECT_GT(per_sample, 0.866);
    EXPECT_LT(per_sample, 1.7);
    RecordProperty("area_per_sample_over_s2", std::to_string(per_sample));
  }
}

TEST(PoissonDiskTest, SamplesLieOnTheirFacetWithItsNormal) {
  const auto mesh = testing::TowerAndHall(6.0);
  const auto samples = Sample(mesh, 1.5);
  ASSERT_FALSE(samples.empty());
  std::vector<int> per_facet(mesh.triangles.size(), 0);
  for (const auto& sm : samples) {
    ASSERT_GE(sm.facet, 0);
    ASSERT_LT(sm.facet, static_cast<int>(mesh.triangles.size()));
    ++per_facet[static_cast<size_t>(sm.facet)];
    const auto& f = mesh.triangles[static_cast<size_t>(sm.facet)];
    const Eigen::Vector3d a = mesh.vertices[f[0]], b = mesh.vertices[f[1]],
                          c = mesh.vertices[f[2]];
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    EXPECT_NEAR((sm.normal - n).norm(), 0, 1e-12);
    EXPECT_NEAR(sm.normal.norm(), 1, 1e-12);
    EXPECT_NEAR(n.dot(sm.position - a), 0, 1e-9);
    // Inside the triangle: all three edge tests agree with the normal.
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& p = mesh.vertices[f[k]];
      const Eigen::Vector3d& q = mesh.vertices[f[(k + 1) % 3]];
      EXPECT_GE((q - p).cross(sm.position - p).dot(n), -1e-9);
    }
  }
}

TEST(PoissonDiskTest, MarksTheOverhangsUndersideDownward) {
  const auto mesh = testing::OverhangBuilding(3.0);
  const auto samples = Sample(mesh, 1.0);
  int down = 0, up = 0, walls = 0;
  for (const auto& sm : samples) {
    if (sm.normal.z() < -0.99) {
      EXPECT_EQ(sm.state, SampleState::kDownward);
      ++down;
    } else {
      EXPECT_EQ(sm.state, SampleState::kTarget);
      sm.normal.z() > 0.99 ? ++up : ++walls;
    }
  }
  // The cantilever's underside (30^2 - 20^2 m^2 at z = 6), the upper
  // block's floor over the storey and the storey's floor all face down.
  EXPECT_GT(down, 500);
  EXPECT_GT(up, 500);
  EXPECT_GT(walls, 500);
}

TEST(PoissonDiskTest, DownwardToleranceIsAnAngleFromNadir) {
  // A face tilted 20 deg from facing straight down: downward at a 30 deg
  // tolerance, a target at 10 deg.
  geometry::TriangleMesh m;
  const double t = 20.0 * M_PI / 180.0;
  // Normal (sin t, 0, -cos t): a plane through the origin spanned by y and
  // (cos t, 0, sin t); wound so that the normal points down.
  const Eigen::Vector3d u(std::cos(t), 0, std::sin(t)), v(0, 1, 0);
  m.vertices = {Eigen::Vector3d::Zero(), 10 * v, 10 * u, 10 * (u + v)};
  m.triangles = {{0, 1, 2}, {2, 1, 3}};
  ASSERT_LT(m.Normal(0).z(), -0.9);
  for (const auto& [tol_deg, want] : {std::pair{30.0, SampleState::kDownward},
                                      std::pair{10.0, SampleState::kTarget}}) {
    PoissonDiskParams p;
    p.spacing_m = 1;
    p.downward_tolerance_rad = tol_deg * M_PI / 180.0;
    NullProgressSink progress;
    auto s = PoissonDiskSample(m, p, NeverCancelled(), progress);
    ASSERT_THAT(s, IsOk());
    ASSERT_FALSE(s->empty());
    for (const auto& sm : *s) EXPECT_EQ(sm.state, want) << tol_deg;
  }
}

TEST(PoissonDiskTest, SkipsDegenerateTrianglesAndCoversSlivers) {
  geometry::TriangleMesh m;
  // 0: a 20 m x 5 cm sliver; 1: collinear; 2: repeated vertex.
  m.vertices = {{0, 0, 0}, {20, 0, 0}, {10, 0.05, 0},
                {5, 0, 1}, {6, 0, 1},  {7, 0, 1}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}, {3, 3, 4}};
  const auto samples = Sample(m, 0.5);
  ASSERT_FALSE(samples.empty());
  double lo = 1e9, hi = -1e9;
  for (const auto& sm : samples) {
    EXPECT_EQ(sm.facet, 0);
    lo = std::min(lo, sm.position.x());
    hi = std::max(hi, sm.position.x());
  }
  // Along the whole sliver, a sample every spacing or so.
  EXPECT_LT(lo, 0.75);
  EXPECT_GT(hi, 19.25);
  EXPECT_GE(samples.size(), 20u);
  EXPECT_LE(samples.size(), 41u);
}

TEST(PoissonDiskTest, DeterministicForASeed) {
  const auto mesh = testing::CourtyardBuilding(5.0);
  const auto a = Sample(mesh, 1.0, 42), b = Sample(mesh, 1.0, 42),
             c = Sample(mesh, 1.0, 43);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].position, b[i].position);
    EXPECT_EQ(a[i].facet, b[i].facet);
  }
  bool differs = a.size() != c.size();
  for (size_t i = 0; !differs && i < a.size(); ++i)
    differs = a[i].position != c[i].position;
  EXPECT_TRUE(differs);
}

TEST(PoissonDiskTest, RejectsBadInput) {
  NullProgressSink progress;
  PoissonDiskParams p;
  EXPECT_THAT(PoissonDiskSample({}, p, NeverCancelled(), progress),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("empty")));
  const auto mesh = testing::LShapedBuilding();
  for (const double s : {0.0, -1.0, std::nan(""), HUGE_VAL}) {
    p.spacing_m = s;
    EXPECT_THAT(
        PoissonDiskSample(mesh, p, NeverCancelled(), progress),
        StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("spacing")))
        << s;
  }
  // ~3,600 m^2 at 1 mm: billions of samples, refused before any work.
  p.spacing_m = 1e-3;
  EXPECT_THAT(
      PoissonDiskSample(mesh, p, NeverCancelled(), progress),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("spacing 0.001")));
  // The estimate goes by area; a 20 m x 5 cm sliver (1 m^2, ~40 samples
  // at 0.5 m) passes it with a cap of 10 and is caught while sampling.
  geometry::TriangleMesh sliver;
  sliver.vertices = {{0, 0, 0}, {20, 0, 0}, {10, 0.05, 0}};
  sliver.triangles = {{0, 1, 2}};
  p.spacing_m = 0.5;
  p.max_samples = 10;
  EXPECT_THAT(
      PoissonDiskSample(sliver, p, NeverCancelled(), progress),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("max_samples")));
  p.spacing_m = 1.0;
  p.max_samples = 20'000'000;
  p.downward_tolerance_rad = -0.1;
  EXPECT_THAT(PoissonDiskSample(mesh, p, NeverCancelled(), progress),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  p.downward_tolerance_rad = 0.1;
  auto bad = mesh;
  bad.triangles[3][1] = 99999;
  EXPECT_THAT(
      PoissonDiskSample(bad, p, NeverCancelled(), progress),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("out of range")));
  bad = mesh;
  bad.vertices[2].y() = std::nan("");
  EXPECT_THAT(
      PoissonDiskSample(bad, p, NeverCancelled(), progress),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("non-finite")));
}

class CancelOnReport : public ProgressSink {
 public:
  explicit CancelOnReport(CancelToken* token) : token_(token) {}
  void Report(std::string_view, double fraction, std::string_view) override {
    ++reports_;
    last_ = fraction;
    if (token_ != nullptr) token_->Cancel();
  }
  int reports_ = 0;
  double last_ = -1;

 private:
  CancelToken* token_;
};

TEST(PoissonDiskTest, HonoursCancelAndReportsProgress) {
  const auto mesh = testing::TowerAndHall(2.0);
  PoissonDiskParams p;
  p.spacing_m = 0.2;  // ~10^5 samples: many polls
  CancelToken pre;
  pre.Cancel();
  NullProgressSink null;
  EXPECT_THAT(PoissonDiskSample(mesh, p, pre, null),
              StatusIs(absl::StatusCode::kCancelled, ::testing::_));
  // Cancelled from the first progress report, mid-run.
  CancelToken token;
  CancelOnReport cancelling(&token);
  EXPECT_THAT(PoissonDiskSample(mesh, p, token, cancelling),
              StatusIs(absl::StatusCode::kCancelled, ::testing::_));
  EXPECT_EQ(cancelling.reports_, 1);
  CancelOnReport counting(nullptr);
  EXPECT_THAT(PoissonDiskSample(mesh, p, NeverCancelled(), counting), IsOk());
  EXPECT_GT(counting.reports_, 3);
  EXPECT_EQ(counting.last_, 1.0);
}

}  // namespace
}  // namespace vantage::visibility
