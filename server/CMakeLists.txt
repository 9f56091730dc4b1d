# vantage_server: gRPC services, job queue/workers, proto <-> core mapping.
add_library(vantage_server STATIC
  convert.cc
  event_hub.cc
  worker_pool.cc
  scene_ingest.cc
  scene_service.cc
  job_service.cc
  mission_service.cc
  pipelines/route_job.cc
  pipelines/repair_job.cc
  server.cc
)
target_include_directories(vantage_server PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vantage_server PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_server
  PUBLIC vantage_proto vantage_core vantage_repair vantage_pcl vantage_storage gRPC::grpc++ spdlog::spdlog
  PRIVATE gRPC::grpc++_reflection)

add_executable(vantaged main.cc)
target_compile_options(vantaged PRIVATE ${VANTAGE_WARNINGS})
# Reflection registers itself from a static initialiser: keep it linked.
target_link_libraries(vantaged PRIVATE vantage_server CLI11::CLI11
  -Wl,--whole-archive gRPC::grpc++_reflection -Wl,--no-whole-archive)
