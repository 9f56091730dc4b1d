include(GoogleTest)

# Paths the tests read: the repo (shipped demo data) and ../shared/data.
set(VANTAGE_TEST_DEFS
  VANTAGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  VANTAGE_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")

# Sanitizer builds run the same tests several times slower.
if(VANTAGE_SANITIZE)
  set(VANTAGE_TEST_TIMEOUT 1500)
else()
  set(VANTAGE_TEST_TIMEOUT 300)
endif()

function(vantage_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_compile_options(${name} PRIVATE ${VANTAGE_WARNINGS})
  target_compile_definitions(${name} PRIVATE ${VANTAGE_TEST_DEFS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gmock GTest::gtest_main)
  gtest_discover_tests(${name} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${VANTAGE_TEST_TIMEOUT}
                       DISCOVERY_TIMEOUT 60)
endfunction()

vantage_test(core_test LABELS unit
  SOURCES
    core/common/strings_test.cc
    core/common/params_test.cc
    core/common/progress_test.cc
    core/io/line_reader_test.cc
    core/io/waypoints_io_test.cc
    core/io/scene_format_test.cc
    core/io/las_reader_test.cc
    core/io/laz_decoder_test.cc
    core/io/laz_entropy_test.cc
    support/laz_encoder.cc
    support/laz_encoder14.cc
    core/io/cityjson_reader_test.cc
    core/io/obj_reader_test.cc
    core/io/off_reader_test.cc
    core/geometry_test.cc
    core/detect/cell_mask_test.cc
    core/detect/error_detection_test.cc
    core/detect/roi_clustering_test.cc
    core/viewpoints/nadir_network_test.cc
    core/viewpoints/inclined_roofs_test.cc
    core/viewpoints/densify_test.cc
    core/visibility/visibility_test.cc
    core/geo/crs_transformer_test.cc
    core/geo/geodesy_test.cc
    core/routing/cost_model_test.cc
    core/routing/tsp_solver_test.cc
    core/routing/tour_local_search_test.cc
    core/routing/aco_solver_test.cc
    core/routing/route_planner_test.cc
    core/routing/ga_solver_test.cc
    core/routing/fleet_test.cc
    core/routing/obstacle_avoidance_test.cc
    core/routing/flight_model_test.cc
    core/routing/obstacle_cost_test.cc
    core/routing/deconfliction_test.cc
    core/mission/mission_test.cc
    core/mission/mission_geo_test.cc
    core/io/kml_waypoints_test.cc
    core/mission/fleet_missions_test.cc
    core/mission/formats_test.cc
  LIBS vantage_core libzip::zip)

vantage_test(pcl_test LABELS unit
  SOURCES core/pcl_adapter/pcl_adapter_test.cc core/pcl_adapter/pcl_io_test.cc
  LIBS vantage_pcl)

vantage_test(ompl_test LABELS unit
  SOURCES core/ompl_planner/ompl_planner_test.cc
  LIBS vantage_ompl)

vantage_test(repair_test LABELS unit
  SOURCES core/repair/repair_pipeline_test.cc core/repair/rois_geojson_test.cc
    core/repair/scene_surface_test.cc core/repair/height_field_test.cc
    core/repair/point_normals_test.cc core/repair/obstacle_scene_test.cc
    core/repair/tiling_test.cc
  LIBS vantage_repair)

# Issue 9: the reconstruct stages (visibility, viewpoints, prior-flight
# completeness, target mesh, inflated model) and their independent oracles.
vantage_test(reconstruct_test LABELS unit
  SOURCES
    core/visibility/camera_frame_test.cc
    core/visibility/poisson_disk_test.cc
    core/visibility/view_visibility_test.cc
    core/viewpoints/precision_test.cc
    core/viewpoints/coverage_rules_test.cc
    core/viewpoints/view_selection_test.cc
    core/viewpoints/candidates_test.cc
    core/viewpoints/conventional_patterns_test.cc
    core/viewpoints/completeness_test.cc
    core/io/camera_poses_test.cc
    core/reconstruct/target_mesh_test.cc
    core/reconstruct/inflated_model_test.cc
    core/reconstruct/reconstruct_pipeline_test.cc
    support/test_buildings.cc
    support/view_oracle.cc
  LIBS vantage_reconstruct)

# Issue 11: the mission preview PNG (decoded back with Cairo's reader).
vantage_test(report_test LABELS unit
  SOURCES core/report/preview_test.cc core/report/footprints_test.cc
    core/report/footprint_features_test.cc
  LIBS vantage_report PkgConfig::CAIRO nlohmann_json::nlohmann_json)

# The Store conformance suite (store_conformance.cc) runs once per
# implementation; sqlite_store_test.cc instantiates it for SQLite. No
# vantage_core: storage builds without the geometry stack.
vantage_test(storage_test LABELS unit
  SOURCES
    storage/store_conformance.cc
    storage/sqlite_store_test.cc
    storage/blob_store_test.cc
    storage/data_dir_test.cc
  LIBS vantage_storage SQLite::SQLite3)

vantage_test(server_test LABELS unit
  SOURCES
    server/event_hub_test.cc
    server/watch_fanout_test.cc
    server/worker_pool_test.cc
    server/convert_test.cc
    server/registry_test.cc
    server/job_stages_test.cc
    server/repair_output_test.cc
    server/scene_ingest_test.cc
    server/request_checks_test.cc
    server/fuzz_seeds_test.cc
  LIBS vantage_server)

# server/auth: roles, token file, JWT, loopback rule (no daemon).
vantage_test(auth_test LABELS unit
  SOURCES server/auth_test.cc
  LIBS vantage_server vantage_auth PkgConfig::LIBJWT OpenSSL::Crypto)

vantage_test(integration_test LABELS integration
  SOURCES
    integration/service_test.cc
    integration/hostile_test.cc
    integration/watch_test.cc
    integration/cli_test.cc
    integration/crs_test.cc
    integration/mission_export_test.cc
    integration/laz_test.cc
    integration/fleet_test.cc
    integration/reconstruct_test.cc
    integration/cameras_test.cc
    support/view_oracle.cc
    support/laz_encoder.cc
    support/laz_encoder14.cc
  LIBS vantage_proto vantage_reflection_client_proto vantage_storage vantage_core vantage_reconstruct
       nlohmann_json::nlohmann_json OpenSSL::Crypto)
target_compile_definitions(integration_test PRIVATE
  VANTAGED_PATH="$<TARGET_FILE:vantaged>"
  VANTAGE_CLI_PATH="$<TARGET_FILE:vantage>")
add_dependencies(integration_test vantaged vantage)

# Issue 11: the mission preview PNG through vantaged and the CLI (a 3-drone
# route and a repair of the Delft sample, hostile sizes); about 25 s.
vantage_test(preview_test LABELS integration
  SOURCES integration/preview_test.cc
  LIBS vantage_proto nlohmann_json::nlohmann_json OpenSSL::Crypto
       PkgConfig::CAIRO Eigen3::Eigen)
target_compile_definitions(preview_test PRIVATE
  VANTAGED_PATH="$<TARGET_FILE:vantaged>"
  VANTAGE_CLI_PATH="$<TARGET_FILE:vantage>")
add_dependencies(preview_test vantaged vantage)

# Issue 11: GetSceneFootprints through vantaged (the dashboard's footprints
# layer): every scene kind, limits, the cache, bad arguments.
vantage_test(footprints_test LABELS integration
  SOURCES integration/footprints_test.cc
  LIBS vantage_proto nlohmann_json::nlohmann_json OpenSSL::Crypto)
target_compile_definitions(footprints_test PRIVATE
  VANTAGED_PATH="$<TARGET_FILE:vantaged>")
add_dependencies(footprints_test vantaged)

# Operations (issue 10): the kill -9 crash loop on SQLite (20 iterations
# here, VANTAGE_SOAK_ITERATIONS=1000 in `make soak`), disk-full injection
# through RLIMIT_FSIZE, the plaintext health port.
vantage_test(ops_test LABELS integration
  SOURCES
    integration/crash_soak_test.cc
    integration/disk_full_test.cc
    integration/health_listen_test.cc
  LIBS vantage_proto vantage_storage SQLite::SQLite3 OpenSSL::Crypto)
target_compile_definitions(ops_test PRIVATE VANTAGED_PATH="$<TARGET_FILE:vantaged>")
add_dependencies(ops_test vantaged)

# District repair jobs across replicas (docs/district.md): its own binary,
# as it starts several daemons per test.
vantage_test(district_test LABELS integration
  SOURCES integration/district_test.cc
  LIBS vantage_proto OpenSSL::Crypto)
target_compile_definitions(district_test PRIVATE
  VANTAGED_PATH="$<TARGET_FILE:vantaged>")
add_dependencies(district_test vantaged)

# TLS, tokens, roles, quotas against a real vantaged (docs/security.md);
# certificates are made with the openssl CLI at run time.
vantage_test(security_test LABELS integration
  SOURCES integration/security_test.cc support/http_client.cc
  LIBS vantage_proto vantage_reflection_client_proto PkgConfig::LIBJWT
       Boost::headers OpenSSL::SSL OpenSSL::Crypto gRPC::grpc++)
target_compile_definitions(security_test PRIVATE
  SECURITY_MATERIAL_DIR="${CMAKE_CURRENT_BINARY_DIR}/security-material"
  VANTAGED_PATH="$<TARGET_FILE:vantaged>"
  VANTAGE_CLI_PATH="$<TARGET_FILE:vantage>")
add_dependencies(security_test vantaged vantage)

# The REST / OGC API - Processes face (docs/rest.md) against a real vantaged
# with --http-listen: every endpoint, SSE resume, auth, hostile clients.
find_package(Boost 1.74 REQUIRED)
vantage_test(rest_unit_test LABELS unit
  SOURCES server/rest_gateway_test.cc server/static_dir_test.cc
  LIBS vantage_http)
vantage_test(rest_test LABELS integration
  SOURCES integration/rest_test.cc support/http_client.cc
  LIBS vantage_proto Boost::headers OpenSSL::SSL OpenSSL::Crypto
       nlohmann_json::nlohmann_json gRPC::grpc++)
# VANTAGE_DASHBOARD_BUILT: 1 when clients/dashboard's target is in this
# build (a generator expression: that directory is configured after this).
target_compile_definitions(rest_test PRIVATE VANTAGED_PATH="$<TARGET_FILE:vantaged>"
  VANTAGE_DASHBOARD_BUILT=$<TARGET_EXISTS:dashboard>)
add_dependencies(rest_test vantaged)

# Every shared library vantaged and vantage load comes from a package of the
# runtime list in scripts/deps.txt (what the Dockerfile's runtime stage
# installs). Not in sanitizer builds: they are never shipped, and
# -fsanitize turns off Debian GCC's default --as-needed, so the binaries also link
# libasan/libubsan and every library PCL's CMake config puts on the link
# line (VTK, Qt, Boost, ...), which the normal build links only indirectly.
if(NOT VANTAGE_SANITIZE)
  add_test(NAME packaging.runtime_deps
    COMMAND ${PROJECT_SOURCE_DIR}/tests/packaging/runtime_deps_test.sh
            $<TARGET_FILE:vantaged> $<TARGET_FILE:vantage> ${PROJECT_SOURCE_DIR})
  set_tests_properties(packaging.runtime_deps PROPERTIES LABELS unit TIMEOUT 120)
endif()

# deploy/compose.yaml and deploy/k8s/ against the Dockerfile and the flags
# `vantaged --help` lists (no container engine; python3-yaml). ~1 s.
add_test(NAME packaging.deploy_manifests
  COMMAND python3 ${PROJECT_SOURCE_DIR}/tests/packaging/deploy_manifests_test.py
          ${PROJECT_SOURCE_DIR} $<TARGET_FILE:vantaged> $<TARGET_FILE:vantage>)
set_tests_properties(packaging.deploy_manifests PROPERTIES LABELS unit TIMEOUT 60)

# The CLI's parsing and reporting (its commands are covered by
# integration/cli_test.cc against a real vantaged), in tests/clients/cli/.
vantage_test(cli_test LABELS unit
  SOURCES
    clients/cli/params_test.cc
    clients/cli/files_test.cc
    clients/cli/errors_test.cc
    clients/cli/call_test.cc
  LIBS vantage_cli)

# No include in core/ runs upward (scripts/check-layering, docs/architecture.md).
add_test(NAME core.layering COMMAND python3 ${PROJECT_SOURCE_DIR}/scripts/check-layering ${PROJECT_SOURCE_DIR})
set_tests_properties(core.layering PROPERTIES LABELS unit)

# The PostgreSQL store (storage/postgres) against a private cluster
# (support/pg_cluster.cc): the conformance suite and the PostgreSQL-only
# tests. ONE ctest test for the whole binary, so one cluster (initdb +
# start, a few seconds) per run instead of one per test case.
add_executable(postgres_store_test
  storage/store_conformance.cc
  storage/postgres_store_test.cc
  storage/open_store_test.cc
  support/pg_cluster.cc)
target_compile_options(postgres_store_test PRIVATE ${VANTAGE_WARNINGS})
target_compile_definitions(postgres_store_test PRIVATE ${VANTAGE_TEST_DEFS})
target_include_directories(postgres_store_test PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(postgres_store_test PRIVATE vantage_storage_open
  vantage_storage_postgres vantage_storage SQLite::SQLite3 PkgConfig::PQXX GTest::gmock GTest::gtest_main)
add_test(NAME storage.postgres COMMAND postgres_store_test)
set_tests_properties(storage.postgres PROPERTIES LABELS integration
  TIMEOUT ${VANTAGE_TEST_TIMEOUT})

# vantaged with --store postgresql://... end to end (a private cluster, as
# postgres_store_test); one ctest test for the whole binary.
add_executable(postgres_daemon_test
  integration/postgres_daemon_test.cc
  support/pg_cluster.cc)
target_compile_options(postgres_daemon_test PRIVATE ${VANTAGE_WARNINGS})
target_compile_definitions(postgres_daemon_test PRIVATE ${VANTAGE_TEST_DEFS}
  VANTAGED_PATH="$<TARGET_FILE:vantaged>")
target_include_directories(postgres_daemon_test PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(postgres_daemon_test PRIVATE vantage_proto
  PkgConfig::PQXX absl::status absl::statusor GTest::gmock GTest::gtest_main)
add_dependencies(postgres_daemon_test vantaged)
add_test(NAME integration.postgres_daemon COMMAND postgres_daemon_test)
set_tests_properties(integration.postgres_daemon PROPERTIES LABELS integration
  TIMEOUT ${VANTAGE_TEST_TIMEOUT})

# N vantaged replicas side by side on one store and one --data-dir: the
# fault suite (kill -9, SIGSTOP, PostgreSQL restarted under load, 10,000
# jobs without a double claim) on SQLite and on a private PostgreSQL
# (support/pg_cluster.cc). Two ctest tests, one cluster each: the 10,000
# PostgreSQL jobs alone (integration.replicas_10k, its own timeout; it
# starts first and runs beside the rest under ctest -j2) and everything
# else (integration.replicas). Times in docs/replicas.md.
add_executable(replicas_test
  integration/replicas_test.cc
  support/pg_cluster.cc)
target_compile_options(replicas_test PRIVATE ${VANTAGE_WARNINGS})
target_compile_definitions(replicas_test PRIVATE ${VANTAGE_TEST_DEFS}
  VANTAGED_PATH="$<TARGET_FILE:vantaged>")
target_include_directories(replicas_test PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(replicas_test PRIVATE vantage_proto
  PkgConfig::PQXX absl::status absl::statusor OpenSSL::Crypto GTest::gmock
  GTest::gtest)
add_dependencies(replicas_test vantaged)
set(VANTAGE_REPLICAS_10K_FILTER
  "Backends/ReplicasTest.ManyTinyJobsNoDoubleClaims/Postgres")
add_test(NAME integration.replicas
  COMMAND replicas_test --gtest_filter=-${VANTAGE_REPLICAS_10K_FILTER})
set_tests_properties(integration.replicas PROPERTIES LABELS integration
  TIMEOUT ${VANTAGE_TEST_TIMEOUT})
# The test's own deadline is 60 s + 50 ms a job (560 s); COST puts it at
# the head of a ctest -j run, so it overlaps the rest instead of ending it.
add_test(NAME integration.replicas_10k
  COMMAND replicas_test --gtest_filter=${VANTAGE_REPLICAS_10K_FILTER})
set_tests_properties(integration.replicas_10k PROPERTIES LABELS integration
  TIMEOUT 900 COST 1000)
