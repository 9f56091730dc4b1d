add_executable(vantage main.cc)
target_compile_options(vantage PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage PRIVATE vantage_proto CLI11::CLI11 fmt::fmt
  nlohmann_json::nlohmann_json gRPC::grpc++)
