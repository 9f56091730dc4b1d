# vantage_report: the mission preview PNG (core/report/preview.h), drawn
# with Cairo (Debian libcairo2-dev). Its own target so that only what draws
# links Cairo.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET GLOBAL cairo)

add_library(vantage_report STATIC
  preview.cc
  footprints.cc
  footprint_features.cc
)
target_include_directories(vantage_report PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vantage_report PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_report
  PUBLIC vantage_core
  PRIVATE PkgConfig::CAIRO)
