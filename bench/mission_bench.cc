// Mission export speed (issue 8: "a mission with 2,000 waypoints exports in
// under a second"): builds a 2,000-waypoint, two-sortie mission over Delft
// (EPSG:7415, so every height reference and true heading is filled) and
// times ExportMission for every format, best of a few runs. Formats whose
// exporter is not built in (Unimplemented) are listed as skipped.

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <random>

#include "core/mission/mission.h"
#include "core/mission/mission_io.h"

namespace {

using namespace vantage;
using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 2000;
  const int runs = 5;
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(0, 1000);
  std::vector<io::Waypoint> wps(static_cast<size_t>(n));
  for (auto& w : wps) {
    w.position = {84500 + u(rng), 446500 + u(rng), 20 + u(rng) * 0.03};
    w.gimbal_pitch_rad = -1.2;
  }
  std::vector<std::vector<int>> sorties(2);
  for (int i = 0; i < n; ++i) sorties[i < n / 2 ? 0 : 1].push_back(i);

  const auto t0 = Clock::now();
  auto to_wgs84 = geo::CrsTransformer::ToWgs84("EPSG:7415");
  if (!to_wgs84.ok()) {
    fmt::print(stderr, "{}\n", to_wgs84.status().ToString());
    return 1;
  }
  mission::FinalizeOptions f;
  f.cruise_speed_m_s = 8;
  auto m = mission::BuildFleetMission(wps, sorties,
                                      Eigen::Vector3d(84400, 446400, 0),
                                      "EPSG:7415", to_wgs84->get(), f);
  if (!m.ok()) {
    fmt::print(stderr, "{}\n", m.status().ToString());
    return 1;
  }
  const double build_ms = Ms(Clock::now() - t0);
  fmt::print("mission: {} waypoints ({} survey, {} sorties), EPSG:7415\n",
             m->waypoints.size(), n, m->sortie_count);
  fmt::print("BuildFleetMission (WGS84, heights, true north): {:.1f} ms\n\n",
             build_ms);
  fmt::print("{:<12} {:>6} {:>12} {:>10}  {}\n", "format", "files", "bytes",
             "best ms", "");
  bool slow = false;
  for (const mission::MissionFormat format : mission::kAllMissionFormats) {
    const std::string_view name = mission::MissionFormatName(format);
    double best = 1e300;
    size_t files = 0, bytes = 0;
    bool skipped = false;
    for (int r = 0; r < runs; ++r) {
      const auto s = Clock::now();
      auto out = mission::ExportMission(*m, format);
      const double ms = Ms(Clock::now() - s);
      if (absl::IsUnimplemented(out.status())) {
        skipped = true;
        break;
      }
      if (!out.ok()) {
        fmt::print(stderr, "{}: {}\n", name, out.status().ToString());
        return 1;
      }
      best = std::min(best, ms);
      files = out->size();
      bytes = 0;
      for (const auto& file : *out) bytes += file.data.size();
    }
    if (skipped) {
      fmt::print(
          "{:<12} {:>6} {:>12} {:>10}  skipped (exporter not built "
          "in)\n",
          name, "-", "-", "-");
      continue;
    }
    slow |= best >= 1000;
    fmt::print("{:<12} {:>6} {:>12} {:>10.2f}  {}\n", name, files, bytes, best,
               best < 1000 ? "ok (< 1 s)" : "SLOW (>= 1 s)");
  }
  return slow ? 2 : 0;
}
