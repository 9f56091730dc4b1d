// Tests of core/viewpoints/view_selection (issue 9).
#include "core/viewpoints/view_selection.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <vector>

#include "core/viewpoints/precision.h"
#include "core/visibility/ray_caster.h"
#include "tests/support/status_matchers.h"
#include "tests/support/test_buildings.h"
#include "tests/support/view_oracle.h"

namespace vantage::viewpoints {
namespace {

using ::vantage::testing::IsOk;
using ::vantage::testing::StatusIs;
using visibility::Observation;
using visibility::SampleState;
using visibility::SurfaceSample;
using visibility::ViewPose;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;

// A test scene: a building (sampled at its triangles' centroids), a ground
// plate (occluding, not sampled), and a `see` of its own built from the
// ray caster, the camera frame and a facing / range test (ViewVisibility
// is another part's work).
struct Scene {
  geometry::TriangleMesh building;
  std::unique_ptr<visibility::RayCaster> occluders;  // building + ground
  // The building's exact distances (the independent oracle).
  std::unique_ptr<testing::ViewOracle> distance;
  std::vector<SurfaceSample> samples;
  CameraModel camera;
  double max_distance_m = 45;
  double safety_z_m = 2;
  double clearance_m = 3;

  std::vector<Observation> See(const ViewPose& pose) const {
    const visibility::CameraFrame frame(pose, camera);
    std::vector<int32_t> ids;
    std::vector<Eigen::Vector3d> targets;
    std::vector<Observation> out;
    for (size_t i = 0; i < samples.size(); ++i) {
      const Eigen::Vector3d d = pose.position - samples[i].position;
      const double dist = d.norm();
      if (dist < 0.5 || dist > max_distance_m) continue;
      const double cosi = samples[i].normal.dot(d) / dist;
      if (cosi <= std::cos(89 * kDeg)) continue;
      if (!frame.InImage(samples[i].position)) continue;
      ids.push_back(static_cast<int32_t>(i));
      targets.push_back(samples[i].position);
      out.push_back({static_cast<int32_t>(i),
                     static_cast<float>(std::acos(std::min(1.0, cosi))),
                     static_cast<float>(dist)});
    }
    std::vector<uint8_t> clear;
    occluders->ClearBatch(pose.position, targets, &clear);
    std::vector<Observation> seen;
    for (size_t k = 0; k < out.size(); ++k) {
      if (clear[k]) seen.push_back(out[k]);
    }
    return seen;
  }

