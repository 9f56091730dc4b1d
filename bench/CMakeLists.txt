add_executable(tsplib_gap tsplib_gap.cc)
target_compile_options(tsplib_gap PRIVATE ${VANTAGE_WARNINGS})
target_compile_definitions(tsplib_gap PRIVATE VANTAGE_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
target_include_directories(tsplib_gap PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(tsplib_gap PRIVATE vantage_core)

add_executable(routing_bench routing_bench.cc)
target_compile_options(routing_bench PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(routing_bench PRIVATE vantage_core benchmark::benchmark)
