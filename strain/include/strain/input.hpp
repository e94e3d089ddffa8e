// Reading the tissue for `strabo strain`: a closed mesh (OBJ, PLY, STL) or a binary mask
// (NIfTI .nii / .nii.gz: voxels with value > 0.5 are tissue), and marker CSV files.
#pragma once
#include <Eigen/Core>

#include <string>
#include <vector>

#include "strain/solid.hpp"

namespace strabo::strain {

/// True if the build can read NIfTI masks (strabo_volume was available).
bool haveMaskSupport();

/// Loads a mesh or mask by extension. @throws Error naming the file (missing, malformed, not
/// closed, empty mask, or NIfTI without mask support in this build).
Solid loadSolid(const std::string& path);

/// Reads markers from CSV with header `id,x,y,z` (mm). @throws Error naming the file/line.
void readMarkers(const std::string& path, std::vector<std::string>* ids,
                 std::vector<Eigen::Vector3d>* positions_mm);

}  // namespace strabo::strain
