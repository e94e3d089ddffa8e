# strabo_add_test(NAME <name> SOURCES <files...> LIBS <targets...> [TIMEOUT s]
#                 [LABELS fast|slow|mri ...] [QP_CROSSCHECK] [ONE_PROCESS] [PROPERTIES <prop value>...])
# One helper for every GoogleTest suite: links gtest_main and the shared test support,
# registers each TEST with CTest, and runs it from the source tree's tests/ directory so
# data files resolve. STRABO_SOURCE_DIR is defined for tests that need paths.
#
# LABELS (default slow: a suite joins the fast set once its time is measured): fast - the
# developer's loop, `ctest -L fast` (the whole fast set in under a minute on 2 cores); slow -
# long simulations and sweeps; mri - needs or reconstructs MRI volumes. PROPERTIES are added
# to every discovered test (e.g. FIXTURES_REQUIRED, ENVIRONMENT). ONE_PROCESS registers the
# whole executable as one CTest test (named <name>), so an expensive result its tests share (a
# function-local static) is computed once per suite instead of once per test. QP_CROSSCHECK (with -DSTRABO_QP_CROSSCHECK_TESTS=ON) registers the suite a second time (prefix
# "qp_crosscheck:", label slow) with STRABO_QP_CROSSCHECK=1e-8: every QP the tests pose is
# solved by both Ipopt and the exact active set, and an objective difference above 1e-8 fails the test.
include(GoogleTest)
option(STRABO_QP_CROSSCHECK_TESTS "Register the QP_CROSSCHECK suites a second time with both QP solvers (slow; off in the default run)" OFF)
function(strabo_add_test)
  if(NOT BUILD_TESTING)
    return()
  endif()
  cmake_parse_arguments(T "QP_CROSSCHECK;ONE_PROCESS" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS;PROPERTIES" ${ARGN})
  find_package(GTest REQUIRED)
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} strabo_test_support GTest::gtest_main)
  target_compile_definitions(${T_NAME} PRIVATE
    STRABO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    STRABO_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  if(NOT T_LABELS)
    set(T_LABELS slow)
  endif()
  if(T_ONE_PROCESS)
    add_test(NAME ${T_NAME} COMMAND ${T_NAME} WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}")
    set_tests_properties(${T_NAME} PROPERTIES TIMEOUT ${T_TIMEOUT} LABELS "${T_LABELS}" ${T_PROPERTIES})
    return()
  endif()
  gtest_discover_tests(${T_NAME}
    WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
    DISCOVERY_TIMEOUT 60
    TEST_LIST ${T_NAME}_TESTS
    PROPERTIES TIMEOUT ${T_TIMEOUT} ${T_PROPERTIES})
  # The labels are set by a script CTest reads after the discovered list: gtest_discover_tests
  # flattens its PROPERTIES, so a test with two labels ("slow;mri") cannot be given them there.
  set(_labels_file "${CMAKE_CURRENT_BINARY_DIR}/${T_NAME}_labels.cmake")
  file(WRITE "${_labels_file}"
       "if(${T_NAME}_TESTS)\n  set_tests_properties(\${${T_NAME}_TESTS} PROPERTIES LABELS \"${T_LABELS}\")\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${_labels_file}")
  if(T_QP_CROSSCHECK AND STRABO_QP_CROSSCHECK_TESTS)
    gtest_discover_tests(${T_NAME}
      TEST_PREFIX "qp_crosscheck:"
      WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
      DISCOVERY_TIMEOUT 60
      PROPERTIES TIMEOUT ${T_TIMEOUT} LABELS "slow;qp_crosscheck" ENVIRONMENT "STRABO_QP_CROSSCHECK=1e-8"
                 ${T_PROPERTIES})
  endif()
endfunction()
