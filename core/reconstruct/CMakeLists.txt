# The reconstruct pipeline (papers 001, 002, 003): target mesh loading, the
# 3D inflated model for routing, and the stages over core/viewpoints and
# core/visibility.
add_library(vantage_reconstruct STATIC target_mesh.cc inflated_model.cc reconstruct_pipeline.cc reconstruct_output.cc)
target_include_directories(vantage_reconstruct PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vantage_reconstruct PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_reconstruct PUBLIC vantage_core vantage_pcl PRIVATE nlohmann_json::nlohmann_json)
