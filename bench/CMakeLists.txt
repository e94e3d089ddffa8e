# Benchmarks (Google Benchmark). Not run by CTest: timing never decides pass/fail.
#   build/bench/strabo_bench --benchmark_counters_tabular=true
add_executable(strabo_bench bench_plant.cpp)
target_link_libraries(strabo_bench PRIVATE strabo_clinic benchmark::benchmark)
target_compile_definitions(strabo_bench PRIVATE STRABO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
