# The JSON -> params message mapping of --params/--set, also used by the
# REST face (server/http/: an execution's inputs), so both read params the
# same way.
add_library(vantage_cli_params STATIC params.cc)
target_compile_options(vantage_cli_params PRIVATE ${VANTAGE_WARNINGS})
target_include_directories(vantage_cli_params PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vantage_cli_params PUBLIC vantage_proto fmt::fmt
  nlohmann_json::nlohmann_json absl::status absl::statusor)

# Everything but main() is a library so that the unit tests (cli_test) link
# the same code the binary runs.
add_library(vantage_cli STATIC
  call.cc
  context.cc
  download.cc
  errors.cc
  files.cc
  output.cc
  progress.cc
  sha256.cc
  commands/health.cc
  commands/job.cc
  commands/job_types.cc
  commands/mission.cc
  commands/scene.cc
  commands/server.cc)
target_compile_options(vantage_cli PRIVATE ${VANTAGE_WARNINGS})
target_include_directories(vantage_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vantage_cli PUBLIC vantage_cli_params vantage_proto CLI11::CLI11 fmt::fmt
  nlohmann_json::nlohmann_json gRPC::grpc++ absl::status absl::statusor
  OpenSSL::Crypto Threads::Threads)

add_executable(vantage main.cc)
target_compile_options(vantage PRIVATE ${VANTAGE_WARNINGS})
target_compile_definitions(vantage PRIVATE VANTAGE_VERSION="${PROJECT_VERSION}")
target_link_libraries(vantage PRIVATE vantage_cli)
install(TARGETS vantage RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