  bool Admissible(const ViewPose& pose,
                  std::span<const Observation> seen) const {
    return pose.position.z() >= safety_z_m && pose.pitch_rad <= 1e-9 &&
           pose.pitch_rad >= -kPi / 2 - 1e-9 && !seen.empty() &&
           distance->DistanceToMesh(pose.position, clearance_m)
                   .value_or(clearance_m) >= clearance_m;
  }
};

std::unique_ptr<Scene> MakeScene(geometry::TriangleMesh building,
                                 double ground_half = 80) {
  auto scene = std::make_unique<Scene>();
  scene->building = std::move(building);
  Eigen::Vector3d lo = scene->building.vertices[0], hi = lo;
  for (const auto& v : scene->building.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  geometry::TriangleMesh all = scene->building;
  ::vantage::testing::AddGround(&all, 0.5 * (lo.x() + hi.x()),
                                0.5 * (lo.y() + hi.y()), ground_half);
  scene->occluders = visibility::RayCaster::Create(all).value();
  scene->distance = std::make_unique<testing::ViewOracle>(scene->building);
  const auto& m = scene->building;
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    SurfaceSample s;
    const auto& f = m.triangles[t];
    s.position = (m.vertices[f[0]] + m.vertices[f[1]] + m.vertices[f[2]]) / 3;
    s.normal = m.Normal(t);
    s.facet = static_cast<int32_t>(t);
    if (s.normal.z() < -0.98) s.state = SampleState::kDownward;
    scene->samples.push_back(s);
  }
  return scene;
}

ViewPose LookingAt(const Eigen::Vector3d& target, const Eigen::Vector3d& from) {
  ViewPose p;
  p.position = from;
  visibility::HeadingPitchOf(target - from, &p.heading_rad, &p.pitch_rad);
  return p;
}

// Normal candidates: one anchor per `spacing` cell, a view at `distance`
// along its normal and four tilted by 30 deg, each looking at the anchor;
// only admissible ones are kept. Targets no candidate sees within 75 deg
// become kUnreachable (what the candidates stage does).
struct Candidates {
  std::vector<Candidate> candidates;
  std::vector<std::vector<Observation>> seen;
};

Candidates MakeCandidates(Scene* scene, double spacing, double distance) {
  Candidates out;
  std::map<std::tuple<int, int, int>, int> cells;
  for (size_t i = 0; i < scene->samples.size(); ++i) {
    const SurfaceSample& s = scene->samples[i];
    if (s.state != SampleState::kTarget) continue;
    const Eigen::Vector3i c =
        (s.position / spacing).array().floor().cast<int>();
    if (!cells.emplace(std::make_tuple(c.x(), c.y(), c.z()), 1).second) {
      continue;
    }
    const Eigen::Vector3d n = s.normal;
    const Eigen::Vector3d helper = std::abs(n.z()) < 0.9
                                       ? Eigen::Vector3d::UnitZ()
                                       : Eigen::Vector3d::UnitX();
    const Eigen::Vector3d t1 = n.cross(helper).normalized(), t2 = n.cross(t1);
    std::vector<Eigen::Vector3d> dirs = {n};
    for (const Eigen::Vector3d& t :
         {t1, Eigen::Vector3d(-t1), t2, Eigen::Vector3d(-t2)}) {
      dirs.push_back(
          (std::cos(30 * kDeg) * n + std::sin(30 * kDeg) * t).normalized());
    }
    for (const auto& d : dirs) {
      const ViewPose pose = LookingAt(s.position, s.position + distance * d);
      std::vector<Observation> seen = scene->See(pose);
      if (!scene->Admissible(pose, seen)) continue;
      out.candidates.push_back(
          {pose, ViewSource::kNormal, static_cast<int32_t>(i)});
      out.seen.push_back(std::move(seen));
    }
  }
  std::vector<uint8_t> reachable(scene->samples.size(), 0);
  for (const auto& obs : out.seen) {
    for (const Observation& o : obs) {
      if (o.incidence_rad <= 75 * kDeg) reachable[o.sample] = 1;
    }
  }
  for (size_t i = 0; i < scene->samples.size(); ++i) {
    if (scene->samples[i].state == SampleState::kTarget && !reachable[i]) {
      scene->samples[i].state = SampleState::kUnreachable;
    }
  }
  return out;
}

SelectionProblem ProblemOf(const Scene& scene, const Candidates& c) {
  SelectionProblem p;
  p.samples = scene.samples;
  p.candidates = c.candidates;
  p.candidate_seen = c.seen;
  p.see = [&scene](const ViewPose& pose) { return scene.See(pose); };
  p.admissible = [&scene](const ViewPose& pose,
                          std::span<const Observation> seen) {
    return scene.Admissible(pose, seen);
  };
  p.view_distance_m = 30;
  p.camera = scene.camera;
  return p;
}

// Coverage recomputed from scratch: `see` again for every returned pose
// and an own counting loop (not CountedViews, not the selection's lists).
struct Recount {
  int targets = 0;
  int covered = 0;
  std::vector<int> counts;
  double coverage() const {
    return targets > 0 ? static_cast<double>(covered) / targets : 1.0;
  }
};

Recount RecountCoverage(const Scene& scene, std::span<const ViewPose> poses,
                        const CoverageRules& rules) {
  Recount r;
  const size_t n = scene.samples.size();
  std::vector<std::vector<Eigen::Vector3d>> counted(n);
  for (const ViewPose& pose : poses) {
    for (const Observation& o : scene.See(pose)) {
      if (o.incidence_rad > rules.max_incidence_rad) continue;
      const Eigen::Vector3d x = scene.samples[o.sample].position;
      const Eigen::Vector3d u = (pose.position - x).normalized();
      bool ok = true;
      for (const auto& c : counted[o.sample]) {
        const double angle =
            std::acos(std::clamp(u.dot((c - x).normalized()), -1.0, 1.0));
        if (angle < rules.min_parallax_rad) ok = false;
      }
      if (ok) counted[o.sample].push_back(pose.position);
    }
  }
  r.counts.resize(n);
  for (size_t i = 0; i < n; ++i) {
    r.counts[i] = static_cast<int>(counted[i].size());
    if (scene.samples[i].state != SampleState::kTarget) continue;
    ++r.targets;
    if (r.counts[i] >= rules.min_views) ++r.covered;
  }
  return r;
}

std::vector<ViewPose> PosesOf(std::span<const PlannedView> views) {
  std::vector<ViewPose> poses;
  for (const auto& v : views) poses.push_back(v.pose);
  return poses;
}

void ExpectConstraints(const Scene& scene, std::span<const PlannedView> views,
                       const CoverageRules& rules) {
  for (size_t i = 0; i < views.size(); ++i) {
    EXPECT_TRUE(scene.Admissible(views[i].pose, scene.See(views[i].pose)))
        << "view " << i;
    for (size_t j = 0; j < i; ++j) {
      EXPECT_GE((views[i].pose.position - views[j].pose.position).norm(),
                rules.min_baseline_m)
          << i << " " << j;
    }
    // The stored observations are what the pose sees.
    EXPECT_EQ(views[i].seen.size(), scene.See(views[i].pose).size()) << i;
  }
}

SelectionParams Params() {
  SelectionParams p;
  p.precision_threshold_m = 0.045;
  return p;
}

TEST(SelectForCompleteness, ReachesTargetCoverageOnGeneratedBuildings) {
  struct Case {
    const char* name;
    geometry::TriangleMesh mesh;
  };
  std::vector<Case> cases;
  cases.push_back({"L-shape", ::vantage::testing::LShapedBuilding(2.5)});
  cases.push_back({"overhang", ::vantage::testing::OverhangBuilding(2.5)});
  for (auto& c : cases) {
    SCOPED_TRACE(c.name);
    auto scene = MakeScene(std::move(c.mesh));
    const Candidates cands = MakeCandidates(scene.get(), 5, 30);
    const SelectionProblem problem = ProblemOf(*scene, cands);
    const SelectionParams params = Params();
    SelectionStats stats;
    NullProgressSink progress;
    auto views = SelectForCompleteness(problem, params, NeverCancelled(),
                                       progress, &stats);
    ASSERT_THAT(views, IsOk());
    EXPECT_TRUE(stats.target_reached);
    EXPECT_EQ(stats.picked, static_cast<int>(views->size()));
    const Recount r = RecountCoverage(*scene, PosesOf(*views), params.rules);
    EXPECT_GE(r.coverage(), params.target_coverage);
    EXPECT_LT(views->size(), cands.candidates.size() / 4);
    ExpectConstraints(*scene, *views, params.rules);
    // CELF recomputes far fewer gains than greedy's candidates x picks.
    EXPECT_LT(stats.gain_evaluations,
              static_cast<int>(cands.candidates.size() * views->size() / 2));
    EXPECT_GT(stats.refined, 0);
    std::printf(
        "[ %s ] %zu samples, %d targets, %zu candidates -> %zu views "
        "(%d refined), coverage %.3f, %d gain evaluations, %.2f s\n",
        c.name, scene->samples.size(), r.targets, cands.candidates.size(),
        views->size(), stats.refined, r.coverage(), stats.gain_evaluations,
        stats.seconds);
  }
}

// Plain greedy, written independently: every iteration scans every
// candidate, gain = targets it raises below min_views under the parallax
// rule against the views counted so far, baseline against the picks;
// ties to the lowest index.
std::vector<int> PlainGreedy(const Scene& scene, const Candidates& c,
                             const SelectionParams& params) {
  const auto& rules = params.rules;
  std::vector<std::vector<Eigen::Vector3d>> counted(scene.samples.size());
  int targets = 0;
  for (const auto& s : scene.samples) {
    if (s.state == SampleState::kTarget) ++targets;
  }
  const int needed =
      static_cast<int>(std::ceil(params.target_coverage * targets - 1e-9));
  int covered = 0;
  std::vector<int> picks;
  const auto counts = [&](int32_t s, const Eigen::Vector3d& pos) {
    const Eigen::Vector3d x = scene.samples[s].position;
    for (const auto& q : counted[s]) {
      const double a = std::acos(std::clamp(
          (pos - x).normalized().dot((q - x).normalized()), -1.0, 1.0));
      if (a < rules.min_parallax_rad) return false;
    }
    return true;
  };
  while (covered < needed) {
    int best = -1, best_gain = 0;
    for (size_t k = 0; k < c.candidates.size(); ++k) {
      const Eigen::Vector3d pos = c.candidates[k].pose.position;
      bool far = true;
      for (int p : picks) {
        if ((c.candidates[p].pose.position - pos).norm() <
            rules.min_baseline_m) {
          far = false;
        }
      }
      if (!far) continue;
      int gain = 0;
      for (const Observation& o : c.seen[k]) {
        if (scene.samples[o.sample].state != SampleState::kTarget ||
            o.incidence_rad > rules.max_incidence_rad ||
            static_cast<int>(counted[o.sample].size()) >= rules.min_views) {
          continue;
        }
        if (counts(o.sample, pos)) ++gain;
      }
      if (gain > best_gain) {
        best_gain = gain;
        best = static_cast<int>(k);
      }
    }
    if (best < 0) break;
    picks.push_back(best);
    const Eigen::Vector3d pos = c.candidates[best].pose.position;
    for (const Observation& o : c.seen[best]) {
      if (o.incidence_rad > rules.max_incidence_rad) continue;
      if (!counts(o.sample, pos)) continue;
      counted[o.sample].push_back(pos);
      if (scene.samples[o.sample].state == SampleState::kTarget &&
          static_cast<int>(counted[o.sample].size()) == rules.min_views) {
        ++covered;
      }
    }
  }
  return picks;
}

TEST(SelectForCompleteness, CelfPicksEqualPlainGreedy) {
  auto scene = MakeScene(::vantage::testing::LShapedBuilding(3));
  const Candidates cands = MakeCandidates(scene.get(), 8, 30);
  const SelectionProblem problem = ProblemOf(*scene, cands);
  SelectionParams params = Params();
  params.refine_rounds = 0;  // the plain greedy does not refine
  SelectionStats stats;
  NullProgressSink progress;
  auto views = SelectForCompleteness(problem, params, NeverCancelled(),
                                     progress, &stats);
  ASSERT_THAT(views, IsOk());
  const std::vector<int> greedy = PlainGreedy(*scene, cands, params);
  ASSERT_EQ(views->size(), greedy.size());
  ASSERT_GT(greedy.size(), 5u);
  for (size_t i = 0; i < greedy.size(); ++i) {
    EXPECT_EQ((*views)[i].pose.position,
              cands.candidates[greedy[i]].pose.position)
        << "pick " << i;
    EXPECT_EQ((*views)[i].anchor_sample,
              cands.candidates[greedy[i]].anchor_sample);
  }
  EXPECT_EQ(stats.refined, 0);
  EXPECT_LT(stats.gain_evaluations,
            static_cast<int>(cands.candidates.size() * greedy.size()));
}

// A synthetic problem without geometry: views at given positions seeing
// given samples head-on; min_views 1, so the instance is set cover.
struct SetCover {
  std::vector<SurfaceSample> samples;
  std::vector<Candidate> candidates;
  std::vector<std::vector<Observation>> seen;

