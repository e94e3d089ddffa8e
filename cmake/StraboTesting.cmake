# strabo_add_test(NAME <name> SOURCES <files...> LIBS <targets...> [ONE_PROCESS]
#                 [PROPERTIES <prop value>...])
# One helper for every GoogleTest suite: links gtest_main and the shared test support,
# registers each TEST with CTest, and runs it from the source tree's tests/ directory so
# data files resolve. STRABO_SOURCE_DIR is defined for tests that need paths. PROPERTIES are
# added to every discovered test (e.g. FIXTURES_REQUIRED, ENVIRONMENT, LABELS). ONE_PROCESS
# registers the whole executable as one CTest test (named <name>), so an expensive result its
# tests share (a function-local static) is computed once per suite instead of once per test.
include(GoogleTest)
function(strabo_add_test)
  if(NOT BUILD_TESTING)
    return()
  endif()
  cmake_parse_arguments(T "ONE_PROCESS" "NAME;TIMEOUT" "SOURCES;LIBS;PROPERTIES" ${ARGN})
  find_package(GTest REQUIRED)
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} strabo_test_support GTest::gtest_main)
  target_compile_definitions(${T_NAME} PRIVATE
    STRABO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    STRABO_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  if(T_ONE_PROCESS)
    add_test(NAME ${T_NAME} COMMAND ${T_NAME} WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}")
    set_tests_properties(${T_NAME} PROPERTIES TIMEOUT ${T_TIMEOUT} ${T_PROPERTIES})
    return()
  endif()
  gtest_discover_tests(${T_NAME}
    WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
    DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT ${T_TIMEOUT} ${T_PROPERTIES})
endfunction()
