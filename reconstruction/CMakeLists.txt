# reconstruction/: subject-specific orbit models from MRI. See README.md.
#
# strabo_volume: NIfTI / DICOM image volumes in world (RAS) millimetres. Sources live in
# src/volume/ so that strain/ can use it; it must not depend on OpenCV.
find_path(NIFTI_INCLUDE_DIR nifti1_io.h PATH_SUFFIXES nifti)
find_library(NIFTI_NIFTIIO_LIBRARY niftiio)  # NOT nifti2: same symbols, other struct layout
find_library(NIFTI_ZNZ_LIBRARY znz)
find_package(ZLIB REQUIRED)
if(NOT NIFTI_INCLUDE_DIR OR NOT NIFTI_NIFTIIO_LIBRARY OR NOT NIFTI_ZNZ_LIBRARY)
  message(FATAL_ERROR "nifticlib not found (Debian: libnifti2-dev): need nifti1_io.h, libniftiio, libznz")
endif()
# GDCM's CMake config on Debian 12 works but warns about ~30 missing executables on every
# configure; find the libraries directly (their .so files carry their own dependencies).
find_path(GDCM_INCLUDE_DIR gdcmImageReader.h PATH_SUFFIXES gdcm-3.0)
foreach(_lib gdcmMSFF gdcmIOD gdcmDSED gdcmDICT gdcmCommon)
  find_library(GDCM_${_lib}_LIBRARY ${_lib})
  if(NOT GDCM_${_lib}_LIBRARY)
    message(FATAL_ERROR "GDCM library ${_lib} not found (Debian: libgdcm-dev)")
  endif()
  list(APPEND GDCM_LIBS ${GDCM_${_lib}_LIBRARY})
endforeach()
if(NOT GDCM_INCLUDE_DIR)
  message(FATAL_ERROR "GDCM headers not found (Debian: libgdcm-dev)")
endif()

