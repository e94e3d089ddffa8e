# libFuzzer targets (clang; configure with -DSTRABO_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++).
# Run them with scripts/fuzz (a fixed time each in CI, longer on demand); seeds are the
# repository's own files (scripts/fuzz collects them) plus fuzz/seeds/.
function(strabo_add_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()
strabo_add_fuzzer(fuzz_model strabo_model)
strabo_add_fuzzer(fuzz_csv strabo_core)
strabo_add_fuzzer(fuzz_mesh strabo_core)
if(TARGET strabo_volume)
  strabo_add_fuzzer(fuzz_volume strabo_volume)
endif()
if(TARGET strabo_volume)
  add_executable(make_volume_seeds make_volume_seeds.cpp)
  target_link_libraries(make_volume_seeds PRIVATE strabo_volume)
endif()
