// Eyeball reconstruction (§3.5, Algorithm 2) on synthetic T2 stacks with a known answer: an
// ellipsoidal globe (semi-axes 11.8, 12.0, 12.3 mm, rotated 15° about z, bright vitreous 1.0 on
// background 0.1, in-plane partial volume by 4 × 4 supersampling, Gaussian noise σ = 0.03),
// sampled as a coronal stack (x–z planes, slices along y) and a sagittal stack (y–z planes,
// slices along x), 0.5 mm in-plane, 2 mm slices (thin slices: no through-plane partial volume).
// The sagittal scan sees the head moved: a sagittal world point q shows the coronal world point
// R_mᵀ(q − t_m), R_m = 2° about (0.3, 0.5, 0.8), t_m = (0.6, −0.5, 0.6) mm (|t_m| ≈ 0.99 mm).
// Oracles: ICP (sagittal → coronal) recovers the translation −R_mᵀt_m within 0.3 mm and leaves the
// true surface on itself (≤ 0.05 mm RMS); the rotation is not observable on a near-spherical
// ellipsoid (measured 1–6° off, seed dependent) — with a corneal cap added it is recovered within
// 0.3° except about the optic axis (reported, not asserted); the ellipsoid fitted to the merged
// points is within 0.3 mm RMS of the true one (semi-axes and centre within 0.3 mm); the closed
// mesh is a manifold of the right volume; empty / constant input throws.
#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <random>

#include "core/error.hpp"
#include "core/mesh.hpp"
#include "eyeball.hpp"
#include "strabo_test.hpp"
#include "subdivision.hpp"
#include "synthetic_globe.hpp"

using namespace strabo::recon;

namespace {

using namespace strabo::recon::synth;

double rmsToEllipsoid(const Ellipsoid& e, const std::vector<Eigen::Vector3d>& pts) {
  double s = 0;
  for (const auto& p : pts) s += std::pow(distanceToEllipsoid(e, p), 2);
  return std::sqrt(s / pts.size());
}

}  // namespace

TEST(ReconEyeball, DistanceToEllipsoidIsExactOnASphereAndAxes) {
  Ellipsoid s;
  s.semi_axes_mm = Eigen::Vector3d(5, 5, 5);
  EXPECT_TRUE(strabo::test::near(distanceToEllipsoid(s, Eigen::Vector3d(1, 2, 2)), 2.0, 1e-9));
  EXPECT_TRUE(strabo::test::near(distanceToEllipsoid(s, Eigen::Vector3d(0, 0, 8)), 3.0, 1e-9));
  Ellipsoid e;
  e.semi_axes_mm = Eigen::Vector3d(3, 4, 5);
  EXPECT_TRUE(strabo::test::near(distanceToEllipsoid(e, Eigen::Vector3d(0, 0, 6)), 1.0, 1e-9));
  EXPECT_TRUE(strabo::test::near(distanceToEllipsoid(e, Eigen::Vector3d(1, 0, 0)), 2.0, 1e-9));  // degenerate branch
  EXPECT_TRUE(strabo::test::near(distanceToEllipsoid(e, Eigen::Vector3d(0, 4.5, 0)), 0.5, 1e-9));
}

