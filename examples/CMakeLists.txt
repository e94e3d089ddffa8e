# Examples: each builds and runs in CTest with short-run arguments.
add_executable(example_step_response step_response.cpp)
target_link_libraries(example_step_response PRIVATE strabo_control)
if(BUILD_TESTING)
  add_test(NAME example_step_response
           COMMAND example_step_response ${PROJECT_SOURCE_DIR}/models/normal_idealized.urdf 15 1.5)
  # The example checks its own result (settles within 0.5° of the static solution) and exits 1 otherwise.
endif()
