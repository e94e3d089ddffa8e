// Writes small valid NIfTI (.nii, .nii.gz) and DICOM slices, each prefixed with the format byte
// fuzz_volume expects, as the seed corpus: scripts/fuzz runs it (no binary files in git).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "volume/volume.hpp"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_volume_seeds DIR\n");
    return 2;
  }
  const fs::path out = argv[1];
  fs::create_directories(out / "tmp");
  auto emit = [&](const fs::path& file, char kind, const std::string& name) {
    std::ifstream in(file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(out / name, std::ios::binary) << kind << bytes;
  };
  for (int n : {2, 5}) {
    strabo::Volume v;
    v.nx = n;
    v.ny = n + 1;
    v.nz = 3;
    v.data.resize(v.size());
    for (std::size_t i = 0; i < v.data.size(); ++i) v.data[i] = static_cast<float>(i % 7) * 0.5f;
    v.voxel_to_world.diagonal().head<3>() << 0.5, 0.6, 2.0;
    const std::string tag = std::to_string(n);
    strabo::writeNifti((out / "tmp" / "v.nii").string(), v);
    emit(out / "tmp" / "v.nii", '\0', "nii_" + tag);
    strabo::writeNifti((out / "tmp" / "v.nii.gz").string(), v);
    emit(out / "tmp" / "v.nii.gz", '\1', "niigz_" + tag);
    v.nz = 1;
    v.data.resize(v.size());
    strabo::writeDicomSeries((out / "tmp").string(), v);
    emit(out / "tmp" / "slice_0000.dcm", '\2', "dcm_" + tag);
  }
  fs::remove_all(out / "tmp");
  return 0;
}
