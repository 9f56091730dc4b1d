# vantage_common: the small helpers every module may use (strings, status
# macros, cancel/progress contracts). Its own target so that storage/ and
# server-side tools can use them without linking the geometry stack.
add_library(vantage_common STATIC
  common/strings.cc
)
target_include_directories(vantage_common PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vantage_common PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_common PUBLIC absl::status absl::statusor absl::strings fmt::fmt)

# vantage_core: geometry, io, routing, mission. No gRPC, protobuf or SQLite
# here (see DEVELOPERS.md).
add_library(vantage_core STATIC
  common/params.cc
  io/line_reader.cc
  io/waypoints_io.cc
  io/kml_waypoints.cc
  io/scene_format.cc
  io/las_reader.cc
  io/laz_decoder.cc
  io/laz_items.cc
  io/laz_items14.cc
  io/cityjson_reader.cc
  io/obj_reader.cc
  io/off_reader.cc
  geometry/sampling.cc
  geometry/polygon.cc
  detect/cell_mask.cc
  detect/error_detection.cc
  detect/roi_clustering.cc
  viewpoints/camera.cc
  viewpoints/nadir_network.cc
  viewpoints/inclined_roofs.cc
  viewpoints/densify.cc
  visibility/surface_samples.cc
  visibility/ray_caster.cc
  visibility/visibility_rate.cc
  visibility/camera_frame.cc
  visibility/poisson_disk.cc
  visibility/view_visibility.cc
  viewpoints/candidates.cc
  viewpoints/coverage_rules.cc
  viewpoints/precision.cc
  viewpoints/view_selection.cc
  viewpoints/conventional_patterns.cc
  viewpoints/completeness.cc
  io/camera_poses.cc
  geometry/triangulate.cc
  geo/crs_transformer.cc
  geo/geodesy.cc
  geo/planning_frame.cc
  routing/cost_model.cc
  routing/tsp_solver.cc
  routing/tour_local_search.cc
  routing/route_planner.cc
  routing/ga_solver.cc
  routing/fleet.cc
  routing/fleet_solution.cc
  routing/fleet_split.cc
  routing/fleet_search.cc
  routing/aco_solver.cc
  routing/obstacle_avoidance.cc
  routing/flight_model.cc
  routing/obstacle_cost.cc
  routing/deconfliction.cc
  mission/mission.cc
  mission/mission_io.cc
  mission/fleet_missions.cc
  mission/formats/common.cc
  mission/formats/mavlink_items.cc
  mission/formats/qgc_plan.cc
  mission/formats/mavlink_wpl.cc
  mission/formats/dji_wpml.cc
  mission/formats/litchi_csv.cc
  mission/formats/import.cc
)
target_include_directories(vantage_core PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vantage_core PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_core
  PUBLIC vantage_common Eigen3::Eigen absl::status absl::statusor fmt::fmt
  PRIVATE PROJ::proj nlohmann_json::nlohmann_json embree libzip::zip EXPAT::EXPAT)