TEST(ReconEyeball, SegmentRegisterAndFitRecoverTheKnownGlobe) {
  const strabo::Volume vc = coronal(), vs = sagittal();
  const EyeballSegmentation bc = segmentEyeballStack(vc), bs = segmentEyeballStack(vs);
  ASSERT_GT(bc.points.size(), 500u);
  ASSERT_GT(bs.points.size(), 500u);
  const Ellipsoid truth = trueEllipsoid();
  const double seg_rms_c = rmsToEllipsoid(truth, bc.points);
  std::printf("segmentation: coronal %zu points on %d slices (RMS to truth %.3f mm), sagittal %zu on %d\n",
              bc.points.size(), bc.slices_used, seg_rms_c, bs.points.size(), bs.slices_used);
  EXPECT_LT(seg_rms_c, 0.15);

  const IcpResult icp = icpAlign(bs.points, bc.points);
  const Eigen::Matrix3d R_expected = misRotation().transpose();
  const Eigen::Vector3d t_expected = -R_expected * kMisT;
  const Eigen::AngleAxisd err(icp.R * R_expected.transpose());
  const double rot_err_deg = err.angle() * 180 / M_PI;
  // A near-spherical ellipsoid is nearly invariant under rotations about its centre, so the
  // rotation is not observable from its boundary (measured: ~5 deg off about ~z, while the
  // surfaces coincide). Oracle: the residual transform T_icp ∘ T_mis must map the true
  // surface onto itself (off-surface RMS) and the translation must be recovered.
  double off = 0;
  const strabo::TriangleMesh truth_mesh = ellipsoidMesh(truth, 3);
  for (const auto& p : truth_mesh.vertices)
    off += std::pow(distanceToEllipsoid(truth, icp.R * (misRotation() * p + kMisT) + icp.t), 2);
  off = std::sqrt(off / truth_mesh.vertices.size());
  std::printf("residual transform moves the true surface off itself by %.3f mm RMS\n", off);
  EXPECT_LT(off, 0.05);
  std::printf("rotation error axis (%.2f %.2f %.2f)\n", err.axis().x(), err.axis().y(), err.axis().z());
  const double t_err = (icp.t - t_expected).norm();
  const double rot_deg = std::acos(std::clamp((icp.R.trace() - 1) / 2, -1.0, 1.0)) * 180 / M_PI;
  std::printf("ICP: %d iterations (converged %d), %d pairs, RMS %.3f mm; rotation %.3f deg (truth 2), "
              "error %.3f deg; t = (%.3f %.3f %.3f) vs (%.3f %.3f %.3f), error %.3f mm\n",
              icp.iterations, icp.converged, icp.correspondences, icp.rms_mm, rot_deg, rot_err_deg, icp.t.x(),
              icp.t.y(), icp.t.z(), t_expected.x(), t_expected.y(), t_expected.z(), t_err);
  EXPECT_LT(t_err, 0.3);

  std::vector<Eigen::Vector3d> merged = bc.points;
  for (const auto& q : bs.points) merged.push_back(icp.R * q + icp.t);
  const Ellipsoid fit = fitEllipsoid(merged);
  // fitted surface vs the true ellipsoid: dense samples of the fitted surface
  const strabo::TriangleMesh mesh = ellipsoidMesh(fit, 4);
  const double surf_rms = rmsToEllipsoid(truth, mesh.vertices);
  std::printf("ellipsoid: points RMS %.3f mm; semi-axes %.3f %.3f %.3f (truth 11.8 12.0 12.3); centre "
              "(%.3f %.3f %.3f) vs (0.3 -0.2 0.4); fitted-surface RMS to truth %.3f mm; mesh %zu vertices\n",
              fit.rms_mm, fit.semi_axes_mm(0), fit.semi_axes_mm(1), fit.semi_axes_mm(2), fit.center.x(),
              fit.center.y(), fit.center.z(), surf_rms, mesh.vertices.size());
  EXPECT_LT(surf_rms, 0.3);
  EXPECT_LT(fit.rms_mm, 0.3);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(strabo::test::near(fit.semi_axes_mm(i), truth.semi_axes_mm(i), 0.3));
  EXPECT_LT((fit.center - kCenter).norm(), 0.3);
  std::string why;
  EXPECT_TRUE(strabo::isClosedManifold(mesh, &why)) << why;
  EXPECT_GT(strabo::meshVolume(mesh), 0.0);
  EXPECT_TRUE(strabo::test::near(strabo::meshVolume(mesh), 4.0 / 3 * M_PI * 11.8 * 12.0 * 12.3, 0.02 * 7300));

  // without registration the merged fit is worse than with it (the misalignment matters)
  std::vector<Eigen::Vector3d> raw = bc.points;
  raw.insert(raw.end(), bs.points.begin(), bs.points.end());
  const Ellipsoid fit_raw = fitEllipsoid(raw);
  std::printf("without ICP: points RMS %.3f mm\n", fit_raw.rms_mm);
  EXPECT_GT(fit_raw.rms_mm, fit.rms_mm);
}

