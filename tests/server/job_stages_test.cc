// Every job type, run on small inputs through its registered pipeline:
// each stage it reports is in its kind's stage list, in the list's order
// (docs/job-types.md), so Progress.overall moves forward over the list.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include "core/common/cancel.h"
#include "core/common/progress.h"
#include "server/pipelines/registry.h"

namespace vantage::server {
namespace {

std::string Shared(const std::string& rel) {
  return std::string(VANTAGE_SHARED_DATA) + "/" + rel;
}

struct Report {
  std::string stage;
  double fraction;
  std::string message;
  std::chrono::steady_clock::time_point at;
};

class RecordingSink final : public ProgressSink {
 public:
  void Report(std::string_view stage, double fraction,
              std::string_view message) override {
    reports.push_back({std::string(stage), fraction, std::string(message),
                       std::chrono::steady_clock::now()});
  }
  std::vector<struct Report> reports;
};

struct Scene {
  storage::SceneKind kind;
  std::string format;
  std::string crs;
  std::string path;
};

// Runs `kind` on `scenes` (in role order) with `params_json`; the reports.
std::vector<Report> RunKind(const JobKind& kind,
                            const std::vector<Scene>& scenes,
                            const std::string& params_json) {
  storage::JobRecord job;
  job.id = "job-stages";
  job.type = kind.name;
  job.params_json = params_json;
  JobInput in;
  in.job = &job;
  for (size_t i = 0; i < scenes.size(); ++i) {
    storage::SceneRecord r;
    r.id = "scn-" + std::to_string(i);
    r.kind = scenes[i].kind;
    r.format = scenes[i].format;
    r.crs = scenes[i].crs;
    in.scenes.push_back(r);
    in.payload_paths.push_back(scenes[i].path);
    job.scene_ids.push_back(r.id);
  }
  RecordingSink sink;
  const auto t0 = std::chrono::steady_clock::now();
  const auto out = kind.run(in, NeverCancelled(), sink);
  const auto t1 = std::chrono::steady_clock::now();
  EXPECT_TRUE(out.ok()) << kind.name << " " << params_json << ": "
                        << out.status();
  // Seconds per stage (from its first report to the next stage's), for
  // the weights in the kind's stage list.
  std::cout << kind.name << " " << params_json << ":";
  for (size_t i = 0; i < sink.reports.size(); ++i) {
    if (i > 0 && sink.reports[i].stage == sink.reports[i - 1].stage) continue;
    size_t j = i + 1;
    while (j < sink.reports.size() &&
           sink.reports[j].stage == sink.reports[i].stage)
      ++j;
    const auto end = j < sink.reports.size() ? sink.reports[j].at : t1;
    std::cout
        << " " << sink.reports[i].stage << " "
        << std::chrono::duration<double>(end - sink.reports[i].at).count();
  }
  std::cout << " (total " << std::chrono::duration<double>(t1 - t0).count()
            << " s)\n";
  return sink.reports;
}

// Each report's stage is one of the kind's, never before the one reported
// before it.
void ExpectStagesInOrder(const JobKind& kind,
                         const std::vector<Report>& reports) {
  ASSERT_FALSE(reports.empty());
  size_t last = 0;
  std::string trail;
  for (const auto& r : reports) {
    trail += r.stage + " ";
    size_t at = kind.stages.size();
    for (size_t i = 0; i < kind.stages.size(); ++i) {
      if (kind.stages[i].name == r.stage) at = i;
    }
    ASSERT_LT(at, kind.stages.size())
        << kind.name << " reports stage '" << r.stage << "' (" << r.message
        << "), not in its list; so far: " << trail;
    EXPECT_GE(at, last) << kind.name << " reports '" << r.stage << "' ("
                        << r.message << ") after '" << kind.stages[last].name
                        << "': " << trail;
    last = std::max(last, at);
    EXPECT_GE(r.fraction, 0.0);
    EXPECT_LE(r.fraction, 1.0);
  }
}

const JobKind& Kind(v1::JobType type) { return **FindJobKind(type); }

const Scene kWaypoints{
    storage::SceneKind::kWaypoints, "csv", "EPSG:7415",
    std::string(VANTAGE_SOURCE_DIR) + "/data/demo/delft_roof_waypoints.csv"};
const Scene kAhn3{storage::SceneKind::kPointCloud, "las", "EPSG:28992",
                  Shared("ahn3-delft/ahn3_crop_84880_447480_100m.las")};
const Scene kDelftModel{storage::SceneKind::kCityModel, "cityjson", "EPSG:7415",
                        Shared("ahn3-delft/delft_lod1.city.json")};

TEST(JobStages, RouteOneDroneAFleetAroundObstaclesAndTheBaselines) {
  const JobKind& k = Kind(v1::JOB_TYPE_ROUTE);
  ExpectStagesInOrder(k, RunKind(k, {kWaypoints}, R"({"time_budget_s": 0.3})"));
  ExpectStagesInOrder(k, RunKind(k, {kWaypoints, kAhn3},
                                 R"({"time_budget_s": 0.5, "uav_count": 3,
                     "deconfliction": "DECONFLICTION_COMBINED"})"));
  ExpectStagesInOrder(
      k, RunKind(k, {kWaypoints},
                 R"({"solver": "SOLVER_GA", "ga_time_budget_s": 0.3,
                     "ga_generations": 50, "uav_count": 2})"));
  ExpectStagesInOrder(
      k, RunKind(k, {kWaypoints},
                 R"({"solver": "SOLVER_ACO", "time_budget_s": 0.3})"));
}

TEST(JobStages, RepairOfTheDelftSample) {
  const JobKind& k = Kind(v1::JOB_TYPE_REPAIR);
  ExpectStagesInOrder(k, RunKind(k, {kDelftModel, kAhn3},
                                 R"({"time_budget_s": 0.5, "uav_count": 2})"));
}

TEST(JobStages, ReconstructOfABagBlock) {
  const JobKind& k = Kind(v1::JOB_TYPE_RECONSTRUCT);
  const Scene bag{storage::SceneKind::kCityModel, "cityjson", "EPSG:7415",
                  Shared("lod2/multi_lod_3dbag.city.json")};
  ExpectStagesInOrder(k, RunKind(k, {bag},
                                 R"({"gsd_m": 0.02, "sample_spacing_m": 1.5,
                     "time_budget_s": 0.3, "uav_count": 2})"));
}

TEST(JobStages, EveryKindListsItsStagesOnceWithPositiveWeights) {
  std::vector<const JobKind*> kinds;
  for (const auto& k : JobKinds()) kinds.push_back(&k);
  for (const auto& k : InternalJobKinds()) kinds.push_back(&k);
  for (const JobKind* k : kinds) {
    ASSERT_FALSE(k->stages.empty()) << k->name;
    std::set<std::string> names;
    for (const auto& s : k->stages) {
      EXPECT_TRUE(names.insert(s.name).second) << k->name << " " << s.name;
      EXPECT_GT(s.weight, 0) << k->name << " " << s.name;
    }
  }
}

}  // namespace
}  // namespace vantage::server
