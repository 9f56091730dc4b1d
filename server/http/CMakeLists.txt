# vantage_http: the REST / OGC API - Processes face (docs/rest.md), Boost.Beast
# (header-only from Debian's libboost-dev) calling the gRPC services through
# the in-process channel.
find_package(Boost 1.74 REQUIRED)
add_library(vantage_http STATIC
  http_server.cc
  gateway.cc
  openapi.cc
  footprints_geojson.cc
)
target_include_directories(vantage_http PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vantage_http PRIVATE ${VANTAGE_WARNINGS})
# Beast's one-library-per-program mode is not needed: every TU includes the
# headers (BOOST_BEAST_SEPARATE_COMPILATION off).
target_link_libraries(vantage_http
  PUBLIC vantage_proto vantage_auth vantage_common Boost::headers gRPC::grpc++
         nlohmann_json::nlohmann_json absl::status absl::statusor
  PRIVATE vantage_cli_params OpenSSL::SSL OpenSSL::Crypto spdlog::spdlog
          Threads::Threads)
