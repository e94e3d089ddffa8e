// NIfTI-1 reading/writing through nifticlib's libniftiio (never libnifti2: same symbol names,
// different struct layouts — see docs/reference/dependencies.md).
#include <nifti1_io.h>

#include <cmath>
#include <filesystem>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "core/error.hpp"
#include "core/io.hpp"
#include "core/log.hpp"
#include "volume/volume.hpp"

namespace strabo {

namespace {

struct NiftiDeleter {
  void operator()(nifti_image* p) const { nifti_image_free(p); }
};
using NiftiPtr = std::unique_ptr<nifti_image, NiftiDeleter>;

Eigen::Matrix4d toEigen(const mat44& m) {
  Eigen::Matrix4d e;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) e(r, c) = m.m[r][c];
  return e;
}

template <typename T>
void convert(const void* src, size_t n, std::vector<float>& dst) {
  const T* p = static_cast<const T*>(src);
  for (size_t i = 0; i < n; ++i) dst[i] = static_cast<float>(p[i]);
}

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

Volume readNifti(const std::string& path) {
  nifti_set_debug_level(0);
  if (!nifti_is_complete_filename(path.c_str()) || nifti_validfilename(path.c_str()) == 0)
    throw Error("cannot read image '" + path + "': expected a .nii, .nii.gz or .hdr/.img file");
  {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) throw Error("cannot read image '" + path + "': no such file or not readable");
    std::fclose(f);
  }
  NiftiPtr nim(nifti_image_read(path.c_str(), 1));
  if (!nim || !nim->data)
    throw Error("cannot read image '" + path + "': not a valid NIfTI-1 file (or truncated)");
  if (nim->ndim < 3 || nim->nx < 1 || nim->ny < 1 || nim->nz < 1)
    throw Error("image '" + path + "': expected a 3-D volume, got " + std::to_string(nim->ndim) +
                " dimension(s)");
  int nvol = 1;
  for (int d = 4; d <= nim->ndim && d <= 7; ++d) nvol *= std::max(1, nim->dim[d]);
  if (nvol > 1)
    logWarning("image '" + path + "' has " + std::to_string(nvol) + " volumes; using the first");
  Volume v;
  v.nx = nim->nx;
  v.ny = nim->ny;
  v.nz = nim->nz;
  const size_t n = v.size();
  v.data.resize(n);
  switch (nim->datatype) {
    case DT_UINT8: convert<uint8_t>(nim->data, n, v.data); break;
    case DT_INT8: convert<int8_t>(nim->data, n, v.data); break;
    case DT_INT16: convert<int16_t>(nim->data, n, v.data); break;
    case DT_UINT16: convert<uint16_t>(nim->data, n, v.data); break;
    case DT_INT32: convert<int32_t>(nim->data, n, v.data); break;
    case DT_UINT32: convert<uint32_t>(nim->data, n, v.data); break;
    case DT_INT64: convert<int64_t>(nim->data, n, v.data); break;
    case DT_UINT64: convert<uint64_t>(nim->data, n, v.data); break;
    case DT_FLOAT32: convert<float>(nim->data, n, v.data); break;
    case DT_FLOAT64: convert<double>(nim->data, n, v.data); break;
    default:
      throw Error("image '" + path + "': unsupported NIfTI datatype " +
                  nifti_datatype_string(nim->datatype) + " (expected a real scalar type)");
  }
  if (nim->scl_slope != 0.0f && std::isfinite(nim->scl_slope) &&
      !(nim->scl_slope == 1.0f && nim->scl_inter == 0.0f)) {
    const float a = nim->scl_slope, b = std::isfinite(nim->scl_inter) ? nim->scl_inter : 0.0f;
    for (auto& x : v.data) x = a * x + b;
  }
  if (nim->sform_code > 0) {
    v.voxel_to_world = toEigen(nim->sto_xyz);
  } else if (nim->qform_code > 0) {
    v.voxel_to_world = toEigen(nim->qto_xyz);
  } else {
    logWarning("image '" + path + "' has neither sform nor qform (codes 0): orientation unknown, " +
               "using voxel sizes only (pixdim) — world coordinates are not the scanner's");
    v.voxel_to_world.setIdentity();
    for (int d = 0; d < 3; ++d) v.voxel_to_world(d, d) = nim->pixdim[d + 1] > 0 ? nim->pixdim[d + 1] : 1.0;
  }
  return v;
}

void writeNifti(const std::string& path, const Volume& volume) {
  if (!(endsWith(path, ".nii") || endsWith(path, ".nii.gz")))
    throw Error("cannot write image '" + path + "': expected a .nii or .nii.gz file name");
  if (volume.nx < 1 || volume.ny < 1 || volume.nz < 1 || volume.data.size() != volume.size())
    throw Error("cannot write image '" + path + "': volume size and data do not match");
  {
    const std::string parent = std::filesystem::path(path).parent_path().string();
    std::error_code ec;
    if (!parent.empty() && !std::filesystem::is_directory(parent, ec))
      throw Error("cannot write image '" + path + "': directory '" + parent + "' does not exist");
  }
  nifti_set_debug_level(0);
  int dims[8] = {3, volume.nx, volume.ny, volume.nz, 1, 1, 1, 1};
  NiftiPtr nim(nifti_make_new_nim(dims, DT_FLOAT32, 0));
  if (!nim) throw Error("cannot write image '" + path + "': out of memory");
  nim->data = std::malloc(volume.data.size() * sizeof(float));
  std::memcpy(nim->data, volume.data.data(), volume.data.size() * sizeof(float));
  const Eigen::Vector3d sp = volume.spacing_mm();
  nim->dx = nim->pixdim[1] = static_cast<float>(sp(0));
  nim->dy = nim->pixdim[2] = static_cast<float>(sp(1));
  nim->dz = nim->pixdim[3] = static_cast<float>(sp(2));
  nim->xyz_units = NIFTI_UNITS_MM;
  nim->sform_code = NIFTI_XFORM_SCANNER_ANAT;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) nim->sto_xyz.m[r][c] = static_cast<float>(volume.voxel_to_world(r, c));
  nim->sto_ijk = nifti_mat44_inverse(nim->sto_xyz);
  nim->qform_code = NIFTI_XFORM_SCANNER_ANAT;
  float qb, qc, qd, qx, qy, qz, dx, dy, dz, qfac;
  nifti_mat44_to_quatern(nim->sto_xyz, &qb, &qc, &qd, &qx, &qy, &qz, &dx, &dy, &dz, &qfac);
  nim->quatern_b = qb, nim->quatern_c = qc, nim->quatern_d = qd;
  nim->qoffset_x = qx, nim->qoffset_y = qy, nim->qoffset_z = qz, nim->qfac = qfac;
  nim->qto_xyz = nifti_quatern_to_mat44(qb, qc, qd, qx, qy, qz, dx, dy, dz, qfac);
  nim->qto_ijk = nifti_mat44_inverse(nim->qto_xyz);
  AtomicOutput out(path);
  if (nifti_set_filenames(nim.get(), out.tempPath().c_str(), 0, 1) != 0)
    throw Error("cannot write image '" + path + "': bad file name");
  nifti_image_write(nim.get());
  out.commit();
}

}  // namespace strabo
