// Timing of a strain estimate on ~100k-triangle meshes (target: under 1 s). Two phantoms
// (tests/phantoms.hpp) tessellated with 250 × 200 quads → 100,500 triangles each.
#include <benchmark/benchmark.h>

#include "phantoms.hpp"
#include "strain/strain.hpp"

namespace {

void BM_StrainEstimate100kTriangles(benchmark::State& state) {
  strabo::test::Phantom ph;
  ph.n_around = 250;
  ph.n_along = 200;
  ph.R = state.range(0);  // 0 = straight, 25 = curved
  const strabo::strain::Solid ref = strabo::strain::Solid::fromMesh(ph.mesh(false), "ref");
  const strabo::strain::Solid def = strabo::strain::Solid::fromMesh(ph.mesh(true), "def");
  state.counters["triangles_each"] = double(ref.mesh().faces.size());
  strabo::strain::StrainOptions opt;
  opt.segments = 20;
  for (auto _ : state) {
    auto r = strabo::strain::estimateStrain(ref, def, opt);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_StrainEstimate100kTriangles)->Arg(0)->Arg(25)->Unit(benchmark::kMillisecond);

void BM_ClosedManifoldAndVolume100k(benchmark::State& state) {
  strabo::test::Phantom ph;
  ph.n_around = 250;
  ph.n_along = 200;
  const strabo::TriangleMesh m = ph.mesh(false);
  for (auto _ : state) {
    benchmark::DoNotOptimize(strabo::isClosedManifold(m));
    benchmark::DoNotOptimize(strabo::meshVolume(m));
  }
}
BENCHMARK(BM_ClosedManifoldAndVolume100k)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