TEST(ReconEyeball, RegistrationOfAGlobeWithCornea) {
  const strabo::Volume vc = synth::coronal(true), vs = synth::sagittal(true);
  const EyeballSegmentation bc = segmentEyeballStack(vc), bs = segmentEyeballStack(vs);
  const IcpResult icp = icpAlign(bs.points, bc.points);
  const Eigen::Matrix3d R_expected = misRotation().transpose();
  const Eigen::Vector3d t_expected = -R_expected * kMisT;
  const Eigen::AngleAxisd err(icp.R * R_expected.transpose());
  const double t_err = (icp.t - t_expected).norm();
  // the cornea fixes the optic axis (local y); rotation about it stays nearly unobservable
  const Eigen::Vector3d w = err.angle() * err.axis(), a = trueAxes().col(1);
  const double about_deg = std::abs(w.dot(a)) * 180 / M_PI, perp_deg = (w - w.dot(a) * a).norm() * 180 / M_PI;
  std::printf("cornea ICP: %d iterations (converged %d), %d pairs, RMS %.3f mm; rotation error %.3f deg about "
              "(%.2f %.2f %.2f): %.3f deg about the optic axis, %.3f deg perpendicular; translation error %.3f mm\n",
              icp.iterations, icp.converged, icp.correspondences, icp.rms_mm, err.angle() * 180 / M_PI,
              err.axis().x(), err.axis().y(), err.axis().z(), about_deg, perp_deg, t_err);
  EXPECT_LT(perp_deg, 0.3);
  EXPECT_LT(t_err, 0.3);
}

TEST(ReconEyeball, IcpSolversRecoverAnExactRigidCopy) {
  // identical dense samples of a strongly triaxial ellipsoid, moved by a known rigid transform
  Ellipsoid e;
  e.semi_axes_mm = Eigen::Vector3d(8, 11, 14);
  const std::vector<Eigen::Vector3d> fixed = ellipsoidMesh(e, 4).vertices;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.05, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.7, -0.4, 0.5);
  std::vector<Eigen::Vector3d> moving;
  for (const auto& p : fixed) moving.push_back(R * p + t);
  for (const bool p2p : {true, false}) {
    IcpOptions o;
    o.point_to_plane = p2p;
    o.max_iterations = 2000;
    o.normal_radius_mm = 1.5;
    const IcpResult r = icpAlign(moving, fixed, o);
    const double rot_err = Eigen::AngleAxisd(r.R * R).angle() * 180 / M_PI;
    const double t_err = (r.t + r.R * t).norm();
    std::printf("exact copy, %s: %d iterations, rotation error %.2e deg, translation error %.2e mm\n",
                p2p ? "point-to-plane" : "Kabsch", r.iterations, rot_err, t_err);
    EXPECT_LT(rot_err, 0.01);
    EXPECT_LT(t_err, 0.01);
  }
}

TEST(ReconEyeball, BadInputThrows) {
  EXPECT_THROW(segmentEyeballStack(strabo::Volume{}), strabo::Error);
  strabo::Volume flat;
  flat.nx = flat.ny = 8, flat.nz = 2;
  flat.data.assign(flat.size(), 1.0f);
  EXPECT_THROW(segmentEyeballStack(flat), strabo::Error);
  EXPECT_THROW(icpAlign({}, {}), strabo::Error);
  EXPECT_THROW(fitEllipsoid({}), strabo::Error);
  EXPECT_THROW(ellipsoidMesh(Ellipsoid{}, -1), strabo::Error);
}


namespace {

struct SurfaceErrors {
  double surface_to_truth_rms = 0;  ///< fitted surface samples → true surface
  double cap_to_surface_rms = 0;    ///< true corneal cap samples → fitted surface
  double cap_to_surface_max = 0;
};

// Samples of the true corneal cap: points of the corneal sphere outside the ellipsoid.
std::vector<Eigen::Vector3d> corneaCapSamples() {
  std::vector<Eigen::Vector3d> out;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double z = 1 - 2 * (i + 0.5) / n, r = std::sqrt(1 - z * z), phi = i * M_PI * (3 - std::sqrt(5.0));
    const Eigen::Vector3d p = corneaCenter() + kCorneaRadius * Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z);
    if (!inside(p, false)) out.push_back(p);
  }
  return out;
}

}  // namespace

