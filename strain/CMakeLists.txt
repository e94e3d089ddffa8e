# strain/: longitudinal strain estimation (medial axis, equal-volume segmentation, Eqs 4.1-4.2),
# sensitivity studies (§4.3.2) and physically consistent registration (§4.4, Eq 4.4).
# Depends on strabo_core (and Ipopt for the registration QP). The tests for core/mesh live
# here too (their owner works in this folder).

add_library(strabo_strain STATIC
  ${CMAKE_CURRENT_SOURCE_DIR}/src/solid.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/medial_axis.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/strain.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/synthetic.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/sensitivity.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/plot.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/input.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/registration.cpp)
add_library(strabo::strain ALIAS strabo_strain)
target_include_directories(strabo_strain PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(strabo_strain PUBLIC strabo_core PRIVATE strabo_plot strabo_optim)
# NIfTI masks through strabo_volume (src/volume/CMakeLists.txt, built with the reconstruction
# option): generator expressions resolve it at generate time, and without it
# (STRABO_WITH_RECONSTRUCTION=OFF) mask input reports a clear error.
target_link_libraries(strabo_strain PRIVATE $<TARGET_NAME_IF_EXISTS:strabo_volume>)
target_compile_definitions(strabo_strain PRIVATE $<$<TARGET_EXISTS:strabo_volume>:STRAIN_HAVE_VOLUME>)

target_sources(strabo PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/cli/cmd_strain.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cli/cmd_strain_sensitivity.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cli/cmd_register.cpp)
target_link_libraries(strabo PRIVATE strabo_strain)

strabo_add_test(NAME strain_mesh_tests SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_mesh.cpp
                LIBS strabo_core TIMEOUT 120 LABELS fast)
strabo_add_test(NAME strain_tests SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_strain.cpp
                LIBS strabo_strain TIMEOUT 300 LABELS fast)
strabo_add_test(NAME strain_sensitivity_tests SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_sensitivity.cpp
                LIBS strabo_strain TIMEOUT 300 LABELS slow)
strabo_add_test(NAME strain_registration_tests SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_registration.cpp
                LIBS strabo_strain TIMEOUT 300 LABELS fast)
strabo_add_test(NAME strain_cli_tests SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_strain_cli.cpp
                LIBS strabo_strain $<TARGET_NAME_IF_EXISTS:strabo_volume> TIMEOUT 300 LABELS slow)
if(TARGET strain_cli_tests)
  target_compile_definitions(strain_cli_tests PRIVATE $<$<TARGET_EXISTS:strabo_volume>:STRAIN_HAVE_VOLUME>)
  add_dependencies(strain_cli_tests strabo)  # the tests run the built CLI
endif()

if(BUILD_BENCHMARKS)
  find_package(benchmark QUIET)  # the top level finds it only after this folder
endif()
if(BUILD_BENCHMARKS AND TARGET benchmark::benchmark)
  add_executable(strain_bench ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_strain.cpp)
  target_include_directories(strain_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  target_link_libraries(strain_bench PRIVATE strabo_strain benchmark::benchmark)
endif()