file(GLOB STRABO_VOLUME_SOURCES CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/src/volume/*.cpp")
if(STRABO_VOLUME_SOURCES)
  add_library(strabo_volume STATIC ${STRABO_VOLUME_SOURCES})
  add_library(strabo::volume ALIAS strabo_volume)
  target_include_directories(strabo_volume PUBLIC "${PROJECT_SOURCE_DIR}/src")
  target_include_directories(strabo_volume PRIVATE ${NIFTI_INCLUDE_DIR} ${GDCM_INCLUDE_DIR})
  target_link_libraries(strabo_volume PUBLIC strabo_core
                        PRIVATE ${NIFTI_NIFTIIO_LIBRARY} ${NIFTI_ZNZ_LIBRARY} ZLIB::ZLIB ${GDCM_LIBS})
endif()

if(BUILD_TESTING)
  strabo_add_test(NAME reconstruction_bspline_test SOURCES tests/bspline_test.cpp LIBS strabo_core TIMEOUT 60)
endif()
if(BUILD_TESTING AND TARGET strabo_volume)
  strabo_add_test(NAME reconstruction_volume_test SOURCES tests/volume_test.cpp
                  LIBS strabo_volume ${NIFTI_NIFTIIO_LIBRARY} ${NIFTI_ZNZ_LIBRARY} TIMEOUT 60)
  target_include_directories(reconstruction_volume_test PRIVATE ${NIFTI_INCLUDE_DIR})
endif()

# strabo_reconstruction: template, phantom, edge selection, fitting (OpenCV for edges and
# overlays).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
file(GLOB STRABO_RECON_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
add_library(strabo_reconstruction STATIC ${STRABO_RECON_SOURCES})
add_library(strabo::reconstruction ALIAS strabo_reconstruction)
target_include_directories(strabo_reconstruction PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_include_directories(strabo_reconstruction SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(strabo_reconstruction PUBLIC strabo_core strabo_volume strabo_model strabo_plant
                      PRIVATE strabo_control strabo_optim opencv_core opencv_imgproc opencv_imgcodecs)

if(BUILD_TESTING)
  strabo_add_test(NAME reconstruction_phantom_test SOURCES tests/phantom_test.cpp LIBS strabo_reconstruction TIMEOUT 120)
endif()
if(BUILD_TESTING)
  strabo_add_test(NAME reconstruction_reconstruct_test SOURCES tests/reconstruct_test.cpp LIBS strabo_reconstruction TIMEOUT 170)
endif()

# CLI: strabo reconstruct
target_sources(strabo PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cli/cmd_reconstruct.cpp
                              ${CMAKE_CURRENT_SOURCE_DIR}/cli/cmd_build_model.cpp
                              ${CMAKE_CURRENT_SOURCE_DIR}/cli/cmd_eyeball.cpp)
target_link_libraries(strabo PRIVATE strabo_reconstruction)
if(BUILD_TESTING)
  strabo_add_test(NAME reconstruction_cli_test SOURCES tests/cli_reconstruct_test.cpp LIBS strabo_core TIMEOUT 60)
  add_dependencies(reconstruction_cli_test strabo)
endif()
if(BUILD_BENCHMARKS)
  # the top level finds benchmark only after add_subdirectory(reconstruction)
  find_package(benchmark REQUIRED)
  add_executable(reconstruction_bench bench/reconstruct_bench.cpp)
  target_link_libraries(reconstruction_bench PRIVATE strabo_reconstruction benchmark::benchmark)
endif()
if(BUILD_TESTING)
  strabo_add_test(NAME reconstruction_strands_test SOURCES tests/strands_test.cpp LIBS strabo_reconstruction TIMEOUT 60)
endif()
if(BUILD_TESTING)
  strabo_add_test(NAME reconstruction_strands2_test SOURCES tests/strands2_test.cpp LIBS strabo_reconstruction TIMEOUT 120)
endif()
if(BUILD_TESTING)
  strabo_add_test(NAME reconstruction_build_model_test SOURCES tests/build_model_test.cpp
                  LIBS strabo_reconstruction strabo_control TIMEOUT 240)
  add_dependencies(reconstruction_build_model_test strabo)
endif()
if(BUILD_TESTING)
  # End to end: reconstruct (phantom) -> strain -> register, through the CLI.
  strabo_add_test(NAME reconstruction_pipeline_test SOURCES tests/pipeline_test.cpp LIBS strabo_reconstruction TIMEOUT 240)
  add_dependencies(reconstruction_pipeline_test strabo)
endif()
if(BUILD_TESTING)
  strabo_add_test(NAME reconstruction_eyeball_test SOURCES tests/eyeball_test.cpp LIBS strabo_reconstruction TIMEOUT 120)
endif()
if(BUILD_TESTING)
  strabo_add_test(NAME reconstruction_subdivision_test SOURCES tests/subdivision_test.cpp LIBS strabo_reconstruction TIMEOUT 120)
endif()
if(BUILD_TESTING)
  strabo_add_test(NAME reconstruction_cli_eyeball_test SOURCES tests/cli_eyeball_test.cpp LIBS strabo_reconstruction TIMEOUT 120)
  add_dependencies(reconstruction_cli_eyeball_test strabo)
endif()
if(BUILD_TESTING)
  strabo_add_test(NAME reconstruction_cli_strands_test SOURCES tests/cli_strands_test.cpp LIBS strabo_reconstruction TIMEOUT 240)
  add_dependencies(reconstruction_cli_strands_test strabo)
endif()
if(BUILD_TESTING)
  # Real MRI (Colin27, skipped without mricron-data): both orbits, published cross-sections.
  strabo_add_test(NAME reconstruction_colin27_test SOURCES tests/colin27_test.cpp LIBS strabo_reconstruction TIMEOUT 240)
endif()
if(BUILD_TESTING)
  # The orbital-wall model on a phantom whose recti touch a muscle-dark wall.
  strabo_add_test(NAME reconstruction_wall_test SOURCES tests/wall_test.cpp LIBS strabo_reconstruction TIMEOUT 170)
endif()