// Algorithm 3 (Loop subdivision surface fit) against the ellipsoid on a globe with a corneal cap
// (synthetic_globe.hpp): the cap (apex 2.5 mm proud of the ellipsoid, base radius ≈ 7.4 mm) is
// a shape no ellipsoid has. Oracle: the true surface (ellipsoid ∪ corneal sphere). Measured
// numbers are printed; asserted: the subdivision surface is closer to the truth than the
// ellipsoid overall (RMS of the fitted surface to the truth) and on the cap (RMS of the true cap
// to the fitted surface) by at least a factor 4, and within 0.1 mm RMS of the truth; without a
// cornea (where the ellipsoid is the exact model) it is within 0.03 mm RMS of the ellipsoid's
// accuracy. Measured (smoothness 0.02): with cornea, surface→truth 0.036 mm (ellipsoid 0.322),
// cap→surface 0.057 mm RMS, max 0.25 (ellipsoid 0.650, max 1.26); without, 0.018 mm (0.009).
TEST(ReconEyeball, LoopSurfaceCapturesTheCorneaTheEllipsoidCannot) {
  for (const bool cornea : {true, false}) {
    const strabo::Volume vc = synth::coronal(cornea), vs = synth::sagittal(cornea);
    const EyeballSegmentation bc = segmentEyeballStack(vc), bs = segmentEyeballStack(vs);
    const IcpResult icp = icpAlign(bs.points, bc.points);
    std::vector<Eigen::Vector3d> merged = bc.points;
    for (const auto& q : bs.points) merged.push_back(icp.R * q + icp.t);
    const Ellipsoid ell = fitEllipsoid(merged);
    const LoopFitOptions lo;
    const LoopFit loop = fitLoopSurface(merged, ell, lo);
    const strabo::TriangleMesh ell_mesh = ellipsoidMesh(ell, 5);
    auto errors = [&](const strabo::TriangleMesh& m, bool is_ellipsoid) {
      SurfaceErrors e;
      double ss = 0;
      for (const auto& v : m.vertices) ss += std::pow(distanceToTruth(v, cornea), 2);
      e.surface_to_truth_rms = std::sqrt(ss / m.vertices.size());
      if (cornea) {
        const MeshClosestPoint q(m);
        const auto cap = corneaCapSamples();
        double sc = 0;
        for (const auto& p : cap) {
          const double d = is_ellipsoid ? distanceToEllipsoid(ell, p) : q.closest(p).distance;
          sc += d * d, e.cap_to_surface_max = std::max(e.cap_to_surface_max, d);
        }
        e.cap_to_surface_rms = std::sqrt(sc / cap.size());
      }
      return e;
    };
    const SurfaceErrors ee = errors(ell_mesh, true), el = errors(loop.surface, false);
    std::printf("%s: %zu points; ellipsoid: points RMS %.3f mm, surface→truth %.3f mm RMS, cap→surface %.3f RMS "
                "(max %.3f); Loop (%zu control, %zu surface vertices, %d iterations, smoothness %.3g): points RMS "
                "%.3f mm (max %.3f), surface→truth %.3f mm RMS, cap→surface %.3f RMS (max %.3f)\n",
                cornea ? "with cornea" : "no cornea", merged.size(), ell.rms_mm, ee.surface_to_truth_rms,
                ee.cap_to_surface_rms, ee.cap_to_surface_max, loop.control.vertices.size(),
                loop.surface.vertices.size(), loop.iterations, lo.smoothness, loop.rms_mm, loop.max_mm,
                el.surface_to_truth_rms, el.cap_to_surface_rms, el.cap_to_surface_max);
    std::string why;
    EXPECT_TRUE(strabo::isClosedManifold(loop.surface, &why)) << why;
    EXPECT_GT(strabo::meshVolume(loop.surface), 0.0);
    EXPECT_LT(el.surface_to_truth_rms, 0.1);
    if (cornea) {
      EXPECT_LT(4 * el.surface_to_truth_rms, ee.surface_to_truth_rms);
      EXPECT_LT(4 * el.cap_to_surface_rms, ee.cap_to_surface_rms);
    } else {
      EXPECT_LT(el.surface_to_truth_rms, ee.surface_to_truth_rms + 0.03);
    }
  }
}
