# OMPL behind one adapter translation unit (see ompl_planner.h).
find_package(ompl REQUIRED)
add_library(vantage_ompl STATIC ompl_planner.cc)
target_include_directories(vantage_ompl PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(vantage_ompl SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_compile_options(vantage_ompl PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_ompl PUBLIC vantage_core PRIVATE ${OMPL_LIBRARIES})
