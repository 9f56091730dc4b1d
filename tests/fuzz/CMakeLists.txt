# libFuzzer targets (docs/fuzzing.md), configured only with -DVANTAGE_FUZZ=ON
# in a clang build dir (scripts/fuzz sets up build-fuzz). The top level adds
# -fsanitize=fuzzer-no-link,address,undefined to every library; the targets
# here link the libFuzzer driver as well.
#
# Light targets link vantage_fuzz_readers: only the core sources the
# readers need (the full vantage_core is ~70 translation units, the readers
# ~30), so that the smoke run in `make test` builds in minutes. Heavy
# targets (PCL readers, request validators over the whole server) are built
# by `make fuzz` (scripts/fuzz long) only.

add_library(vantage_fuzz_readers STATIC
  ${PROJECT_SOURCE_DIR}/core/io/line_reader.cc
  ${PROJECT_SOURCE_DIR}/core/io/waypoints_io.cc
  ${PROJECT_SOURCE_DIR}/core/io/kml_waypoints.cc
  ${PROJECT_SOURCE_DIR}/core/io/scene_format.cc
  ${PROJECT_SOURCE_DIR}/core/io/las_reader.cc
  ${PROJECT_SOURCE_DIR}/core/io/laz_decoder.cc
  ${PROJECT_SOURCE_DIR}/core/io/laz_items.cc
  ${PROJECT_SOURCE_DIR}/core/io/laz_items14.cc
  ${PROJECT_SOURCE_DIR}/core/io/cityjson_reader.cc
  ${PROJECT_SOURCE_DIR}/core/io/obj_reader.cc
  ${PROJECT_SOURCE_DIR}/core/io/off_reader.cc
  ${PROJECT_SOURCE_DIR}/core/io/camera_poses.cc
  ${PROJECT_SOURCE_DIR}/core/geometry/polygon.cc
  ${PROJECT_SOURCE_DIR}/core/geometry/triangulate.cc
  ${PROJECT_SOURCE_DIR}/core/geo/crs_transformer.cc
  ${PROJECT_SOURCE_DIR}/core/geo/geodesy.cc
  ${PROJECT_SOURCE_DIR}/core/geo/planning_frame.cc
  ${PROJECT_SOURCE_DIR}/core/mission/mission.cc
  ${PROJECT_SOURCE_DIR}/core/mission/formats/common.cc
  ${PROJECT_SOURCE_DIR}/core/mission/formats/mavlink_items.cc
  ${PROJECT_SOURCE_DIR}/core/mission/formats/qgc_plan.cc
  ${PROJECT_SOURCE_DIR}/core/mission/formats/mavlink_wpl.cc
  ${PROJECT_SOURCE_DIR}/core/mission/formats/dji_wpml.cc
  ${PROJECT_SOURCE_DIR}/core/mission/formats/litchi_csv.cc
  ${PROJECT_SOURCE_DIR}/core/mission/formats/import.cc
)
target_include_directories(vantage_fuzz_readers PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vantage_fuzz_readers PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_fuzz_readers
  PUBLIC vantage_common Eigen3::Eigen absl::status absl::statusor fmt::fmt
  PRIVATE PROJ::proj nlohmann_json::nlohmann_json libzip::zip EXPAT::EXPAT)

