// The reconstruct pipeline end to end (issue 9), two tables:
//
//   reconstruct_bench scenes [--gsd M] [--spacing M] [--budget S]
//     ours vs the three conventional patterns on every test scene: the
//     generated L-shape, courtyard, overhang and tower+hall buildings and
//     the real LoD2 models of ../shared/data/lod2 (coverage by >= 3
//     counted views within 75 deg, images, flown path, predicted
//     precision).
//   reconstruct_bench sizes [--triangles 10000,100000,1000000]
//     per-stage seconds and resident memory for generated meshes of about
//     those triangle counts (the same courtyard block, finer meshes).
//
// Plain main printing markdown (like bench/tsplib_gap.cc). Run on an idle
// core: `taskset -c 1 build/bench/reconstruct_bench scenes`.

#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "core/common/cancel.h"
#include "core/common/progress.h"
#include "core/reconstruct/reconstruct_pipeline.h"
#include "core/reconstruct/target_mesh.h"
#include "tests/support/test_buildings.h"

namespace {

using vantage::reconstruct::ReconstructParams;
using vantage::reconstruct::ReconstructRequest;
using vantage::reconstruct::ReconstructResult;
using vantage::reconstruct::TargetMesh;

// Resident and peak resident set, MiB (/proc/self/status).
std::pair<double, double> Memory() {
  std::ifstream in("/proc/self/status");
  std::string line;
  double rss = 0, hwm = 0;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) rss = std::stod(line.substr(6)) / 1024;
    if (line.rfind("VmHWM:", 0) == 0) hwm = std::stod(line.substr(6)) / 1024;
  }
  return {rss, hwm};
}

// Records the resident memory when each stage ends (its "stage.*" event).
class MemorySink : public vantage::ProgressSink {
 public:
  void Report(std::string_view, double, std::string_view) override {}
  void Intermediate(std::string_view name, std::string_view) override {
    if (name.rfind("stage.", 0) == 0) {
      memory_[std::string(name.substr(6))] = Memory();
    }
  }
  std::map<std::string, std::pair<double, double>> memory_;
};

TargetMesh FromMesh(vantage::geometry::TriangleMesh m) {
  TargetMesh t;
  t.mesh = std::move(m);
  t.ground_z = 0;
  t.building_count = 1;
  return t;
}

struct Scene {
  std::string name;
  TargetMesh target;
};

std::vector<Scene> Scenes() {
  namespace vt = vantage::testing;
  std::vector<Scene> out;
  out.push_back({"L-shape", FromMesh(vt::LShapedBuilding())});
  out.push_back({"courtyard", FromMesh(vt::CourtyardBuilding())});
  out.push_back({"overhang", FromMesh(vt::OverhangBuilding())});
  out.push_back({"tower+hall", FromMesh(vt::TowerAndHall())});
  const std::string dir = std::string(VANTAGE_SHARED_DATA) + "/lod2/";
  const std::pair<const char*, const char*> files[] = {
      {"Zurich", "zurich_subset_lod2.city.json"},
      {"Den Haag", "denhaag_subset_lod2.city.json"},
      {"3D BAG (multi-LoD)", "multi_lod_3dbag.city.json"},
      {"Rotterdam", "rotterdam_subset_lod2.city.json"},
      {"3D BAG Delft", "3dbag_delft_small.city.jsonl"}};
  for (const auto& [name, file] : files) {
    const std::string path = dir + file;
    const std::string format =
        std::string(file).ends_with(".jsonl") ? "cityjsonseq" : "cityjson";
    auto t = vantage::reconstruct::LoadTargetMesh(path, format, {},
                                                  vantage::NeverCancelled());
    if (!t.ok()) {
      std::fprintf(stderr, "%s: %s\n", file,
                   std::string(t.status().message()).c_str());
      continue;
    }
    out.push_back({name, std::move(*t)});
  }
  return out;
}

absl::StatusOr<ReconstructResult> Run(const TargetMesh& t,
                                      const ReconstructParams& p,
                                      vantage::ProgressSink& sink) {
  ReconstructRequest req;
  req.target = &t;
  req.params = p;
  req.crs = "LOCAL";  // metrics only: no WGS84 output
  return vantage::reconstruct::RunReconstruct(req, vantage::NeverCancelled(),
                                              sink);
}

double Arg(int argc, char** argv, const char* name, double fallback) {
  for (int i = 2; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], name) == 0) return std::stod(argv[i + 1]);
  }
  return fallback;
}

