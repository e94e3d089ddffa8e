# strabo_add_test(NAME <name> SOURCES <files...> LIBS <targets...>)
# One helper for every GoogleTest suite: links gtest_main and the shared test support,
# registers each TEST with CTest, and runs it from the source tree's tests/ directory so
# data files resolve. STRABO_SOURCE_DIR is defined for tests that need paths.
include(GoogleTest)
function(strabo_add_test)
  if(NOT BUILD_TESTING)
    return()
  endif()
  cmake_parse_arguments(T "" "NAME;TIMEOUT" "SOURCES;LIBS" ${ARGN})
  find_package(GTest REQUIRED)
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} strabo_test_support GTest::gtest_main)
  target_compile_definitions(${T_NAME} PRIVATE
    STRABO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    STRABO_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  gtest_discover_tests(${T_NAME}
    WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
    DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT ${T_TIMEOUT})
endfunction()
