// The C++ side of the Python budget: one `fixate` as the Python binding runs it (static
// inverse + the command's JSON) on a built model. Compare with bench/bench_python.py:
//   build/bench/strabo_bench_api; PYTHONPATH=build/python /usr/bin/python3 bench/bench_python.py
#include <benchmark/benchmark.h>

#include "api/api.hpp"
#include "model/urdf.hpp"
#include "results/results.hpp"

using namespace strabo;

static void BM_FixateJson(benchmark::State& state) {
  const Model model = readModel(std::string(STRABO_SOURCE_DIR) + "/models/normal_idealized.urdf");
  const OrbitMechanics mech(model);
  const FixationTarget t = api::fixationTarget(15, -10, "listing");
  for (auto _ : state) benchmark::DoNotOptimize(fixationJson(mech, solveFixation(mech, t)));
}
BENCHMARK(BM_FixateJson)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
