#include "core/reconstruct/reconstruct_output.h"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

namespace vantage::reconstruct {

namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

nlohmann::json PoseJson(const visibility::ViewPose& p) {
  double h = std::fmod(p.heading_rad * kRadToDeg, 360.0);
  if (h < 0) h += 360.0;
  return {{"x", p.position.x()},
          {"y", p.position.y()},
          {"z", p.position.z()},
          {"heading_deg", h},
          {"gimbal_pitch_deg", p.pitch_rad * kRadToDeg}};
}

}  // namespace

const char* ViewSourceName(viewpoints::ViewSource s) {
  switch (s) {
    case viewpoints::ViewSource::kNormal:
      return "normal";
    case viewpoints::ViewSource::kHemisphere:
      return "hemisphere";
    case viewpoints::ViewSource::kPrecision:
      return "precision";
    case viewpoints::ViewSource::kSupplement:
      return "supplement";
    case viewpoints::ViewSource::kPrior:
      return "prior";
    case viewpoints::ViewSource::kPattern:
      return "pattern";
  }
  return "unknown";
}

const char* SampleStateName(visibility::SampleState s) {
  switch (s) {
    case visibility::SampleState::kTarget:
      return "target";
    case visibility::SampleState::kDownward:
      return "downward";
    case visibility::SampleState::kUnreachable:
      return "unreachable";
    case visibility::SampleState::kComplete:
      return "complete";
  }
  return "unknown";
}

std::string ViewsJson(const ReconstructResult& r, const std::string& crs) {
  // Which drone flies each view, and when in its mission.
  std::vector<int> uav(r.views.size(), -1), order(r.views.size(), -1);
  for (size_t k = 0; k < r.fleet.missions.size(); ++k) {
    int n = 0;
    for (const auto& w : r.fleet.missions[k].waypoints) {
      if (w.source_index < 0 ||
          static_cast<size_t>(w.source_index) >= r.views.size())
        continue;
      uav[w.source_index] = static_cast<int>(k);
      order[w.source_index] = n++;
    }
  }
  nlohmann::json views = nlohmann::json::array();
  for (size_t i = 0; i < r.views.size(); ++i) {
    const auto& v = r.views[i];
    nlohmann::json j = PoseJson(v.pose);
    j["index"] = i;
    j["source"] = ViewSourceName(v.source);
    j["anchor_sample"] = v.anchor_sample;
    j["uav"] = uav[i];
    j["order"] = order[i];
    std::vector<int32_t> seen;
    seen.reserve(v.seen.size());
    for (const auto& o : v.seen) seen.push_back(o.sample);
    j["seen"] = std::move(seen);
    views.push_back(std::move(j));
  }
  nlohmann::json prior = nlohmann::json::array();
  for (const auto& p : r.prior_views) prior.push_back(PoseJson(p));
  nlohmann::json doc = {{"crs", crs}, {"views", views}, {"prior_views", prior}};
  return doc.dump();
}

std::string SamplesCsv(const ReconstructResult& r) {
  std::string out =
      "index,x,y,z,nx,ny,nz,facet,state,counted_views,semi_major_m\n";
  const auto& counted = r.ours.score.counted_views;
  const auto& axis = r.ours.score.semi_major_m;
  out.reserve(out.size() + r.samples.size() * 96);
  for (size_t i = 0; i < r.samples.size(); ++i) {
    const auto& s = r.samples[i];
    const int c = i < counted.size() ? counted[i] : 0;
    const float a = i < axis.size() ? axis[i] : NAN;
    out += fmt::format("{},{:.3f},{:.3f},{:.3f},{:.4f},{:.4f},{:.4f},{},{},{},",
                       i, s.position.x(), s.position.y(), s.position.z(),
                       s.normal.x(), s.normal.y(), s.normal.z(), s.facet,
                       SampleStateName(s.state), c);
    if (std::isfinite(a)) out += fmt::format("{:.5f}", a);
    out += '\n';
  }
  return out;
}

}  // namespace vantage::reconstruct
