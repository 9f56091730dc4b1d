#include "server/pipelines/fleet_output.h"

#include <cmath>

#include "core/mission/mission_io.h"

namespace vantage::server {

void FleetSummaryToProto(const mission::FleetMissions& fm,
                         const std::string& planning_crs,
                         v1::FleetSummary* out) {
  out->set_uav_count(static_cast<int32_t>(fm.drones.size()));
  for (size_t k = 0; k < fm.drones.size(); ++k) {
    const mission::DroneReport& d = fm.drones[k];
    v1::DroneRoute* p = out->add_drones();
    p->set_uav_index(d.uav_index);
    p->set_waypoint_count(d.waypoint_count);
    p->set_length_m(d.length_m);
    p->set_flight_time_s(d.flight_time_s);
    p->set_sortie_count(d.sortie_count);
    for (const double l : d.sortie_length_m) p->add_sortie_length_m(l);
    if (std::isfinite(d.range_m)) p->set_range_m(d.range_m);
    for (const auto& s : d.separation) {
      v1::PairSeparation* q = p->add_separation();
      q->set_other_uav(s.other_uav);
      q->set_min_distance_m(s.min_distance_m);
      q->set_at_time_s(s.at_time_s);
      q->set_before_deconfliction_m(s.before_deconfliction_m);
    }
    if (k < fm.missions.size()) {
      const Eigen::Vector3d& h = fm.missions[k].home.position;
      p->mutable_home()->set_x(h.x());
      p->mutable_home()->set_y(h.y());
      p->mutable_home()->set_z(h.z());
    }
  }
  out->set_total_length_m(fm.total_length_m);
  out->set_makespan_s(fm.makespan_s);
  if (std::isfinite(fm.min_separation_m))
    out->set_min_separation_m(fm.min_separation_m);
  if (std::isfinite(fm.min_separation_before_m))
    out->set_min_separation_before_m(fm.min_separation_before_m);
  out->set_planning_crs(planning_crs);
  out->set_objective(fm.plan.objective);
  out->set_detoured_legs(fm.colliding_legs);
  out->set_legs_queried(fm.obstacle_stats.legs_queried);
  out->set_detours_computed(fm.obstacle_stats.detours);
  out->set_hold_added_s(fm.hold_added_s);
  out->set_separated(fm.separated);
  for (const auto& n : fm.notes) out->add_notes(n);
  out->set_solver_rounds(fm.solver_rounds);
}

absl::Status AddMissionArtifacts(const mission::FleetMissions& fm,
                                 JobOutput* out) {
  for (const mission::Mission& m : fm.missions) {
    out->artifacts.push_back({MissionArtifactName(m.uav_index),
                              "application/json", mission::MissionToJson(m)});
  }
  out->result.set_mission_count(static_cast<int32_t>(fm.missions.size()));
  return absl::OkStatus();
}

}  // namespace vantage::server
