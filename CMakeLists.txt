cmake_minimum_required(VERSION 3.25)
# C is enabled on purpose: PCL's VTK config needs MPI::MPI_C (see docs/build.md).
project(vantage VERSION 0.2.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT VANTAGE_NO_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(VANTAGE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(VANTAGE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# libFuzzer build (tests/fuzz, docs/fuzzing.md): clang only, in its own
# build dir (scripts/fuzz configures build-fuzz). Every library is
# instrumented for coverage and ASan/UBSan; the fuzz targets link the
# libFuzzer driver. The unit tests and benches are not configured.
option(VANTAGE_FUZZ "Build the libFuzzer targets in tests/fuzz (clang)" OFF)
if(VANTAGE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VANTAGE_FUZZ needs clang (CC=clang CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
    -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings are errors for our code only; generated protobuf code gets the defaults.
set(VANTAGE_WARNINGS -Wall -Wextra -Werror -Wno-missing-field-initializers)

find_package(Threads REQUIRED)
find_package(absl CONFIG REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SQLite3 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(PROJ CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# KML import (core/io/kml_waypoints): Debian libexpat1-dev, FindEXPAT.
find_package(EXPAT REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(embree 3 REQUIRED)
# KMZ (DJI WPML) reading/writing; XML (WPML) parsing. See docs/mission-formats.md.
find_package(libzip CONFIG REQUIRED)
find_package(EXPAT REQUIRED)

enable_testing()

# Where `cmake --install` puts the dashboard's built files and where
# vantaged looks for them relative to its own bin/ (docs/dashboard.md).
include(GNUInstallDirs)
set(VANTAGE_DASHBOARD_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/vantage/dashboard)

add_subdirectory(proto)
add_subdirectory(core)
add_subdirectory(core/pcl_adapter)
add_subdirectory(core/ompl_planner)
add_subdirectory(core/repair)
add_subdirectory(core/reconstruct)
add_subdirectory(core/report)
add_subdirectory(storage)
add_subdirectory(server)
add_subdirectory(clients/cli)

if(VANTAGE_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

find_package(GTest REQUIRED)
add_subdirectory(tests)

# The web dashboard (docs/dashboard.md): needs Node.js; OFF builds without.
option(VANTAGE_DASHBOARD "Build the web dashboard with npm (clients/dashboard)" ON)
if(VANTAGE_DASHBOARD AND NOT VANTAGE_SANITIZE)
  add_subdirectory(clients/dashboard)
endif()

find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_subdirectory(bench)
endif()
