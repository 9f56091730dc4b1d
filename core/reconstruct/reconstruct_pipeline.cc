#include "core/reconstruct/reconstruct_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/reconstruct/inflated_model.h"
#include "core/visibility/poisson_disk.h"
#include "core/visibility/ray_caster.h"
#include "core/visibility/view_visibility.h"

namespace vantage::reconstruct {

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double SurfaceArea(const geometry::TriangleMesh& mesh) {
  double a = 0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) a += mesh.Area(t);
  return a;
}

geometry::Aabb BoxOf(const geometry::TriangleMesh& mesh,
                     const std::vector<int>& building_of_triangle,
                     int building) {
  geometry::Aabb box;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (building >= 0 && building_of_triangle[t] != building) continue;
    for (int k = 0; k < 3; ++k) box.Extend(mesh.vertices[mesh.triangles[t][k]]);
  }
  return box;
}

// A stage's end as an event (issue 9: "streamed as events as each stage
// ends"): the progress message and a small JSON document.
void EndStage(ProgressSink& progress, std::string_view stage,
              const nlohmann::json& summary, const std::string& message) {
  progress.Report(stage, 1.0, message);
  progress.Intermediate(StrCat("stage.", stage), summary.dump());
}

nlohmann::json ScoreJson(const NetworkRow& row) {
  return {{"name", row.name},
          {"images", row.images},
          {"coverage", row.score.coverage},
          {"covered", row.score.covered},
          {"targets", row.score.targets},
          {"median_semi_major_m", row.score.median_semi_major_m},
          {"p95_semi_major_m", row.score.p95_semi_major_m},
          {"precise_share", row.score.precise_share},
          {"path_length_m", row.path_length_m}};
}

// Ground positions around the target for drone homes without a takeoff
// param: the target's box grown by the clearance and a margin, its rim
// sampled every 2 m at the ground datum, nearest first.
std::vector<Eigen::Vector3d> GroundRim(const geometry::Aabb& box,
                                       double margin_m, double ground_z,
                                       double x, double y) {
  const double x0 = box.min.x() - margin_m, x1 = box.max.x() + margin_m;
  const double y0 = box.min.y() - margin_m, y1 = box.max.y() + margin_m;
  std::vector<Eigen::Vector3d> out;
  const auto edge = [&](double ax, double ay, double bx, double by) {
    const double len = std::hypot(bx - ax, by - ay);
    const int n = std::max(1, static_cast<int>(len / 2.0));
    for (int i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) / n;
      out.emplace_back(ax + t * (bx - ax), ay + t * (by - ay), ground_z);
    }
  };
  edge(x0, y0, x1, y0);
  edge(x1, y0, x1, y1);
  edge(x1, y1, x0, y1);
  edge(x0, y1, x0, y0);
  std::sort(out.begin(), out.end(),
            [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
              return std::hypot(a.x() - x, a.y() - y) <
                     std::hypot(b.x() - x, b.y() - y);
            });
  if (out.size() > 256) out.resize(256);
  return out;
}

}  // namespace