int ScenesTable(int argc, char** argv) {
  ReconstructParams p;
  p.gsd_m = Arg(argc, argv, "--gsd", 0.01);
  p.sample_spacing_m = Arg(argc, argv, "--spacing", 0.5);
  p.routing.time_budget_s = Arg(argc, argv, "--budget", 2.0);
  p.anchor_spacing_m = Arg(argc, argv, "--anchor", 0.0);
  p.candidate_tilt_rad =
      Arg(argc, argv, "--tilt", 30.0) * vantage::params::kDegToRad;
  p.incidence_filter_share = Arg(argc, argv, "--share", 0.5);
  const bool verbose = Arg(argc, argv, "--verbose", 0) != 0;
  fmt::print(
      "GSD {:.3f} m (d = {:.1f} m), sample spacing {:.2f} m, min_views {}, "
      "incidence <= 75 deg, parallax >= 15 deg\n\n",
      p.gsd_m, p.ViewDistanceM(), p.sample_spacing_m, p.min_views);
  fmt::print(
      "| scene | triangles | targets | network | images | coverage % | "
      "path m | median m95 (mm) | p95 m95 (mm) | images vs oblique | "
      "time s |\n|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const auto& scene : Scenes()) {
    vantage::NullProgressSink quiet;
    const auto t0 = std::chrono::steady_clock::now();
    auto r = Run(scene.target, p, quiet);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count();
    if (!r.ok()) {
      fmt::print("| {} | {} | - | failed: {} |\n", scene.name,
                 scene.target.mesh.triangles.size(), r.status().message());
      continue;
    }
    int oblique = 0;
    for (const auto& b : r->baselines) {
      if (b.name == "oblique_five") oblique = b.images;
    }
    const auto row = [&](const vantage::reconstruct::NetworkRow& n,
                         bool first) {
      fmt::print(
          "| {} | {} | {} | {} | {} | {:.1f} | {:.0f} | {:.1f} | {:.1f} | {} "
          "| {} |\n",
          first ? scene.name : "",
          first ? std::to_string(scene.target.mesh.triangles.size()) : "",
          first ? std::to_string(r->target_samples) : "", n.name, n.images,
          100 * n.score.coverage, n.path_length_m,
          1000 * n.score.median_semi_major_m, 1000 * n.score.p95_semi_major_m,
          first && oblique > 0
              ? fmt::format("{:.2f}", static_cast<double>(n.images) / oblique)
              : "",
          first ? fmt::format("{:.1f}", secs) : "");
    };
    row(r->ours, true);
    for (const auto& b : r->baselines) row(b, false);
    if (verbose) {
      const auto& st = r->selection;
      std::fprintf(
          stderr,
          "  %s: samples %zu targets %d down %d unreachable %d "
          "candidates %d kept %lld | picked %d refined %d reached %d "
          "precision %d redundant %d supplemented %d rej %lld %lld %lld %lld "
          "%lld\n",
          scene.name.c_str(), r->samples.size(), r->target_samples,
          r->downward_samples, r->unreachable_samples, r->candidates,
          static_cast<long long>(r->filters.kept), st.picked, st.refined,
          st.target_reached, st.precision_added, st.redundant_removed,
          st.supplemented, (long long)r->filters.rejected[1],
          (long long)r->filters.rejected[2], (long long)r->filters.rejected[3],
          (long long)r->filters.rejected[4], (long long)r->filters.rejected[5]);
    }
    std::fflush(stdout);
  }
  return 0;
}

int SizesTable(int argc, char** argv) {
  std::vector<double> sizes = {1e4, 1e5, 1e6};
  for (int i = 2; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--triangles") == 0) {
      sizes.clear();
      std::string s = argv[i + 1];
      size_t pos = 0;
      while (pos < s.size()) {
        const size_t comma = s.find(',', pos);
        sizes.push_back(std::stod(s.substr(pos, comma - pos)));
        pos = comma == std::string::npos ? s.size() : comma + 1;
      }
    }
  }
  ReconstructParams p;
  p.gsd_m = Arg(argc, argv, "--gsd", 0.01);
  p.sample_spacing_m = Arg(argc, argv, "--spacing", 0.5);
  p.routing.time_budget_s = Arg(argc, argv, "--budget", 2.0);
  p.compare_baselines = Arg(argc, argv, "--baselines", 1) != 0;
  fmt::print(
      "| triangles | samples | stage | seconds | RSS MiB | peak MiB |\n"
      "|---:|---:|---|---:|---:|---:|\n");
  for (const double want : sizes) {
    // The courtyard block's surface is about 5,700 m^2; triangles of edge
    // e number about 2 area / (e^2 / 2) ... find e by halving.
    double edge = 8.0;
    vantage::geometry::TriangleMesh mesh;
    for (int k = 0; k < 30; ++k) {
      mesh = vantage::testing::CourtyardBuilding(edge);
      if (static_cast<double>(mesh.triangles.size()) >= want) break;
      edge *= 0.8;
    }
    const TargetMesh t = FromMesh(std::move(mesh));
    MemorySink sink;
    auto r = Run(t, p, sink);
    if (!r.ok()) {
      fmt::print("| {} | - | failed: {} |\n", t.mesh.triangles.size(),
                 r.status().message());
      continue;
    }
    bool first = true;
    for (const auto& [stage, secs] : r->stage_seconds) {
      const auto m = sink.memory_.count(stage) ? sink.memory_[stage]
                                               : std::pair<double, double>();
      fmt::print("| {} | {} | {} | {:.2f} | {:.0f} | {:.0f} |\n",
                 first ? std::to_string(t.mesh.triangles.size()) : "",
                 first ? std::to_string(r->samples.size()) : "", stage, secs,
                 m.first, m.second);
      first = false;
    }
    fmt::print("| | | rays cast | {} | | |\n", r->rays);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "scenes";
  if (mode == "scenes") return ScenesTable(argc, argv);
  if (mode == "sizes") return SizesTable(argc, argv);
  std::fprintf(stderr, "usage: reconstruct_bench scenes|sizes [options]\n");
  return 2;
}
