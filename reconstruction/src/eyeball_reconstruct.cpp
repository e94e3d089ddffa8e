#include "eyeball_reconstruct.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <filesystem>

#include "core/error.hpp"
#include "core/json.hpp"
#include "core/log.hpp"
#include "core/mesh.hpp"

namespace strabo::recon {

EyeballReconstruction reconstructEyeball(const Volume& coronal, const Volume& sagittal, const EyeballOptions& opt,
                                         const std::function<void(int, int)>& progress) {
  const int total = opt.subdivision ? 5 : 4;
  int done = 0;
  auto step = [&] {
    if (progress) progress(++done, total);
  };
  EyeballReconstruction r;
  auto segment = [&](const Volume& v, const char* which) {
    try {
      return segmentEyeballStack(v, opt.segmentation);
    } catch (const Error& e) {
      throw Error(std::string("eyeball: the ") + which + " stack: " + e.what());
    }
  };
  r.coronal = segment(coronal, "coronal");
  step();
  r.sagittal = segment(sagittal, "sagittal");
  step();
  logInfo("eyeball: " + std::to_string(r.coronal.points.size()) + " coronal boundary points on " +
          std::to_string(r.coronal.slices_used) + " slices, " + std::to_string(r.sagittal.points.size()) +
          " sagittal on " + std::to_string(r.sagittal.slices_used));
  try {
    r.icp = icpAlign(r.sagittal.points, r.coronal.points, opt.icp);
  } catch (const Error& e) {
    throw Error(std::string("eyeball: registering the sagittal onto the coronal points: ") + e.what());
  }
  if (!r.icp.converged)
    logWarning("eyeball: ICP stopped after " + std::to_string(r.icp.iterations) + " iterations without converging");
  step();
  r.merged = r.coronal.points;
  for (const auto& q : r.sagittal.points) r.merged.push_back(r.icp.R * q + r.icp.t);
  r.ellipsoid = fitEllipsoid(r.merged);
  r.surface = ellipsoidMesh(r.ellipsoid, 4);
  step();
  if (opt.subdivision) {
    r.loop = fitLoopSurface(r.merged, r.ellipsoid, opt.loop);
    r.has_subdivision = true;
    r.surface = r.loop.surface;
    step();
  }
  std::string why;
  if (!isClosedManifold(r.surface, &why) || !(meshVolume(r.surface) > 0))
    throw Error("eyeball: the fitted surface is not a closed outward mesh" + (why.empty() ? std::string() : ": " + why));
  return r;
}

namespace {

Json vec(const Eigen::Vector3d& p, int d = 4) { return Json::array({roundTo(p.x(), d), roundTo(p.y(), d), roundTo(p.z(), d)}); }

Json segmentationJson(const EyeballSegmentation& s, const std::string& input) {
  double thr = std::nan("");
  for (double t : s.thresholds)
    if (!std::isnan(t)) {
      thr = t;
      break;
    }
  return {{"input", input}, {"points", s.points.size()}, {"slices_used", s.slices_used}, {"threshold", roundTo(thr, 5)}};
}

}  // namespace

void writeEyeball(const std::string& dir, const EyeballReconstruction& r, const EyeballOptions& opt,
                  const std::string& coronal_input, const std::string& sagittal_input) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error("cannot create output directory '" + dir + "': " + ec.message());
  Json j;
  j["coronal"] = segmentationJson(r.coronal, coronal_input);
  j["sagittal"] = segmentationJson(r.sagittal, sagittal_input);
  Json R = Json::array();
  for (int i = 0; i < 3; ++i) R.push_back(Json::array({roundTo(r.icp.R(i, 0), 8), roundTo(r.icp.R(i, 1), 8), roundTo(r.icp.R(i, 2), 8)}));
  const Eigen::AngleAxisd aa(r.icp.R);
  j["icp"] = {{"moving", "sagittal"},
              {"fixed", "coronal"},
              {"rotation", R},
              {"translation_mm", vec(r.icp.t)},
              {"rotation_deg", roundTo(aa.angle() * 180 / M_PI, 4)},
              {"rotation_axis", vec(aa.angle() > 0 ? Eigen::Vector3d(aa.axis()) : Eigen::Vector3d::UnitZ())},
              {"iterations", r.icp.iterations},
              {"converged", r.icp.converged},
              {"correspondences", r.icp.correspondences},
              {"rms_mm", roundTo(r.icp.rms_mm, 4)},
              {"max_correspondence_mm", opt.icp.max_correspondence_mm},
              {"method", opt.icp.point_to_plane ? "point-to-plane" : "kabsch"}};
  Json axes = Json::array();
  for (int c = 0; c < 3; ++c) axes.push_back(vec(r.ellipsoid.axes.col(c), 6));
  const Eigen::Vector3d& a = r.ellipsoid.semi_axes_mm;
  j["ellipsoid"] = {{"center_mm", vec(r.ellipsoid.center)},
                    {"semi_axes_mm", vec(a)},
                    {"axes", axes},
                    {"rms_mm", roundTo(r.ellipsoid.rms_mm, 4)},
                    {"volume_mm3", roundTo(4.0 / 3.0 * M_PI * a.x() * a.y() * a.z(), 2)}};
  Json surf;
  surf["kind"] = r.has_subdivision ? "loop_subdivision" : "ellipsoid";
  surf["mesh"] = "eyeball.obj";
  surf["vertices"] = r.surface.vertices.size();
  surf["faces"] = r.surface.faces.size();
  surf["volume_mm3"] = roundTo(meshVolume(r.surface), 2);
  if (r.has_subdivision) {
    surf["control_mesh"] = "eyeball_control.obj";
    surf["control_vertices"] = r.loop.control.vertices.size();
    surf["subdivision_levels"] = opt.loop.subdivision_levels;
    surf["smoothness"] = opt.loop.smoothness;
    surf["iterations"] = r.loop.iterations;
    surf["rms_mm"] = roundTo(r.loop.rms_mm, 4);
    surf["max_mm"] = roundTo(r.loop.max_mm, 4);
    surf["initial_rms_mm"] = roundTo(r.loop.initial_rms_mm, 4);
  } else {
    surf["rms_mm"] = roundTo(r.ellipsoid.rms_mm, 4);
  }
  j["surface"] = surf;
  j["points"] = r.merged.size();
  if (r.has_subdivision) writeObj((fs::path(dir) / "eyeball_control.obj").string(), r.loop.control);
  writeObj((fs::path(dir) / "eyeball.obj").string(), r.surface);
  writeJsonAtomic((fs::path(dir) / "eyeball.json").string(), j);
}

}  // namespace strabo::recon
