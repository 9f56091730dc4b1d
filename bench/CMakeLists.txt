add_executable(tsplib_gap tsplib_gap.cc)
target_compile_options(tsplib_gap PRIVATE ${VANTAGE_WARNINGS})
target_compile_definitions(tsplib_gap PRIVATE VANTAGE_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
target_include_directories(tsplib_gap PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(tsplib_gap PRIVATE vantage_core)

add_executable(routing_bench routing_bench.cc)
target_compile_options(routing_bench PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(routing_bench PRIVATE vantage_core benchmark::benchmark)

add_executable(repair_bench repair_bench.cc)
target_compile_options(repair_bench PRIVATE ${VANTAGE_WARNINGS})
target_compile_definitions(repair_bench PRIVATE VANTAGE_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
target_include_directories(repair_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(repair_bench PRIVATE vantage_repair vantage_ompl)

add_executable(visibility_bench visibility_bench.cc)
target_compile_options(visibility_bench PRIVATE ${VANTAGE_WARNINGS})
target_compile_definitions(visibility_bench PRIVATE VANTAGE_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
target_include_directories(visibility_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(visibility_bench PRIVATE vantage_core embree)

# 5-DOF view visibility (issue 9) on the generated test buildings at 10k,
# 100k and 1M triangles next to a raw Embree loop on the same rays.
add_executable(view_visibility_bench view_visibility_bench.cc
  ${PROJECT_SOURCE_DIR}/tests/support/test_buildings.cc)
target_compile_options(view_visibility_bench PRIVATE ${VANTAGE_WARNINGS})
target_include_directories(view_visibility_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(view_visibility_bench PRIVATE vantage_core embree)

# LAZ vs LAS read speed; the AHN crops are LAZ-compressed by the test-only
# encoder (tests/support/laz_encoder.cc).
add_executable(laz_bench laz_bench.cc
  ${PROJECT_SOURCE_DIR}/tests/support/laz_encoder.cc
  ${PROJECT_SOURCE_DIR}/tests/support/laz_encoder14.cc)
target_compile_options(laz_bench PRIVATE ${VANTAGE_WARNINGS})
target_compile_definitions(laz_bench PRIVATE VANTAGE_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
target_include_directories(laz_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(laz_bench PRIVATE vantage_core)

# Lazy obstacle-aware leg costs (detours computed vs n^2, time per detour)
# and three-drone deconfliction on a synthetic city block.
add_executable(fleet_cost_bench fleet_cost_bench.cc)
target_compile_options(fleet_cost_bench PRIVATE ${VANTAGE_WARNINGS})
target_include_directories(fleet_cost_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fleet_cost_bench PRIVATE vantage_core)

add_executable(mtsp_bench mtsp_bench.cc)
target_compile_options(mtsp_bench PRIVATE ${VANTAGE_WARNINGS})
target_compile_definitions(mtsp_bench PRIVATE VANTAGE_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
target_include_directories(mtsp_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(mtsp_bench PRIVATE vantage_core)

# Mission export speed per format (issue 8 acceptance: 2,000 waypoints < 1 s).
add_executable(mission_bench mission_bench.cc)
target_compile_options(mission_bench PRIVATE ${VANTAGE_WARNINGS})
target_include_directories(mission_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(mission_bench PRIVATE vantage_core)

# The reconstruct pipeline: ours vs the conventional patterns on every test
# scene, and per-stage time / memory for 10k-1M triangle meshes (issue 9).
add_executable(reconstruct_bench reconstruct_bench.cc
  ${PROJECT_SOURCE_DIR}/tests/support/test_buildings.cc)
target_compile_options(reconstruct_bench PRIVATE ${VANTAGE_WARNINGS})
target_compile_definitions(reconstruct_bench PRIVATE VANTAGE_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
target_include_directories(reconstruct_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(reconstruct_bench PRIVATE vantage_reconstruct)

# Issue 10 load: 1,000 WatchJob streams + a fixed submit rate against one
# vantaged (its own, or --target); latency, RSS and threads.
add_executable(load_bench load_bench.cc)
target_compile_options(load_bench PRIVATE ${VANTAGE_WARNINGS})
target_compile_definitions(load_bench PRIVATE VANTAGED_PATH="$<TARGET_FILE:vantaged>")
target_include_directories(load_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(load_bench PRIVATE vantage_proto OpenSSL::Crypto)
add_dependencies(load_bench vantaged)
# The same for 5 s in `make test` (1,000 streams, 20 submits/s, 2 s baseline): ~20 s.
add_test(NAME bench.load_smoke
  COMMAND load_bench --streams 1000 --rate 20 --seconds 5 --baseline-seconds 2)
set_tests_properties(bench.load_smoke PROPERTIES LABELS integration TIMEOUT 180)

# District repair split into tile sub-jobs on 1, 2, 4 vantaged replicas
# (docs/district.md); spawns vantaged like the integration tests do.
add_executable(district_bench district_bench.cc ${PROJECT_SOURCE_DIR}/tests/support/laz_encoder.cc
  ${PROJECT_SOURCE_DIR}/tests/support/laz_encoder14.cc)
target_compile_options(district_bench PRIVATE ${VANTAGE_WARNINGS})
target_compile_definitions(district_bench PRIVATE
  VANTAGED_PATH="$<TARGET_FILE:vantaged>" VANTAGE_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
  VANTAGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(district_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(district_bench PRIVATE vantage_proto vantage_core OpenSSL::Crypto)
add_dependencies(district_bench vantaged)
