# The repair pipeline: core stages + the PCL adapter.
add_library(vantage_repair STATIC repair_pipeline.cc rois_geojson.cc scene_surface.cc height_field.cc point_normals.cc
  obstacle_scene.cc tiling.cc)
target_include_directories(vantage_repair PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vantage_repair PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_repair PUBLIC vantage_core vantage_pcl vantage_ompl PRIVATE nlohmann_json::nlohmann_json)
