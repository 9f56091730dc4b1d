# PCL behind one adapter translation unit (see pcl_adapter.h).
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search features surface io)
add_library(vantage_pcl STATIC pcl_adapter.cc pcl_io.cc)
target_include_directories(vantage_pcl PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(vantage_pcl SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
# Debian's PCL frees Eigen-aligned buffers our inline templates allocate;
# both sides must agree that malloc is already aligned. Eigen turns that off
# under AddressSanitizer, which made PCL free() handmade-aligned blocks
# ("bad-free" in make test-asan).
target_compile_definitions(vantage_pcl PRIVATE ${PCL_DEFINITIONS} EIGEN_MALLOC_ALREADY_ALIGNED=1)
target_compile_options(vantage_pcl PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_pcl PUBLIC vantage_core Eigen3::Eigen absl::status absl::statusor
  PRIVATE ${PCL_LIBRARIES})
