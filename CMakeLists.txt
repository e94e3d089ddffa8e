cmake_minimum_required(VERSION 3.18)
project(strabo VERSION 0.1.0 DESCRIPTION "Simulator of the human oculomotor plant" LANGUAGES CXX)

# Simbody 3.7's headers do not compile as C++20 with GCC 12.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(BUILD_TESTING "Build the GoogleTest suites" ON)
option(BUILD_EXAMPLES "Build the examples (and run them in CTest)" ON)
option(BUILD_BENCHMARKS "Build the Google Benchmark programs in bench/" ON)
option(STRABO_WITH_RECONSTRUCTION "Build reconstruction/ (needs OpenCV, nifticlib, GDCM)" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
pkg_check_modules(TINYXML REQUIRED IMPORTED_TARGET tinyxml)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot-c++ plplot)
find_package(urdfdom REQUIRED)
find_package(Simbody 3.7 REQUIRED CONFIG)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(StraboLayers)  # strabo_layer: per-layer include trees
include(StraboTesting)
if(BUILD_TESTING)
  enable_testing()
  find_package(GTest REQUIRED)
  add_library(strabo_test_support INTERFACE)
  target_include_directories(strabo_test_support INTERFACE "${CMAKE_CURRENT_SOURCE_DIR}/tests/support")
  target_link_libraries(strabo_test_support INTERFACE GTest::gtest PkgConfig::TINYXML strabo_core)  # TinyXML: tests/support/model_xml.hpp
  # Every suite fails a test on a warning it did not expect (tests/support/fail_on_warning.hpp).
  target_sources(strabo_test_support INTERFACE "${CMAKE_CURRENT_SOURCE_DIR}/tests/support/warning_listener.cpp")
endif()

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
include(StraboChecks)  # STRABO_SANITIZE, STRABO_FUZZ, STRABO_WERROR

# Libraries by layer: core -> model -> plant -> control -> (clinic) ; cli on top.
add_subdirectory(src)
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/strain/CMakeLists.txt")
  add_subdirectory(strain)
endif()
if(STRABO_WITH_RECONSTRUCTION AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/reconstruction/CMakeLists.txt")
  add_subdirectory(reconstruction)
endif()

if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(STRABO_FUZZ)
  add_subdirectory(fuzz)
endif()
option(STRABO_WITH_PYTHON "Build the Python bindings (needs pybind11-dev, python3-dev)" ON)
if(STRABO_WITH_PYTHON)
  add_subdirectory(python)
endif()
if(BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
