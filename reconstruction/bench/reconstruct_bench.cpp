// Timing of one orbit reconstruction (target when written: < 30 s on one core) on the synthetic
// phantom (0.3125 mm × 2 mm, 205 × 205 × 23 voxels) and, if installed, the Colin27 head
// (1 mm, 181 × 217 × 181). For the one-core figure pin it to one core:
//   taskset -c 0 build-<you>/reconstruction/reconstruction_bench
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <filesystem>

#include "phantom.hpp"
#include "reconstruct.hpp"

using namespace strabo::recon;

static void BM_ReconstructPhantomOrbit(benchmark::State& state) {
  PhantomOptions o;
  o.placement.globe_center_mm = Eigen::Vector3d(31.0, 42.0, -28.0);
  const Phantom p = makePhantom(perturbedAnatomy(defaultOrbitAnatomy(), 2), o);
  for (auto _ : state) {
    Reconstruction r = reconstruct(p.volume, ReconstructOptions{});
    benchmark::DoNotOptimize(r.globe.radius_mm);
  }
}
BENCHMARK(BM_ReconstructPhantomOrbit)->Unit(benchmark::kSecond)->Iterations(1);

static void BM_ReconstructColin27RightOrbit(benchmark::State& state) {
  const std::string path = "/usr/share/mricron/templates/ch2.nii.gz";
  if (!std::filesystem::exists(path)) {
    state.SkipWithError("mricron-data not installed");
    return;
  }
  const strabo::Volume v = strabo::readNifti(path);
  for (auto _ : state) {
    Reconstruction r = reconstruct(v, ReconstructOptions{});
    benchmark::DoNotOptimize(r.globe.radius_mm);
  }
}
BENCHMARK(BM_ReconstructColin27RightOrbit)->Unit(benchmark::kSecond)->Iterations(1);

BENCHMARK_MAIN();
