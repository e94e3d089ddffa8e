// `strabo eyeball` end to end on the synthetic T2 stacks of synthetic_globe.hpp (a globe with a
// corneal cap, the sagittal scan moved by a known rigid transform), written as NIfTI files.
// Oracles: the known shape and motion. Tolerances: ICP translation within 0.3 mm of −R_mᵀt_m
// (as in eyeball_test.cpp; measured 0.02 mm), the ellipsoid centre within 0.6 mm of the
// globe's (the cap pulls the fitted ellipsoid forward: measured 0.41 mm), the written surface within 0.1 mm RMS of
// the true surface (measured 0.036) and its volume within 1 % of the true volume (grid count at
// 0.2 mm, whose own error is < 0.1 %; measured +0.18 %); the control mesh is written; the JSON residuals are those of the fit
// (surface rms_mm < 0.1 mm). Exit codes: 0 on success, 1 on a missing input (message names the
// file, nothing written), 2 on usage errors.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/json.hpp"
#include "core/mesh.hpp"
#include "strabo_test.hpp"
#include "synthetic_globe.hpp"
#include "volume/volume.hpp"

namespace fs = std::filesystem;
using namespace strabo::recon;

namespace {

int runCli(const std::string& args, std::string* err = nullptr) {
  const fs::path log = fs::temp_directory_path() / ("strabo_cli_eyeball_err_" + std::to_string(::getpid()));
  const std::string cmd = strabo::test::cliPath() + " eyeball " + args + " >/dev/null 2>" + log.string();
  const int rc = std::system(cmd.c_str());
  if (err) {
    std::ifstream f(log);
    std::stringstream ss;
    ss << f.rdbuf();
    *err = ss.str();
  }
  fs::remove(log);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

double trueVolume() {
  const double h = 0.2;
  long n = 0;
  for (double x = -18; x <= 18; x += h)
    for (double y = -18; y <= 18; y += h)
      for (double z = -18; z <= 18; z += h)
        n += synth::inside(synth::kCenter + Eigen::Vector3d(x + h / 2, y + h / 2, z + h / 2), true);
  return n * h * h * h;
}

}  // namespace

TEST(ReconCliEyeball, HelpAndUsageErrors) {
  const std::string never = (fs::temp_directory_path() / ("strabo_cli_eyeball_never_" + std::to_string(::getpid()))).string();
  EXPECT_EQ(runCli("--help"), 0);
  EXPECT_EQ(runCli("a.nii b.nii"), 2);                                 // --out missing
  EXPECT_EQ(runCli("a.nii --out " + never), 2);                        // sagittal missing
  EXPECT_EQ(runCli("a.nii b.nii --surface bspline --out " + never), 2);
  EXPECT_EQ(runCli("a.nii b.nii --smoothness -1 --out " + never), 2);
  EXPECT_FALSE(fs::exists(never));
}

TEST(ReconCliEyeball, WritesTheEyeballOfTheSyntheticStacks) {
  const fs::path dir = fs::temp_directory_path() / ("strabo_cli_eyeball_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string cor = (dir / "cor.nii.gz").string(), sag = (dir / "sag.nii.gz").string();
  strabo::writeNifti(cor, synth::coronal(true));
  strabo::writeNifti(sag, synth::sagittal(true));

  // a missing input: exit 1, the message names the file, no output directory
  std::string err;
  EXPECT_EQ(runCli(cor + " " + (dir / "missing.nii.gz").string() + " --out " + (dir / "bad").string(), &err), 1);
  EXPECT_NE(err.find("missing.nii.gz"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "bad"));
  // a stack without a globe (constant image): exit 1, nothing written
  strabo::Volume flat = synth::coronal(false);
  for (auto& x : flat.data) x = 0.5f;
  strabo::writeNifti((dir / "flat.nii.gz").string(), flat);
  EXPECT_EQ(runCli(cor + " " + (dir / "flat.nii.gz").string() + " --out " + (dir / "bad").string(), &err), 1);
  EXPECT_NE(err.find("sagittal"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "bad"));

  const fs::path out = dir / "eye";
  ASSERT_EQ(runCli(cor + " " + sag + " --out " + out.string()), 0);
  const strabo::Json j = strabo::readJsonFile((out / "eyeball.json").string());
  const Eigen::Matrix3d R_expected = synth::misRotation().transpose();
  const Eigen::Vector3d t_expected = -R_expected * synth::kMisT;
  Eigen::Vector3d t, c;
  for (int i = 0; i < 3; ++i) {
    t(i) = j["icp"]["translation_mm"][i].get<double>();
    c(i) = j["ellipsoid"]["center_mm"][i].get<double>();
  }
  std::printf("eyeball CLI: ICP translation error %.3f mm, ellipsoid centre error %.3f mm, surface %s RMS %.4f mm\n",
              (t - t_expected).norm(), (c - synth::kCenter).norm(), j["surface"]["kind"].get<std::string>().c_str(),
              j["surface"]["rms_mm"].get<double>());
  EXPECT_LT((t - t_expected).norm(), 0.3);
  EXPECT_LT((c - synth::kCenter).norm(), 0.6);
  EXPECT_EQ(j["surface"]["kind"], "loop_subdivision");
  EXPECT_LT(j["surface"]["rms_mm"].get<double>(), 0.1);
  EXPECT_TRUE(fs::exists(out / j["surface"]["control_mesh"].get<std::string>()));

  const strabo::TriangleMesh m = strabo::readMesh((out / j["surface"]["mesh"].get<std::string>()).string());
  std::string why;
  EXPECT_TRUE(strabo::isClosedManifold(m, &why)) << why;
  double ss = 0;
  for (const auto& v : m.vertices) ss += std::pow(synth::distanceToTruth(v, true), 2);
  const double rms = std::sqrt(ss / m.vertices.size());
  const double vol = strabo::meshVolume(m), vol_true = trueVolume();
  std::printf("eyeball CLI: surface to truth %.4f mm RMS; volume %.1f mm3 vs %.1f (%.2f %%)\n", rms, vol, vol_true,
              100 * (vol / vol_true - 1));
  EXPECT_LT(rms, 0.1);
  EXPECT_TRUE(strabo::test::near(vol, vol_true, 0.0, 0.01));

  // --surface ellipsoid writes the ellipsoid mesh
  ASSERT_EQ(runCli(cor + " " + sag + " --surface ellipsoid --out " + (dir / "ell").string()), 0);
  const strabo::Json je = strabo::readJsonFile((dir / "ell" / "eyeball.json").string());
  EXPECT_EQ(je["surface"]["kind"], "ellipsoid");
  EXPECT_FALSE(fs::exists(dir / "ell" / "eyeball_control.obj"));
  fs::remove_all(dir);
}