# vantage_fuzz_target(<name> SOURCE <file> LIBS <libs> [FORMAT <fmt>])
set(VANTAGE_FUZZ_LIGHT_TARGETS "")
function(vantage_fuzz_target name)
  cmake_parse_arguments(F "" "SOURCE;FORMAT" "LIBS" ${ARGN})
  add_executable(${name} ${F_SOURCE})
  target_compile_options(${name} PRIVATE ${VANTAGE_WARNINGS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  if(F_FORMAT)
    target_compile_definitions(${name} PRIVATE VANTAGE_FUZZ_FORMAT="${F_FORMAT}")
  endif()
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

set(light
  cityjson:cityjson_fuzz.cc:
  cityjsonseq:cityjson_fuzz.cc:
  las:las_fuzz.cc:
  laz:las_fuzz.cc:
  obj:obj_fuzz.cc:
  off:off_fuzz.cc:
  camera_poses:camera_poses_fuzz.cc:
  scene_format:scene_format_fuzz.cc:
  waypoints_csv:waypoints_fuzz.cc:csv
  waypoints_geojson:waypoints_fuzz.cc:geojson
  qgc_plan:waypoints_fuzz.cc:qgc-plan
  mavlink_wpl:waypoints_fuzz.cc:mavlink-wpl
  dji_wpml:waypoints_fuzz.cc:dji-wpml
  litchi_csv:waypoints_fuzz.cc:litchi-csv
  kml:waypoints_fuzz.cc:kml
  wpml_xml:wpml_xml_fuzz.cc:
)
foreach(entry IN LISTS light)
  string(REPLACE ":" ";" parts "${entry}")
  list(GET parts 0 t)
  list(GET parts 1 src)
  list(GET parts 2 fmt)
  vantage_fuzz_target(fuzz_${t} SOURCE ${src} FORMAT "${fmt}" LIBS vantage_fuzz_readers)
  list(APPEND VANTAGE_FUZZ_LIGHT_TARGETS fuzz_${t})
endforeach()

# The PLY / PCD readers: core/pcl_adapter/pcl_io.cc alone (vantage_pcl
# would bring all of vantage_core), its PCL headers cost the most to
# compile with clang and ASan (docs/fuzzing.md); only in `make fuzz`.
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
add_library(vantage_fuzz_pcl_io STATIC ${PROJECT_SOURCE_DIR}/core/pcl_adapter/pcl_io.cc)
target_include_directories(vantage_fuzz_pcl_io PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(vantage_fuzz_pcl_io SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(vantage_fuzz_pcl_io PRIVATE ${PCL_DEFINITIONS} EIGEN_MALLOC_ALREADY_ALIGNED=1)
target_compile_options(vantage_fuzz_pcl_io PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_fuzz_pcl_io
  PUBLIC vantage_common Eigen3::Eigen absl::status absl::statusor
  PRIVATE ${PCL_LIBRARIES})
vantage_fuzz_target(fuzz_ply_cloud SOURCE pcl_cloud_fuzz.cc FORMAT ply LIBS vantage_fuzz_pcl_io)
vantage_fuzz_target(fuzz_pcd SOURCE pcl_cloud_fuzz.cc FORMAT pcd LIBS vantage_fuzz_pcl_io)
vantage_fuzz_target(fuzz_ply_mesh SOURCE ply_mesh_fuzz.cc LIBS vantage_fuzz_pcl_io)

add_custom_target(fuzz_light DEPENDS ${VANTAGE_FUZZ_LIGHT_TARGETS})
add_custom_target(fuzz_all DEPENDS fuzz_light fuzz_ply_cloud fuzz_pcd fuzz_ply_mesh)

# Request validators, `make fuzz` only. UploadScene's metadata check needs
# the protos and PROJ only, but the generated protos cost ~4 CPU minutes
# with clang and ASan (job.pb.cc alone ~1.5). SubmitJob's goes through the
# job-kind registry: vantage_server_jobs (server/CMakeLists.txt), the
# registry, params mapping and request checks without the gRPC services,
# workers, auth or storage backends; but every JobKind carries its
# pipeline (JobKind::run, built in the same source as its validate) and
# RepairParams' cross-field check lives in core/repair/repair_pipeline.cc,
# so it still compiles vantage_core, repair, reconstruct, PCL and OMPL with
# clang + ASan (~120 translation units).
add_library(vantage_fuzz_checks STATIC
  ${PROJECT_SOURCE_DIR}/server/request_checks.cc
  ${PROJECT_SOURCE_DIR}/core/common/params.cc
  ${PROJECT_SOURCE_DIR}/core/geo/crs_transformer.cc
)
target_include_directories(vantage_fuzz_checks PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vantage_fuzz_checks PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_fuzz_checks
  PUBLIC vantage_proto vantage_common Eigen3::Eigen absl::status absl::statusor fmt::fmt
  PRIVATE PROJ::proj)
vantage_fuzz_target(fuzz_upload_scene SOURCE upload_scene_fuzz.cc LIBS vantage_fuzz_checks)
vantage_fuzz_target(fuzz_submit_job SOURCE submit_job_fuzz.cc LIBS vantage_server_jobs)
add_dependencies(fuzz_all fuzz_upload_scene fuzz_submit_job)