  void AddSamples(int n) {
    for (int i = 0; i < n; ++i) {
      SurfaceSample s;
      s.position = {static_cast<double>(samples.size()), 0, 0};
      samples.push_back(s);
    }
  }
  void AddView(std::vector<int> ids) {
    Candidate c;
    c.pose.position = {10.0 * candidates.size(), 100, 30};
    candidates.push_back(c);
    std::vector<Observation> obs;
    for (int id : ids) obs.push_back({id, 0.0f, 30.0f});
    seen.push_back(obs);
  }
  SelectionProblem Problem() const {
    SelectionProblem p;
    p.samples = samples;
    p.candidates = candidates;
    p.candidate_seen = seen;
    return p;
  }
};

std::vector<int> Range(int a, int b) {
  std::vector<int> r;
  for (int i = a; i < b; ++i) r.push_back(i);
  return r;
}

TEST(SelectForCompleteness, WithinTheGreedyBoundOnKnownOptima) {
  SelectionParams params;
  params.rules.min_views = 1;
  params.target_coverage = 1.0;
  params.refine_rounds = 0;
  NullProgressSink progress;
  {
    // Three disjoint clusters of 10; decoys each cover parts of a cluster.
    // The optimum is the three cluster views; greedy finds exactly them.
    SetCover sc;
    sc.AddSamples(30);
    sc.AddView(Range(0, 6));
    sc.AddView(Range(10, 20));
    sc.AddView(Range(4, 10));
    sc.AddView(Range(0, 10));
    sc.AddView(Range(20, 30));
    sc.AddView(Range(22, 29));
    SelectionStats stats;
    auto views = SelectForCompleteness(sc.Problem(), params, NeverCancelled(),
                                       progress, &stats);
    ASSERT_THAT(views, IsOk());
    EXPECT_EQ(views->size(), 3u);
    EXPECT_TRUE(stats.target_reached);
  }
  {
    // The classic instance that fools greedy: two rows of 7 (the optimum,
    // 2 views) against columns of 8, 4 and 2 samples. Greedy takes the
    // columns: 3 views, within OPT * H(8) = 2 * 2.72.
    SetCover sc;
    sc.AddSamples(14);
    std::vector<int> row_a, row_b;
    for (int i = 0; i < 7; ++i) {
      row_a.push_back(2 * i);
      row_b.push_back(2 * i + 1);
    }
    sc.AddView(row_a);
    sc.AddView(row_b);
    sc.AddView(Range(0, 8));
    sc.AddView(Range(8, 12));
    sc.AddView(Range(12, 14));
    SelectionStats stats;
    auto views = SelectForCompleteness(sc.Problem(), params, NeverCancelled(),
                                       progress, &stats);
    ASSERT_THAT(views, IsOk());
    const double harmonic8 =
        1 + 1.0 / 2 + 1.0 / 3 + 1.0 / 4 + 1.0 / 5 + 1.0 / 6 + 1.0 / 7 + 1.0 / 8;
    EXPECT_LE(static_cast<double>(views->size()), 2 * harmonic8);
    EXPECT_EQ(views->size(), 3u);
    EXPECT_EQ((*views)[0].pose.position, sc.candidates[2].pose.position);
  }
  {
    // Priors count first: a prior view covering the first cluster leaves
    // two picks; max_views caps the picks and reports the target missed.
    SetCover sc;
    sc.AddSamples(30);
    sc.AddView(Range(0, 10));
    sc.AddView(Range(10, 20));
    sc.AddView(Range(20, 30));
    SelectionProblem p = sc.Problem();
    ViewPose prior;
    prior.position = {500, 500, 30};
    p.prior_views = {prior};
    p.prior_seen = {sc.seen[0]};
    SelectionStats stats;
    auto views =
        SelectForCompleteness(p, params, NeverCancelled(), progress, &stats);
    ASSERT_THAT(views, IsOk());
    EXPECT_EQ(views->size(), 2u);
    SelectionParams capped = params;
    capped.max_views = 1;
    SelectionStats capped_stats;
    auto one = SelectForCompleteness(p, capped, NeverCancelled(), progress,
                                     &capped_stats);
    ASSERT_THAT(one, IsOk());
    EXPECT_EQ(one->size(), 1u);
    EXPECT_FALSE(capped_stats.target_reached);
  }
}

TEST(SelectForCompleteness, BaselineRuleExcludesNearbyCandidates) {
  SetCover sc;
  sc.AddSamples(20);
  sc.AddView(Range(0, 12));
  sc.AddView(Range(8, 20));
  // The second view 0.5 m from the first: with a 1 m baseline it may not
  // be picked, so the rest needs the third view.
  sc.candidates[1].pose.position =
      sc.candidates[0].pose.position + Eigen::Vector3d(0.5, 0, 0);
  sc.AddView(Range(10, 20));
  SelectionParams params;
  params.rules.min_views = 1;
  params.target_coverage = 1.0;
  params.refine_rounds = 0;
  NullProgressSink progress;
  auto views = SelectForCompleteness(sc.Problem(), params, NeverCancelled(),
                                     progress, nullptr);
  ASSERT_THAT(views, IsOk());
  ASSERT_EQ(views->size(), 2u);
  EXPECT_EQ((*views)[1].pose.position, sc.candidates[2].pose.position);
}

TEST(SelectForCompleteness, EmptyInputsAndBadArguments) {
  SelectionParams params;
  NullProgressSink progress;
  SelectionProblem empty;
  auto views =
      SelectForCompleteness(empty, params, NeverCancelled(), progress, nullptr);
  // refine_rounds > 0 needs the callbacks even for an empty problem.
  EXPECT_THAT(views, StatusIs(absl::StatusCode::kInvalidArgument,
                              ::testing::HasSubstr("callbacks")));
  params.refine_rounds = 0;
  SelectionStats stats;
  views =
      SelectForCompleteness(empty, params, NeverCancelled(), progress, &stats);
  ASSERT_THAT(views, IsOk());
  EXPECT_TRUE(views->empty());
  EXPECT_TRUE(stats.target_reached);  // nothing to cover

  SetCover sc;
  sc.AddSamples(5);
  sc.AddView(Range(0, 5));
  SelectionProblem p = sc.Problem();
  // No candidates: OK, empty, target not reached.
  SelectionProblem none = p;
  none.candidates = {};
  none.candidate_seen = {};
  SelectionStats none_stats;
  views = SelectForCompleteness(none, params, NeverCancelled(), progress,
                                &none_stats);
  ASSERT_THAT(views, IsOk());
  EXPECT_TRUE(views->empty());
  EXPECT_FALSE(none_stats.target_reached);
  // Observations not parallel to candidates.
  SelectionProblem bad = p;
  bad.candidate_seen = {};
  EXPECT_THAT(
      SelectForCompleteness(bad, params, NeverCancelled(), progress, nullptr),
      StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  // A sample index out of range.
  std::vector<std::vector<Observation>> wrong = {{{7, 0.0f, 30.0f}}};
  bad = p;
  bad.candidate_seen = wrong;
  EXPECT_THAT(
      SelectForCompleteness(bad, params, NeverCancelled(), progress, nullptr),
      StatusIs(absl::StatusCode::kInvalidArgument,
               ::testing::HasSubstr("sample 7")));
  SelectionParams wrong_params = params;
  wrong_params.rules.min_views = 0;
  EXPECT_THAT(SelectForCompleteness(p, wrong_params, NeverCancelled(), progress,
                                    nullptr),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       ::testing::HasSubstr("min_views")));
  wrong_params = params;
  wrong_params.target_coverage = 1.5;
  EXPECT_THAT(SelectForCompleteness(p, wrong_params, NeverCancelled(), progress,
                                    nullptr),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  // Stages 2 and 4 need the callbacks; stage 3 does not.
  EXPECT_THAT(
      AddPrecisionViews(p, {}, params, NeverCancelled(), progress, nullptr),
      StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  EXPECT_THAT(
      SupplementMissed(p, {}, params, NeverCancelled(), progress, nullptr),
      StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
  auto kept =
      RemoveRedundant(p, {}, params, NeverCancelled(), progress, nullptr);
  ASSERT_THAT(kept, IsOk());
  EXPECT_TRUE(kept->empty());
}

TEST(ViewSelection, EveryStageHonoursCancel) {
  auto scene = MakeScene(::vantage::testing::LShapedBuilding(4));
  const Candidates cands = MakeCandidates(scene.get(), 8, 30);
  const SelectionProblem problem = ProblemOf(*scene, cands);
  const SelectionParams params = Params();
  CancelToken cancel;
  cancel.Cancel();
  NullProgressSink progress;
  EXPECT_THAT(SelectForCompleteness(problem, params, cancel, progress, nullptr),
              StatusIs(absl::StatusCode::kCancelled, ::testing::_));
  auto views = SelectForCompleteness(problem, params, NeverCancelled(),
                                     progress, nullptr);
  ASSERT_THAT(views, IsOk());
  ASSERT_FALSE(views->empty());
  SelectionParams strict = params;
  strict.precision_threshold_m = 0;  // every sample is imprecise
  EXPECT_THAT(
      AddPrecisionViews(problem, *views, strict, cancel, progress, nullptr),
      StatusIs(absl::StatusCode::kCancelled, ::testing::_));
  EXPECT_THAT(
      RemoveRedundant(problem, *views, params, cancel, progress, nullptr),
      StatusIs(absl::StatusCode::kCancelled, ::testing::_));
  SelectionProblem few = problem;
  few.candidates = std::span<const Candidate>(cands.candidates).first(3);
  few.candidate_seen =
      std::span<const std::vector<Observation>>(cands.seen).first(3);
  EXPECT_THAT(SupplementMissed(few, {}, params, cancel, progress, nullptr),
              StatusIs(absl::StatusCode::kCancelled, ::testing::_));
}

TEST(RemoveRedundant, DropsOverlappingViewsWithoutLosingCoverage) {
  auto scene = MakeScene(::vantage::testing::LShapedBuilding(3));
  const Candidates cands = MakeCandidates(scene.get(), 5, 30);
  const SelectionProblem problem = ProblemOf(*scene, cands);
  const SelectionParams params = Params();
  NullProgressSink progress;
  auto views = SelectForCompleteness(problem, params, NeverCancelled(),
                                     progress, nullptr);
  ASSERT_THAT(views, IsOk());
  // Pad the network with every 7th unpicked candidate: redundant views.
  std::vector<PlannedView> padded = *views;
  for (size_t k = 0; k < cands.candidates.size(); k += 7) {
    bool far = true;
    for (const auto& v : padded) {
      if ((v.pose.position - cands.candidates[k].pose.position).norm() <
          params.rules.min_baseline_m) {
        far = false;
      }
    }
    if (!far) continue;
    padded.push_back({cands.candidates[k].pose, ViewSource::kNormal,
                      cands.candidates[k].anchor_sample, cands.seen[k]});
  }
  const Recount before = RecountCoverage(*scene, PosesOf(padded), params.rules);
  SelectionStats stats;
  auto kept = RemoveRedundant(problem, padded, params, NeverCancelled(),
                              progress, &stats);
  ASSERT_THAT(kept, IsOk());
  EXPECT_GT(stats.redundant_removed, 0);
  EXPECT_EQ(kept->size() + stats.redundant_removed, padded.size());
  const Recount after = RecountCoverage(*scene, PosesOf(*kept), params.rules);
  EXPECT_GE(after.covered, before.covered);
  for (size_t i = 0; i < scene->samples.size(); ++i) {
    if (scene->samples[i].state == SampleState::kTarget &&
        before.counts[i] >= params.rules.min_views) {
      EXPECT_GE(after.counts[i], params.rules.min_views) << "sample " << i;
    }
  }
  std::printf("[ redundancy ] %zu views -> %zu, covered %d -> %d of %d\n",
              padded.size(), kept->size(), before.covered, after.covered,
              after.targets);
}

TEST(RemoveRedundant, KeepsAViewCoverageNeeds) {
  // Three views cover samples 0..9 (min_views 1); view 1 sees 0..9 too,
  // but view 2 is the only one for 10..12 even though 10 of its 13
  // samples (77 % > 66 %) are seen by others.
  SetCover sc;
  sc.AddSamples(13);
  sc.AddView(Range(0, 10));
  sc.AddView(Range(0, 10));
  sc.AddView(Range(0, 13));
  SelectionParams params;
  params.rules.min_views = 1;
  SelectionProblem problem = sc.Problem();
  std::vector<PlannedView> views;
  for (size_t k = 0; k < sc.candidates.size(); ++k) {
    views.push_back(
        {sc.candidates[k].pose, ViewSource::kNormal, -1, sc.seen[k]});
  }
  SelectionStats stats;
  NullProgressSink progress;
  auto kept = RemoveRedundant(problem, views, params, NeverCancelled(),
                              progress, &stats);
  ASSERT_THAT(kept, IsOk());
  // Views 0 and 1 are both fully overlapped; only one of them can go
  // (with min_views 1 each sample keeps one view). View 2 stays.
  ASSERT_EQ(kept->size(), 1u);
  EXPECT_EQ((*kept)[0].pose.position, sc.candidates[2].pose.position);
  EXPECT_EQ(stats.redundant_removed, 2);
  // With min_views 2 (and no parallax rule) samples 0..9 have three
  // counted views: one of views 0 and 1 may go, then neither view left
  // may (0..9 would drop to one).
  params.rules.min_views = 2;
  params.rules.min_parallax_rad = 0;
  SelectionStats stats2;
  auto kept2 = RemoveRedundant(problem, views, params, NeverCancelled(),
                               progress, &stats2);
  ASSERT_THAT(kept2, IsOk());
  EXPECT_EQ(kept2->size(), 2u);
  EXPECT_EQ(stats2.redundant_removed, 1);
}

TEST(SupplementMissed, AddsAViewForAPatchNoCandidateCovers) {
  auto scene = MakeScene(::vantage::testing::LShapedBuilding(2.5));
  Candidates all = MakeCandidates(scene.get(), 5, 30);
  // The south wall (y = 0, facing -y): drop every candidate that sees any
  // of it, so the selection cannot cover it.
  std::vector<uint8_t> south(scene->samples.size(), 0);
  for (size_t i = 0; i < scene->samples.size(); ++i) {
    const auto& s = scene->samples[i];
    south[i] = s.state == SampleState::kTarget && s.normal.y() < -0.99 &&
               s.position.y() < 0.5;
  }
  Candidates cands;
  for (size_t k = 0; k < all.candidates.size(); ++k) {
    bool sees = false;
    for (const auto& o : all.seen[k]) {
      if (south[o.sample] && o.incidence_rad <= 75 * kDeg) sees = true;
    }
    if (sees) continue;
    cands.candidates.push_back(all.candidates[k]);
    cands.seen.push_back(all.seen[k]);
  }
  const SelectionProblem problem = ProblemOf(*scene, cands);
  SelectionParams params = Params();
  // Refinement could move a pick to see the wall; the point here is a
  // patch that only the supplement reaches.
  params.refine_rounds = 0;
  NullProgressSink progress;
  auto views = SelectForCompleteness(problem, params, NeverCancelled(),
                                     progress, nullptr);
  ASSERT_THAT(views, IsOk());
  const Recount before = RecountCoverage(*scene, PosesOf(*views), params.rules);
  int south_total = 0, south_before = 0;
  for (size_t i = 0; i < south.size(); ++i) {
    if (!south[i]) continue;
    ++south_total;
    if (before.counts[i] > 0) ++south_before;
  }
  ASSERT_GT(south_total, 20);
  EXPECT_EQ(south_before, 0);
  SelectionStats stats;
  auto more = SupplementMissed(problem, *views, params, NeverCancelled(),
                               progress, &stats);
  ASSERT_THAT(more, IsOk());
  EXPECT_GT(stats.supplemented, 0);
  EXPECT_EQ(more->size(), views->size() + stats.supplemented);
  const Recount after = RecountCoverage(*scene, PosesOf(*more), params.rules);
  int south_seen = 0, south_covered = 0;
  for (size_t i = 0; i < south.size(); ++i) {
    if (!south[i]) continue;
    if (after.counts[i] > 0) ++south_seen;
    if (after.counts[i] >= params.rules.min_views) ++south_covered;
  }
  EXPECT_GT(south_covered, south_total / 2);
  EXPECT_GT(after.covered, before.covered);
  for (size_t i = views->size(); i < more->size(); ++i) {
    EXPECT_EQ((*more)[i].source, ViewSource::kSupplement);
  }
  ExpectConstraints(*scene, *more, params.rules);
  std::printf(
      "[ supplement ] +%d views: south wall seen %d, covered %d of "
      "%d; coverage %.3f -> %.3f\n",
      stats.supplemented, south_seen, south_covered, south_total,
      before.coverage(), after.coverage());
}

TEST(AddPrecisionViews, ReduceTheMaxSemiMajorAxis) {
  // A flat roof seen by three views in a row 16 deg apart (just above the
  // parallax bound): its ellipsoids are long along the rays.
  geometry::TriangleMesh box;
  ::vantage::testing::AddPrism(&box, {{0, 0}, {40, 0}, {40, 40}, {0, 40}}, {},
                               0, 10, 2.5);
  auto scene = MakeScene(std::move(box));
  scene->max_distance_m = 40;
  for (auto& s : scene->samples) {
    if (s.normal.z() < 0.99) s.state = SampleState::kComplete;  // roof only
  }
  const Eigen::Vector3d centre(20, 20, 10);
  std::vector<PlannedView> views;
  for (double a : {-16.0, 0.0, 16.0}) {
    const Eigen::Vector3d from =
        centre +
        30 * Eigen::Vector3d(std::sin(a * kDeg), 0, std::cos(a * kDeg));
    const ViewPose pose = LookingAt(centre, from);
    views.push_back({pose, ViewSource::kNormal, -1, scene->See(pose)});
  }
  Candidates none;
  const SelectionProblem problem = ProblemOf(*scene, none);
  SelectionParams params = Params();
  const auto score = [&](std::span<const PlannedView> v) {
    std::vector<ViewPose> poses = PosesOf(v);
    std::vector<std::vector<Observation>> seen;
    for (const auto& p : poses) seen.push_back(scene->See(p));
    return ScoreNetwork(scene->samples, poses, seen, params.rules,
                        scene->camera, params.sigma_px, 1.0);
  };
  const NetworkScore before = score(views);
  ASSERT_GT(before.covered, 10);
  params.precision_threshold_m = 0.6 * before.max_semi_major_m;
  SelectionStats stats;
  NullProgressSink progress;
  auto more = AddPrecisionViews(problem, views, params, NeverCancelled(),
                                progress, &stats);
  ASSERT_THAT(more, IsOk());
  EXPECT_GT(stats.precision_added, 0);
  EXPECT_EQ(more->size(), views.size() + stats.precision_added);
  const NetworkScore after = score(*more);
  EXPECT_LT(after.max_semi_major_m, before.max_semi_major_m);
  EXPECT_GE(after.covered, before.covered);
  for (size_t i = views.size(); i < more->size(); ++i) {
    EXPECT_EQ((*more)[i].source, ViewSource::kPrecision);
    // Within theta_p of the anchor's normal.
    const auto& s = scene->samples[(*more)[i].anchor_sample];
    const Eigen::Vector3d ray = ((*more)[i].pose.position - s.position);
    EXPECT_LE(std::acos(ray.normalized().dot(s.normal)),
              params.theta_p_rad + 1e-9);
    EXPECT_NEAR(ray.norm(), problem.view_distance_m, 1e-9);
  }
  ExpectConstraints(*scene, *more, params.rules);
  std::printf(
      "[ precision ] +%d views: max semi-major %.4f -> %.4f m, "
      "median %.4f -> %.4f m\n",
      stats.precision_added, before.max_semi_major_m, after.max_semi_major_m,
      before.median_semi_major_m, after.median_semi_major_m);
}

TEST(ViewSelection, AllStagesOnTowerAndHall) {
  auto scene = MakeScene(::vantage::testing::TowerAndHall(3));
  scene->max_distance_m = 45;
  const Candidates cands = MakeCandidates(scene.get(), 6, 30);
  const SelectionProblem problem = ProblemOf(*scene, cands);
  const SelectionParams params = Params();
  SelectionStats stats;
  NullProgressSink progress;
  auto views = SelectForCompleteness(problem, params, NeverCancelled(),
                                     progress, &stats);
  ASSERT_THAT(views, IsOk());
  const size_t selected = views->size();
  const double selected_coverage =
      RecountCoverage(*scene, PosesOf(*views), params.rules).coverage();
  EXPECT_TRUE(stats.target_reached);
  views = AddPrecisionViews(problem, *std::move(views), params,
                            NeverCancelled(), progress, &stats);
  ASSERT_THAT(views, IsOk());
  views = RemoveRedundant(problem, *std::move(views), params, NeverCancelled(),
                          progress, &stats);
  ASSERT_THAT(views, IsOk());
  views = SupplementMissed(problem, *std::move(views), params, NeverCancelled(),
                           progress, &stats);
  ASSERT_THAT(views, IsOk());
  const Recount r = RecountCoverage(*scene, PosesOf(*views), params.rules);
  EXPECT_GE(r.coverage(), params.target_coverage);
  ExpectConstraints(*scene, *views, params.rules);
  std::printf(
      "[ tower+hall ] %zu candidates -> %zu selected (coverage "
      "%.3f), +%d precision, -%d redundant, +%d supplement = %zu "
      "views; coverage %.3f of %d targets; %.2f s\n",
      cands.candidates.size(), selected, selected_coverage,
      stats.precision_added, stats.redundant_removed, stats.supplemented,
      views->size(), r.coverage(), r.targets, stats.seconds);
}

}  // namespace
}  // namespace vantage::viewpoints
