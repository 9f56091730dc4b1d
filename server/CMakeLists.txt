# vantage_server: gRPC services, job queue/workers, proto <-> core mapping.
add_subdirectory(auth)
add_subdirectory(http)
# vantage_server_jobs: the job-kind registry, its pipelines and what
# SubmitJob checks before the store (request checks, proto <-> core
# params), without the gRPC services, workers or storage backends, so that
# the SubmitJob fuzz target (tests/fuzz, docs/fuzzing.md) links only this.
add_library(vantage_server_jobs STATIC
  convert.cc
  params_mapper.cc
  request_checks.cc
  pipelines/registry.cc
  pipelines/route_job.cc
  pipelines/fleet_output.cc
  pipelines/repair_job.cc
  pipelines/district_job.cc
  pipelines/reconstruct_job.cc
)
target_include_directories(vantage_server_jobs PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vantage_server_jobs PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_server_jobs
  PUBLIC vantage_proto vantage_core vantage_repair vantage_reconstruct vantage_pcl vantage_storage gRPC::grpc++
  PRIVATE nlohmann_json::nlohmann_json)

add_library(vantage_server STATIC
  event_hub.cc
  ingest_executor.cc
  worker_pool.cc
  scene_ingest.cc
  scene_service.cc
  scene_footprints.cc
  job_service.cc
  watch_fanout.cc
  mission_service.cc
  mission_preview.cc
  server_service.cc
  version.cc
  server.cc
)
target_include_directories(vantage_server PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vantage_server PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_server
  PUBLIC vantage_server_jobs vantage_auth vantage_http vantage_proto vantage_core vantage_repair vantage_reconstruct vantage_report vantage_pcl vantage_storage vantage_storage_open gRPC::grpc++ spdlog::spdlog
  PRIVATE gRPC::grpc++_reflection nlohmann_json::nlohmann_json)

# Version and build id only in version.cc, so a new revision recompiles one file.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE VANTAGE_GIT_REV OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT VANTAGE_GIT_REV)
  set(VANTAGE_GIT_REV "nogit")
endif()
set_source_files_properties(version.cc PROPERTIES COMPILE_DEFINITIONS
  "VANTAGE_VERSION=\"${PROJECT_VERSION}\";VANTAGE_BUILD=\"${VANTAGE_GIT_REV} ${CMAKE_BUILD_TYPE}\"")

add_executable(vantaged main.cc)
target_compile_options(vantaged PRIVATE ${VANTAGE_WARNINGS})
# Reflection registers itself from a static initialiser: keep it linked.
target_link_libraries(vantaged PRIVATE vantage_server CLI11::CLI11
  -Wl,--whole-archive gRPC::grpc++_reflection -Wl,--no-whole-archive)
install(TARGETS vantaged RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
