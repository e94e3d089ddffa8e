// Tests of src/volume: NIfTI round trips with an oblique sform (oracle: the matrix and data
// written), the qform/pixdim fallbacks, DICOM series written with GDCM reading back to the
// same world coordinates (oracle: the NIfTI volume it was written from), trilinear sampling
// of a linear field (exact), and error messages on bad input.
#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <nifti1_io.h>

#include "core/error.hpp"
#include "core/log.hpp"
#include "fail_on_warning.hpp"
#include "strabo_test.hpp"
#include "volume/volume.hpp"

using strabo::test::near;
namespace fs = std::filesystem;

namespace {

fs::path tempDir(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("strabo_volume_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// Quasi-coronal, tilted, anisotropic: 0.3125 mm in-plane, 2 mm slices, rotated 20° about x
// and 10° about z, plus a small shear in the slice direction (sform can hold any affine).
strabo::Volume obliqueVolume(bool integral) {
  strabo::Volume v;
  v.nx = 23, v.ny = 17, v.nz = 6;
  v.data.resize(v.size());
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-100.f, 900.f);
  for (auto& x : v.data) x = integral ? std::round(u(rng)) : u(rng);
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(20 * M_PI / 180, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(10 * M_PI / 180, Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix();
  Eigen::Matrix3d A = R * Eigen::Vector3d(0.3125, 0.3125, 2.0).asDiagonal();
  v.voxel_to_world.setIdentity();
  v.voxel_to_world.topLeftCorner<3, 3>() = A;
  v.voxel_to_world.topRightCorner<3, 1>() << 12.5, -40.25, 7.75;
  return v;
}

}  // namespace

TEST(Volume, NiftiRoundTripKeepsObliqueSformAndData) {
  const fs::path dir = tempDir("nifti");
  const strabo::Volume v = obliqueVolume(false);
  for (const char* name : {"a.nii", "a.nii.gz"}) {
    const std::string path = (dir / name).string();
    strabo::writeNifti(path, v);
    const strabo::Volume r = strabo::readNifti(path);
    ASSERT_EQ(r.nx, v.nx);
    ASSERT_EQ(r.ny, v.ny);
    ASSERT_EQ(r.nz, v.nz);
    // sform is stored as float32: relative precision ~6e-8 on values up to ~40 mm.
    EXPECT_TRUE(near((r.voxel_to_world - v.voxel_to_world).cwiseAbs().maxCoeff(), 0.0, 1e-5))
        << name;
    for (size_t i = 0; i < v.size(); ++i) ASSERT_EQ(r.data[i], v.data[i]) << name << " voxel " << i;
    // the corner voxel's world position (independent of the matrix representation)
    EXPECT_TRUE(
        near((r.worldFromVoxel({22, 16, 5}) - v.worldFromVoxel({22, 16, 5})).norm(), 0.0, 1e-4));
  }
  fs::remove_all(dir);
}

TEST(Volume, ReadsColin27WithItsSform) {
  // /usr/share/mricron/templates/ch2.nii.gz (Debian mricron-data): 181×217×181, 1 mm, sform
  // code 4 (MNI), no qform; MNI origin (0,0,0) at voxel (90, 126, 72)
  // (docs/reference/dependencies.md).
  const std::string path = "/usr/share/mricron/templates/ch2.nii.gz";
  if (!fs::exists(path)) GTEST_SKIP() << "mricron-data not installed";
  const strabo::Volume v = strabo::readNifti(path);
  EXPECT_EQ(v.nx, 181);
  EXPECT_EQ(v.ny, 217);
  EXPECT_EQ(v.nz, 181);
  EXPECT_TRUE(near((v.spacing_mm() - Eigen::Vector3d::Ones()).norm(), 0.0, 1e-6));
  const Eigen::Vector3d o = v.voxelFromWorld(Eigen::Vector3d::Zero());
  EXPECT_TRUE(near(o.x(), 90, 1.0));
  EXPECT_TRUE(near(o.y(), 126, 1.0));
  EXPECT_TRUE(near(o.z(), 72, 1.0));
}

TEST(Volume, DicomSeriesWrittenFromNiftiReadsBackToSameWorldCoordinates) {
  const fs::path dir = tempDir("dicom");
  for (bool integral : {true, false}) {
    fs::remove_all(dir / "series");
    fs::create_directories(dir / "series");
    const strabo::Volume v = obliqueVolume(integral);
    strabo::writeNifti((dir / "v.nii.gz").string(), v);
    const strabo::Volume nii = strabo::readNifti((dir / "v.nii.gz").string());
    strabo::writeDicomSeries((dir / "series").string(), nii);
    // a non-DICOM file in the directory is skipped
    std::ofstream((dir / "series" / "README.txt").string()) << "not dicom\n";
    const strabo::Volume d = strabo::readDicomSeries((dir / "series").string());
    ASSERT_EQ(d.nx, v.nx);
    ASSERT_EQ(d.ny, v.ny);
    ASSERT_EQ(d.nz, v.nz);
    // DICOM stores positions and spacing as decimal strings (DS, ≤ 16 characters).
    for (int k : {0, 5})
      for (int j : {0, 16})
        for (int i : {0, 22}) {
          const Eigen::Vector3d ijk(i, j, k);
          EXPECT_TRUE(near((d.worldFromVoxel(ijk) - nii.worldFromVoxel(ijk)).norm(), 0.0, 1e-4))
              << "voxel " << i << "," << j << "," << k << " integral=" << integral;
        }
    // values: exact for integers; otherwise within half a quantisation step (range/65000/2)
    const double tol = integral ? 0.0 : 1000.0 / 65000.0 * 0.5 + 1e-3;
    double max_err = 0;
    for (size_t n = 0; n < v.size(); ++n)
      max_err = std::max(max_err, double(std::abs(d.data[n] - nii.data[n])));
    EXPECT_LE(max_err, tol) << "integral=" << integral;
  }
  fs::remove_all(dir);
}

TEST(Volume, TrilinearSamplingIsExactForLinearFields) {
  strabo::Volume v = obliqueVolume(false);
  const Eigen::Vector3d g(0.7, -1.3, 2.1);
  for (int k = 0; k < v.nz; ++k)
    for (int j = 0; j < v.ny; ++j)
      for (int i = 0; i < v.nx; ++i)
        v.at(i, j, k) =
            static_cast<float>(g.dot(v.worldFromVoxel({double(i), double(j), double(k)})));
  for (const Eigen::Vector3d& ijk :
       {Eigen::Vector3d(3.3, 4.7, 1.2), Eigen::Vector3d(21.9, 0.1, 4.99),
        Eigen::Vector3d(22, 16, 5)}) {
    const Eigen::Vector3d p = v.worldFromVoxel(ijk);
    EXPECT_TRUE(near(v.sampleWorld(p), g.dot(p), 1e-4, 1e-6));
  }
  EXPECT_EQ(v.sampleWorld(v.worldFromVoxel({-1, 0, 0}), -7.0), -7.0);
}

// voxelFromWorld keeps the inverse of the last matrix it saw (per thread). Oracle: the round
// trip through worldFromVoxel, on two volumes used alternately, after one is moved in place,
// and a singular matrix still throws.
TEST(Volume, VoxelFromWorldFollowsEveryChangeOfTheMatrix) {
  strabo::Volume a = obliqueVolume(false), b = a;
  b.voxel_to_world.topLeftCorner<3, 3>() *= 1.7;
  b.voxel_to_world(0, 3) += 3.0;
  const Eigen::Vector3d ijk(3.3, 4.7, 1.2);
  for (int round = 0; round < 3; ++round) {
    EXPECT_LT((a.voxelFromWorld(a.worldFromVoxel(ijk)) - ijk).norm(), 1e-12);
    EXPECT_LT((b.voxelFromWorld(b.worldFromVoxel(ijk)) - ijk).norm(), 1e-12);
    a.voxel_to_world.topLeftCorner<3, 3>() =
        Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix() *
        a.voxel_to_world.topLeftCorner<3, 3>();
    a.voxel_to_world(1, 3) -= 2.5;
  }
  strabo::Volume s = a;
  s.voxel_to_world.col(2).setZero();
  EXPECT_THROW(s.voxelFromWorld(Eigen::Vector3d::Zero()), strabo::Error);
  EXPECT_LT((a.voxelFromWorld(a.worldFromVoxel(ijk)) - ijk).norm(), 1e-12);
}

TEST(Volume, BadInputThrowsNamingTheFile) {
  const fs::path dir = tempDir("bad");
  try {
    strabo::readNifti((dir / "missing.nii").string());
    FAIL() << "no exception";
  } catch (const strabo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.nii"), std::string::npos) << e.what();
  }
  std::ofstream((dir / "junk.nii").string()) << "this is not nifti";
  EXPECT_THROW(strabo::readNifti((dir / "junk.nii").string()), strabo::Error);
  try {
    strabo::readDicomSeries(dir.string());  // holds only junk.nii
    FAIL() << "no exception";
  } catch (const strabo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("no readable DICOM"), std::string::npos) << e.what();
  }
  EXPECT_THROW(strabo::writeNifti((dir / "x.png").string(), obliqueVolume(false)), strabo::Error);
  EXPECT_THROW(strabo::writeNifti((dir / "nodir" / "x.nii").string(), obliqueVolume(false)),
               strabo::Error);
  EXPECT_FALSE(fs::exists(dir / "nodir" / "x.nii"));
  fs::remove_all(dir);
}

namespace {
// Writes a NIfTI-1 file with nifticlib directly: only a qform (or no orientation at all).
void writeRawNifti(const std::string& path, int qform_code, int sform_code) {
  int dims[8] = {3, 4, 3, 2, 1, 1, 1, 1};
  nifti_image* nim = nifti_make_new_nim(dims, DT_INT16, 1);
  for (int i = 0; i < 24; ++i)
    static_cast<int16_t*>(nim->data)[i] = static_cast<int16_t>(10 * i - 50);
  nim->scl_slope = 0.5f, nim->scl_inter = 3.0f;
  nim->pixdim[1] = nim->dx = 0.5f, nim->pixdim[2] = nim->dy = 0.6f, nim->pixdim[3] = nim->dz = 2.0f;
  nim->qform_code = qform_code, nim->sform_code = sform_code;
  // 30° about z: quaternion (a, b, c, d) = (cos 15°, 0, 0, sin 15°); qfac = −1 (left-handed)
  nim->quatern_b = 0, nim->quatern_c = 0, nim->quatern_d = static_cast<float>(std::sin(M_PI / 12));
  nim->qoffset_x = 10, nim->qoffset_y = -20, nim->qoffset_z = 30, nim->qfac = -1;
  nifti_set_filenames(nim, path.c_str(), 0, 1);
  nifti_image_write(nim);
  nifti_image_free(nim);
}
}  // namespace

TEST(Volume, NiftiQformAndPixdimFallbacks) {
  // Oracle: NIfTI-1 "method 2" x = R · diag(dx, dy, qfac·dz) · ijk + offset, with R the
  // rotation of the quaternion; "method 1" (both codes 0): diag(pixdim), with a warning.
  const fs::path dir = tempDir("qform");
  const std::string q = (dir / "q.nii").string(), none = (dir / "none.nii").string();
  writeRawNifti(q, 1, 0);
  writeRawNifti(none, 0, 0);
  const strabo::Volume vq = strabo::readNifti(q);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d A = R * Eigen::Vector3d(0.5, 0.6, -2.0).asDiagonal();
  EXPECT_TRUE(near((vq.voxel_to_world.topLeftCorner<3, 3>() - A).cwiseAbs().maxCoeff(), 0.0, 1e-6));
  EXPECT_TRUE(near((vq.voxel_to_world.topRightCorner<3, 1>() - Eigen::Vector3d(10, -20, 30)).norm(),
                   0.0, 1e-6));
  // scl_slope / scl_inter applied: raw 10·i − 50 → 0.5·raw + 3
  EXPECT_EQ(vq.data[0], 0.5f * -50 + 3.0f);
  EXPECT_EQ(vq.data[23], 0.5f * 180 + 3.0f);
  strabo::resetWarningCount();
  strabo::test::ExpectWarnings expect;  // orientation unknown: pixdim only
  const strabo::Volume vn = strabo::readNifti(none);
  EXPECT_EQ(strabo::warningCount(), 1);
  EXPECT_EQ(expect.seen(), 1);
  EXPECT_TRUE(near((vn.voxel_to_world.topLeftCorner<3, 3>() -
                    Eigen::Vector3d(0.5, 0.6, 2.0).asDiagonal().toDenseMatrix())
                       .norm(),
                   0.0, 1e-7));
  fs::remove_all(dir);
}

TEST(Volume, DicomSeriesWithBadSpacingOrDuplicatesIsRejected) {
  const fs::path dir = tempDir("dicom_bad");
  strabo::Volume v = obliqueVolume(true);
  strabo::writeDicomSeries(dir.string(), v);
  // a copy of one slice: two slices share a position
  fs::copy_file(dir / "slice_0002.dcm", dir / "slice_dup.dcm");
  try {
    strabo::readDicomSeries(dir.string());
    FAIL() << "no exception";
  } catch (const strabo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("same ImagePositionPatient"), std::string::npos)
        << e.what();
  }
  fs::remove(dir / "slice_dup.dcm");
  // a missing slice: non-uniform spacing
  fs::remove(dir / "slice_0003.dcm");
  try {
    strabo::readDicomSeries(dir.string());
    FAIL() << "no exception";
  } catch (const strabo::Error& e) {
    EXPECT_NE(std::string(e.what()).find("not uniform"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}