absl::StatusOr<ReconstructResult> RunReconstruct(
    const ReconstructRequest& request, const CancelToken& cancel,
    ProgressSink& progress) {
  const ReconstructParams& p = request.params;
  RETURN_IF_ERROR(p.Validate());
  if (request.target == nullptr || request.target->mesh.triangles.empty()) {
    return absl::InvalidArgumentError("the target model has no triangles");
  }
  const TargetMesh& target = *request.target;
  const geometry::TriangleMesh& mesh = target.mesh;
  const double d = p.ViewDistanceM();
  ReconstructResult res;
  auto stage = Clock::now();
  const auto end_stage = [&](const char* name) {
    res.stage_seconds.emplace_back(name, Seconds(stage));
    stage = Clock::now();
  };
  const auto cancelled = [&] { return cancel.IsCancelled(); };

  // 1. Surface samples (001 sec. 2.1, 002 sec. 2.1): Poisson disks of about
  // the GSD, coarser when the surface would need more than max_samples.
  progress.Report("samples", 0.0, "sampling the target surface");
  const double area = SurfaceArea(mesh);
  double spacing = p.sample_spacing_m;
  // A maximal Poisson-disk set has about one sample per 0.7-0.9 r^2.
  const double expected = area / (0.75 * spacing * spacing);
  if (expected > p.max_samples) {
    spacing = std::sqrt(area / (0.75 * p.max_samples));
    res.notes.push_back(fmt::format(
        "sample spacing raised from {:.3f} m to {:.3f} m: {:.0f} m^2 of "
        "surface would need about {:.0f} samples (max_samples {})",
        p.sample_spacing_m, spacing, area, expected, p.max_samples));
  }
  visibility::PoissonDiskParams pd;
  pd.spacing_m = spacing;
  pd.seed = p.routing.seed;
  pd.max_samples = static_cast<size_t>(p.max_samples) * 2;
  // Sampling is the stage ("surface_samples" one of its steps).
  StepProgress sampling(progress, "samples", 0.0, 1.0);
  ASSIGN_OR_RETURN(res.samples,
                   visibility::PoissonDiskSample(mesh, pd, cancel, sampling));
  res.sample_spacing_m = spacing;
  for (const auto& s : res.samples) {
    res.downward_samples += s.state == visibility::SampleState::kDownward;
  }
  EndStage(
      progress, "samples",
      {{"samples", res.samples.size()},
       {"spacing_m", spacing},
       {"downward", res.downward_samples},
       {"area_m2", area}},
      StrCat(res.samples.size(), " samples at ", fmt::format("{:.2f}", spacing),
             " m over ", fmt::format("{:.0f}", area), " m^2, ",
             res.downward_samples, " facing down"));
  end_stage("samples");
  if (cancelled()) return absl::CancelledError("cancelled");

  // 2. Candidates along the normals (002 sec. 2.1) and on hemispheres
  // around each building (003 sec. 3.2).
  progress.Report("candidates", 0.0, "placing candidate views");
  ASSIGN_OR_RETURN(const auto caster, visibility::RayCaster::Create(mesh));
  if (cancelled()) return absl::CancelledError("cancelled");
  viewpoints::CandidateParams cp;
  cp.distance_m = d;
  // A ninth of the footprint's short side at d (4 m at d = 36.5 m):
  // neighbouring anchors' images overlap by about 90 %, so every sample has
  // candidates from several directions for the parallax rule. A quarter
  // (9 m) left 5-35 % of the test scenes below three counted views.
  cp.anchor_spacing_m =
      p.anchor_spacing_m > 0
          ? p.anchor_spacing_m
          : std::min(p.camera.FootprintAt(d).x(), p.camera.FootprintAt(d).y()) /
                9.0;
  cp.tilt_rad = p.candidate_tilt_rad;
  cp.hemisphere_rings = p.hemisphere_rings;
  cp.hemisphere_sectors = p.hemisphere_sectors;
  cp.safety_altitude_m = p.safety_altitude_m;
  cp.clearance_m = p.clearance_m;
  cp.gimbal_pitch_min_rad = p.gimbal_pitch_min_rad;
  cp.gimbal_pitch_max_rad = p.gimbal_pitch_max_rad;
  cp.incidence_limit_rad = p.incidence_filter_rad;
  cp.incidence_max_share = p.incidence_filter_share;
  std::vector<viewpoints::Candidate> generated =
      viewpoints::NormalCandidates(res.samples, cp, p.routing.seed);
  if (p.hemisphere_rings > 0) {
    // One hemisphere per building for a handful of them, else one around
    // the whole target (a district's hemisphere per building would dwarf
    // the normal candidates).
    const bool per_building =
        target.building_count > 1 && target.building_count <= 20 &&
        target.building_of_triangle.size() == mesh.triangles.size();
    const int groups = per_building ? target.building_count : 1;
    for (int b = 0; b < groups; ++b) {
      const geometry::Aabb box =
          BoxOf(mesh, target.building_of_triangle, per_building ? b : -1);
      if (box.empty()) continue;
      const auto h = viewpoints::HemisphereCandidates(box, cp);
      generated.insert(generated.end(), h.begin(), h.end());
    }
  }
  res.candidates = static_cast<int>(generated.size());

  // 3. Filters (003 sec. 2.4-2.5, 001 constraints): the pose first (safety
  // altitude, gimbal, clearance), then what it sees (visibility with
  // occlusion, incidence rule).
  const viewpoints::ViewFilter filter(caster.get(), target.ground_z, cp);
  std::vector<viewpoints::Candidate> posed;
  posed.reserve(generated.size());
  for (size_t i = 0; i < generated.size(); ++i) {
    if ((i & 1023) == 0) {
      if (cancelled()) return absl::CancelledError("cancelled");
      progress.Report("candidates", 0.5 * i / generated.size(),
                      "checking candidate poses");
    }
    ++res.filters.considered;
    const viewpoints::ViewVerdict v = filter.CheckPose(generated[i].pose);
    if (v == viewpoints::ViewVerdict::kOk) {
      posed.push_back(generated[i]);
    } else {
      ++res.filters.rejected[static_cast<int>(v)];
    }
  }
  visibility::ViewVisibilityParams vp;
  vp.max_distance_m = d * p.gsd_tolerance;
  vp.min_distance_m = std::min(p.clearance_m, 0.5 * d);
  ASSIGN_OR_RETURN(const auto vis, visibility::ViewVisibility::Create(
                                       *caster, res.samples, p.camera, vp));
  std::vector<visibility::ViewPose> poses;
  poses.reserve(posed.size());
  for (const auto& c : posed) poses.push_back(c.pose);
  visibility::VisibilityStats vstats;
  StepProgress seeing(progress, "candidates", 0.5, 1.0);
  ASSIGN_OR_RETURN(auto posed_seen,
                   vis->SeeAll(poses, cancel, seeing, &vstats));
  res.rays += vstats.rays;
  std::vector<viewpoints::Candidate> candidates;
  std::vector<std::vector<visibility::Observation>> candidate_seen;
  for (size_t i = 0; i < posed.size(); ++i) {
    const viewpoints::ViewVerdict v = filter.CheckObservations(posed_seen[i]);
    if (v != viewpoints::ViewVerdict::kOk) {
      ++res.filters.rejected[static_cast<int>(v)];
      continue;
    }
    ++res.filters.kept;
    candidates.push_back(posed[i]);
    candidate_seen.push_back(std::move(posed_seen[i]));
  }
  posed_seen.clear();

  // Reachable: seen by some admissible candidate within the counting
  // incidence. The others are marked, not dropped (issue 9 stage 1).
  std::vector<uint8_t> reachable(res.samples.size(), 0);
  for (const auto& seen : candidate_seen) {
    for (const auto& o : seen) {
      if (o.incidence_rad <= p.max_incidence_rad) reachable[o.sample] = 1;
    }
  }
  for (size_t i = 0; i < res.samples.size(); ++i) {
    auto& s = res.samples[i];
    if (s.state == visibility::SampleState::kTarget && !reachable[i]) {
      s.state = visibility::SampleState::kUnreachable;
      ++res.unreachable_samples;
    }
  }
  EndStage(progress, "candidates",
           {{"generated", res.candidates},
            {"kept", res.filters.kept},
            {"below_safety_altitude", res.filters.rejected[1]},
            {"too_close", res.filters.rejected[2]},
            {"gimbal_range", res.filters.rejected[3]},
            {"nothing_seen", res.filters.rejected[4]},
            {"incidence", res.filters.rejected[5]},
            {"unreachable_samples", res.unreachable_samples}},
           StrCat(res.filters.kept, " of ", res.candidates,
                  " candidates pass the filters; ", res.unreachable_samples,
                  " samples unreachable"));
  end_stage("candidates");
  if (cancelled()) return absl::CancelledError("cancelled");
  if (candidates.empty()) {
    return absl::FailedPreconditionError(
        "no candidate view passes the filters (safety altitude, clearance, "
        "gimbal range, incidence): relax them or check the model's CRS and "
        "units");
  }

  // 7. A prior flight (001 sec. 2.1): only its incomplete regions are
  // targets; its cameras count towards coverage and precision.
  std::vector<visibility::ViewPose> prior_views;
  std::vector<std::vector<visibility::Observation>> prior_seen;
  if (request.prior.has_value()) {
    progress.Report("prior", 0.0, "analysing the prior flight");
    const PriorFlight& prior = *request.prior;
    if (!prior.dim_points.empty()) {
      viewpoints::CompletenessParams cmp;
      cmp.radius_m = spacing;
      cmp.hole_threshold = p.hole_threshold;
      cmp.curvature_threshold = p.curvature_threshold;
      cmp.max_distance_m = p.prior_max_distance_m;
      cmp.region_link_m = 2.0 * spacing;
      StepProgress analysing(progress, "prior", 0.0, 0.5);
      ASSIGN_OR_RETURN(
          auto c, viewpoints::AnalyzeCompleteness(res.samples, prior.dim_points,
                                                  cmp, cancel, analysing));
      for (size_t i = 0; i < res.samples.size(); ++i) {
        auto& s = res.samples[i];
        if (s.state == visibility::SampleState::kTarget && !c.incomplete[i]) {
          s.state = visibility::SampleState::kComplete;
          ++res.complete_samples;
        }
      }
      res.completeness = std::move(c);
    }
    int rolled = 0;
    for (const auto& cam : prior.cameras) {
      prior_views.push_back({cam.position, cam.heading_rad, cam.pitch_rad});
      rolled += std::abs(cam.roll_rad) > 0.1;
    }
    if (rolled > 0) {
      res.notes.push_back(StrCat(
          rolled,
          " prior cameras have a roll above 6 deg; they are evaluated as "
          "if rolled level (5-DOF poses)"));
    }
    StepProgress seeing_prior(progress, "prior", 0.5, 1.0);
    ASSIGN_OR_RETURN(prior_seen,
                     vis->SeeAll(prior_views, cancel, seeing_prior, &vstats));
    res.rays += vstats.rays;
    res.prior_views = prior_views;
    EndStage(
        progress, "prior",
        {{"dim_points", prior.dim_points.size()},
         {"cameras", prior.cameras.size()},
         {"complete_samples", res.complete_samples},
         {"incomplete_regions",
          res.completeness ? res.completeness->region_count : 0}},
        StrCat(res.complete_samples, " samples complete in the prior flight, ",
               res.completeness ? res.completeness->region_count : 0,
               " incomplete regions"));
    end_stage("prior");
  }
  for (const auto& s : res.samples) {
    res.target_samples += s.state == visibility::SampleState::kTarget;
  }

  // 4-6. Selection for completeness (CELF + refinement), precision views,
  // redundancy filter, supplement.
  viewpoints::SelectionProblem problem;
  problem.samples = res.samples;
  problem.candidates = candidates;
  problem.candidate_seen = candidate_seen;
  problem.prior_views = prior_views;
  problem.prior_seen = prior_seen;
  problem.see = [&vis](const visibility::ViewPose& pose) {
    return vis->See(pose);
  };
  problem.admissible = [&filter](
                           const visibility::ViewPose& pose,
                           std::span<const visibility::Observation> seen) {
    return filter.CheckPose(pose) == viewpoints::ViewVerdict::kOk &&
           filter.CheckObservations(seen) == viewpoints::ViewVerdict::kOk;
  };
  problem.view_distance_m = d;
  problem.camera = p.camera;
  viewpoints::SelectionParams sp;
  sp.rules.min_views = p.min_views;
  sp.rules.max_incidence_rad = p.max_incidence_rad;
  sp.rules.min_parallax_rad = p.min_parallax_rad;
  sp.rules.min_baseline_m = p.min_baseline_m;
  sp.target_coverage = p.target_coverage;
  sp.sigma_px = p.sigma_px;
  sp.precision_threshold_m = p.precision_threshold_gsd * p.gsd_m;
  sp.redundancy_overlap = p.redundancy_overlap;
  sp.max_views = p.max_views;
  sp.sample_spacing_m = spacing;
  ASSIGN_OR_RETURN(res.views,
                   viewpoints::SelectForCompleteness(problem, sp, cancel,
                                                     progress, &res.selection));
  EndStage(progress, "select",
           {{"views", res.views.size()},
            {"refined", res.selection.refined},
            {"gain_evaluations", res.selection.gain_evaluations},
            {"target_reached", res.selection.target_reached}},
           StrCat(res.views.size(), " views for completeness (",
                  res.selection.refined, " refined)"));
  end_stage("select");
  ASSIGN_OR_RETURN(res.views, viewpoints::AddPrecisionViews(
                                  problem, std::move(res.views), sp, cancel,
                                  progress, &res.selection));
  EndStage(
      progress, "precision",
      {{"views", res.views.size()}, {"added", res.selection.precision_added}},
      StrCat(res.selection.precision_added, " views added for precision"));
  end_stage("precision");
  // Supplementing what the removal left uncovered is the end of the
  // "redundancy" stage.
  StepProgress removing(progress, "redundancy", 0.0, 0.8);
  ASSIGN_OR_RETURN(
      res.views, viewpoints::RemoveRedundant(problem, std::move(res.views), sp,
                                             cancel, removing, &res.selection));
  StepProgress supplementing(progress, "redundancy", 0.8, 1.0);
  ASSIGN_OR_RETURN(res.views, viewpoints::SupplementMissed(
                                  problem, std::move(res.views), sp, cancel,
                                  supplementing, &res.selection));
  EndStage(progress, "redundancy",
           {{"views", res.views.size()},
            {"removed", res.selection.redundant_removed},
            {"supplemented", res.selection.supplemented}},
           StrCat(res.selection.redundant_removed, " redundant views removed, ",
                  res.selection.supplemented, " supplemented"));
  end_stage("redundancy");
  if (res.views.empty()) {
    return absl::FailedPreconditionError(
        res.target_samples == 0
            ? "nothing to fly: every reachable sample is already complete"
            : "no view could be selected under the constraints");
  }

  // Scores: ours (with the prior cameras, as the model would be built) and
  // the conventional patterns, by the same rules (coverage_rules.h).
  const auto score =
      [&](const std::vector<visibility::ViewPose>& views,
          const std::vector<std::vector<visibility::Observation>>& seen) {
        return viewpoints::ScoreNetwork(res.samples, views, seen, sp.rules,
                                        p.camera, p.sigma_px,
                                        sp.precision_threshold_m);
      };
  {
    std::vector<visibility::ViewPose> all = prior_views;
    std::vector<std::vector<visibility::Observation>> all_seen = prior_seen;
    for (const auto& v : res.views) {
      all.push_back(v.pose);
      all_seen.push_back(v.seen);
    }
    res.ours.name = "ours";
    res.ours.images = static_cast<int>(res.views.size());
    res.ours.score = score(all, all_seen);
    res.ours.description = StrCat(
        res.views.size(), " views at ", fmt::format("{:.1f}", d), " m (GSD ",
        fmt::format("{:.3f}", p.gsd_m), " m)",
        prior_views.empty() ? "" : StrCat(" + ", prior_views.size(), " prior"));
  }

  // 9. The inflated model every leg avoids. Its voxels are conservative by
  // up to a cell, so it is inflated by a cell less than the clearance the
  // views keep: a view at the clearance stays outside it.
  progress.Report("obstacles", 0.0, "inflating the model by the clearance");
  InflatedModelParams ip;
  ip.clearance_m =
      std::max(0.5 * p.clearance_m, p.clearance_m - p.obstacle_cell_m);
  ip.cell_m = p.obstacle_cell_m;
  ASSIGN_OR_RETURN(const auto inflated, InflatedModel::Build(mesh, ip, cancel));
  res.obstacle_triangles = inflated->triangle_count();
  EndStage(progress, "obstacles",
           {{"voxels", inflated->voxel_count()},
            {"triangles", inflated->triangle_count()},
            {"clearance_m", ip.clearance_m}},
           StrCat(inflated->triangle_count(), " obstacle triangles (",
                  inflated->voxel_count(), " voxels) at ",
                  fmt::format("{:.1f}", ip.clearance_m), " m"));
  end_stage("obstacles");

  const geometry::Aabb model_box = BoxOf(mesh, {}, -1);
  const double rim = p.clearance_m + 2.0 * p.obstacle_cell_m + 2.0;
  const auto plan_fleet =
      [&](const std::vector<visibility::ViewPose>& views,
          const routing::RoutingParams& routing,
          ProgressSink& sink) -> absl::StatusOr<mission::FleetMissions> {
    mission::FleetMissionRequest req;
    req.routing = routing;
    req.flight = p.flight;
    req.deconfliction = p.deconfliction;
    req.ga = p.ga;
    req.detour = p.detour;
    req.obstacles = &inflated->caster();
    req.safety_distance_m = ip.clearance_m;
    req.ground_near = [&](double x, double y) {
      return GroundRim(model_box, rim, target.ground_z, x, y);
    };
    req.crs = request.crs;
    req.to_wgs84 = request.to_wgs84;
    req.heights = request.heights;
    req.grid_north = request.grid_north;
    for (size_t i = 0; i < views.size(); ++i) {
      mission::FleetStop s;
      s.position = views[i].position;
      s.heading_rad = views[i].heading_rad;
      s.gimbal_pitch_rad = views[i].pitch_rad;
      s.source_index = static_cast<int>(i);
      req.stops.push_back(s);
    }
    return mission::PlanFleetMissions(req, cancel, sink);
  };

  // 8. Conventional baselines in the same code path: planned at the same
  // GSD, seen and scored alike, routed by the same fleet.
  if (p.compare_baselines) {
    viewpoints::PatternParams pp;
    pp.gsd_m = p.gsd_m;
    pp.safety_altitude_m = p.safety_altitude_m;
    pp.clearance_m = p.clearance_m;
    const viewpoints::PatternKind kinds[] = {
        viewpoints::PatternKind::kNadirGrid,
        viewpoints::PatternKind::kObliqueFiveDirection,
        viewpoints::PatternKind::kOrbitRings};
    int done = 0;
    for (const auto kind : kinds) {
      progress.Report("baselines", done / 3.0,
                      StrCat("planning ", viewpoints::PatternKindName(kind)));
      absl::StatusOr<viewpoints::Pattern> planned =
          viewpoints::ConventionalPattern(kind, mesh, *caster, target.ground_z,
                                          p.camera, pp);
      if (!planned.ok()) {
        // A comparison must not fail the job: a district's bounding-box
        // grid can exceed the pattern's image cap.
        res.notes.push_back(
            StrCat("the ", viewpoints::PatternKindName(kind),
                   " baseline was not planned: ", planned.status().message()));
        ++done;
        continue;
      }
      const viewpoints::Pattern& pattern = *planned;
      NullProgressSink quiet;
      ASSIGN_OR_RETURN(const auto seen,
                       vis->SeeAll(pattern.views, cancel, quiet, &vstats));
      res.rays += vstats.rays;
      NetworkRow row;
      row.name = viewpoints::PatternKindName(kind);
      row.images = static_cast<int>(pattern.views.size());
      row.score = score(pattern.views, seen);
      row.score.counted_views.clear();  // per-sample lists: ours only
      row.score.semi_major_m.clear();
      row.description = pattern.description;
      // A conventional pattern is flown in its own (serpentine) order, as
      // survey apps fly it: the path is home -> the stations in order ->
      // home, straight legs (every station is above or outside the model,
      // and consecutive ones are neighbours). Flight time from the same
      // flight model's cruise speed and per-photo hover.
      if (!pattern.views.empty()) {
        const Eigen::Vector3d& first = pattern.views.front().position;
        const std::vector<Eigen::Vector3d> homes =
            GroundRim(model_box, rim, target.ground_z, first.x(), first.y());
        const Eigen::Vector3d home =
            homes.empty()
                ? Eigen::Vector3d(first.x(), first.y(), target.ground_z)
                : homes.front();
        double len = (first - home).norm() +
                     (pattern.views.back().position - home).norm();
        for (size_t i = 1; i < pattern.views.size(); ++i) {
          len += (pattern.views[i].position - pattern.views[i - 1].position)
                     .norm();
        }
        row.path_length_m = len;
        row.flight_time_s = len / p.flight.speed_m_s +
                            static_cast<double>(pattern.views.size()) *
                                (p.flight.hover_s + p.flight.capture_s);
      }
      res.baselines.push_back(std::move(row));
      ++done;
    }
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& b : res.baselines) rows.push_back(ScoreJson(b));
    EndStage(progress, "baselines", {{"baselines", rows}},
             StrCat(res.baselines.size(), " conventional patterns scored"));
    end_stage("baselines");
  }

  // Routing of ours over the fleet (002 sec. 2.3).
  progress.Report("route", 0.0,
                  StrCat("routing ", res.views.size(), " views over ",
                         p.routing.uav_count, " drone(s)"));
  std::vector<visibility::ViewPose> flown;
  for (const auto& v : res.views) flown.push_back(v.pose);
  ASSIGN_OR_RETURN(res.fleet, plan_fleet(flown, p.routing, progress));
  res.ours.path_length_m = res.fleet.total_length_m;
  res.ours.flight_time_s = res.fleet.makespan_s;
  // The route stage's end event, reported as the end of "mission", the
  // stage PlanFleetMissions ended in: stages only move forward.
  progress.Report(
      "mission", 1.0,
      StrCat(res.fleet.missions.size(), " mission(s), ",
             fmt::format("{:.0f}", res.fleet.total_length_m), " m, ",
             "makespan ", fmt::format("{:.0f}", res.fleet.makespan_s), " s"));
  progress.Intermediate("stage.route", ScoreJson(res.ours).dump());
  end_stage("route");
  // The fleet's own notes (homes, parts) stay in the fleet summary.
  return res;
}

}  // namespace vantage::reconstruct
