# vantage_http: the REST / OGC API - Processes face (docs/rest.md), Boost.Beast
# (header-only from Debian's libboost-dev) calling the gRPC services through
# the in-process channel.
find_package(Boost 1.74 REQUIRED)
add_library(vantage_http STATIC
  http_server.cc
  gateway.cc
  openapi.cc
  static_dir.cc
  footprints_geojson.cc
)
# Where vantaged finds the dashboard without --http-static-dir
# (static_dir.h): the install dir relative to bin/, and the source tree's
# dist/ for a vantaged run from this build tree. Only this file sees them.
file(RELATIVE_PATH _dashboard_rel /p/${CMAKE_INSTALL_BINDIR} /p/${VANTAGE_DASHBOARD_INSTALL_DIR})
set_source_files_properties(static_dir.cc PROPERTIES COMPILE_DEFINITIONS
  "VANTAGE_DASHBOARD_INSTALLED_REL=\"${_dashboard_rel}\";VANTAGE_DASHBOARD_BUILD_DIST=\"${PROJECT_SOURCE_DIR}/clients/dashboard/dist\";VANTAGE_BUILD_DIR=\"${CMAKE_BINARY_DIR}\"")
target_include_directories(vantage_http PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vantage_http PRIVATE ${VANTAGE_WARNINGS})
# Beast's one-library-per-program mode is not needed: every TU includes the
# headers (BOOST_BEAST_SEPARATE_COMPILATION off).
target_link_libraries(vantage_http
  PUBLIC vantage_proto vantage_auth vantage_common Boost::headers gRPC::grpc++
         nlohmann_json::nlohmann_json absl::status absl::statusor
  PRIVATE vantage_cli_params OpenSSL::SSL OpenSSL::Crypto spdlog::spdlog
          Threads::Threads)
