// strabo scene: a mesh of the orbit (globe, strand paths as tubes, pulleys, trochlea) at a
// gaze or innervation, for MeshLab / ParaView.
#include <Eigen/Geometry>
#include <cmath>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/model_args.hpp"
#include "control/fixation.hpp"
#include "core/error.hpp"
#include "core/io.hpp"
#include "core/mesh.hpp"
#include "plant/equilibrium.hpp"
#include "plant/sphere_wrap.hpp"

namespace strabo::cli {

namespace {

/// Labels written to VTP point data: 0 globe, 1-6 muscles (Model order), 10 pulleys, 20 trochlea,
/// 30 elastic strands (suspensions, bands, couplings of the physiological pulley model).
constexpr int kGlobeLabel = 0, kPulleyLabel = 10, kViaLabel = 20, kElasticLabel = 30;

TriangleMesh sphereMesh(const Eigen::Vector3d& c, double r, int label, int nu = 32, int nv = 16) {
  TriangleMesh m;
  m.vertices.push_back(c + Eigen::Vector3d(0, 0, r));
  for (int j = 1; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double th = M_PI * j / nv, ph = 2 * M_PI * i / nu;
      m.vertices.push_back(c + r * Eigen::Vector3d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)));
    }
  m.vertices.push_back(c - Eigen::Vector3d(0, 0, r));
  const int S = static_cast<int>(m.vertices.size()) - 1;
  auto ring = [&](int j, int i) { return 1 + (j - 1) * nu + (i % nu); };
  for (int i = 0; i < nu; ++i) m.faces.emplace_back(0, ring(1, i), ring(1, i + 1));
  for (int j = 1; j + 1 < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      m.faces.emplace_back(ring(j, i), ring(j + 1, i), ring(j + 1, i + 1));
      m.faces.emplace_back(ring(j, i), ring(j + 1, i + 1), ring(j, i + 1));
    }
  for (int i = 0; i < nu; ++i) m.faces.emplace_back(S, ring(nv - 1, i + 1), ring(nv - 1, i));
  m.vertex_labels.assign(m.vertices.size(), label);
  return m;
}

/// A closed tube of radius r along a polyline (parallel-transported frames, capped ends).
TriangleMesh tubeMesh(const std::vector<Eigen::Vector3d>& pts, double r, int label, int n = 12) {
  TriangleMesh m;
  if (pts.size() < 2) return m;
  Eigen::Vector3d t0 = (pts[1] - pts[0]).normalized();
  Eigen::Vector3d u = t0.unitOrthogonal();
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const Eigen::Vector3d t = k + 1 < pts.size() ? (pts[k + 1] - pts[k]).normalized()
                                                 : (pts[k] - pts[k - 1]).normalized();
    u = (u - t * t.dot(u)).normalized();  // transport
    const Eigen::Vector3d w = t.cross(u);
    for (int i = 0; i < n; ++i) {
      const double a = 2 * M_PI * i / n;
      m.vertices.push_back(pts[k] + r * (std::cos(a) * u + std::sin(a) * w));
    }
  }
  const int K = static_cast<int>(pts.size());
  for (int k = 0; k + 1 < K; ++k)
    for (int i = 0; i < n; ++i) {
      const int a = k * n + i, b = k * n + (i + 1) % n, c = (k + 1) * n + i, d = (k + 1) * n + (i + 1) % n;
      m.faces.emplace_back(a, b, d);
      m.faces.emplace_back(a, d, c);
    }
  const int c0 = static_cast<int>(m.vertices.size());
  m.vertices.push_back(pts.front());
  m.vertices.push_back(pts.back());
  for (int i = 0; i < n; ++i) {
    m.faces.emplace_back(c0, (i + 1) % n, i);
    m.faces.emplace_back(c0 + 1, (K - 1) * n + i, (K - 1) * n + (i + 1) % n);
  }
  m.vertex_labels.assign(m.vertices.size(), label);
  return m;
}

int runScene(int argc, char** argv) {
  CLI::App app("Write the orbit as a triangle mesh: the globe, every strand's path as a tube (its "
               "radius from the strand's cross-section), pulleys and the trochlea, at a gaze "
               "(solved with the static inverse) or under given innervations (forward "
               "equilibrium). .vtp files carry a 'label' per vertex (0 globe, 1-6 muscles in "
               "LR MR SR IR SO IO order, 10 pulleys, 20 fixed via points, 30 suspensions and bands).",
               "strabo scene");
  ModelArgs margs;
  std::string gaze, innervation, out, format;
  addModelArgs(app, margs);
  auto* g = app.add_option("--gaze", gaze, "H,V eye-relative Fick degrees (Listing torsion)");
  app.add_option("--innervation", innervation, "as for strabo equilibrium")->excludes(g);
  addOutputOption(app, "--out", out, "SCENE.obj or SCENE.vtp (default: standard output, in --format)", {"obj", "vtp"});
  app.add_option("--format", format, "obj | vtp: the format on standard output (default: --out's extension, else obj)")
      ->check(oneOf({"obj", "vtp"}));
  app.footer("Example:\n  strabo scene models/normal_idealized.urdf --gaze 25,-10 --out scene.vtp");
  return runApp(app, argc, argv, [&] {
    const std::string ext = !out.empty() ? fileExtension(out) : format.empty() ? "obj" : format;
    if (!out.empty() && !format.empty() && format != ext)
      throw UsageError("--format " + format + " contradicts --out '" + out + "'");
    if (!gaze.empty()) parseFixationTarget(gaze, "listing");
    const Model model = loadModel(margs);
    const OrbitMechanics mech(model);
    OrbitPose pose;
    if (!gaze.empty()) {
      pose = solveFixation(mech, parseFixationTarget(gaze, "listing")).achieved.pose;
    } else {
      pose = solveEquilibrium(mech, parseInnervation(model, innervation, model.tonicInnervation())).pose;
    }
    const double R = model.globe.radius_mm;
    TriangleMesh scene = sphereMesh(Eigen::Vector3d::Zero(), R, kGlobeLabel, 48, 24);
    const auto paths = mech.paths(pose);
    for (std::size_t k = 0; k < model.muscles.size(); ++k) {
      const auto& mu = model.muscles[k];
      const auto& st = paths[k];
      // Polyline: straight points up to the tangent point, then the contact arc.
      std::vector<Eigen::Vector3d> line(st.points_mm.begin(), st.points_mm.begin() + static_cast<long>(mu.via.size()) + 1);
      for (const auto& p : sampleArc(st.wrap, st.insertion_H_mm, R, 24)) line.push_back(p);
      // Strands side by side across the path (they share it in the idealized model).
      const Eigen::Vector3d n = (line.back() - line.front()).cross(line.back()).normalized();
      double offset = 0;
      for (std::size_t s = 0; s < mu.strands.size(); ++s) {
        const double r = std::sqrt(mu.strands[s].area_fraction * mu.cross_section_mm2 / M_PI);
        offset = mu.strands.size() > 1 ? (s == 0 ? -r : r) : 0.0;
        std::vector<Eigen::Vector3d> shifted = line;
        for (std::size_t i = 0; i + 1 < shifted.size(); ++i) shifted[i] += offset * n * (1.0 - 1.0 * i / (shifted.size() - 1));
        if (mu.strands[s].inserts_on_pulley) shifted = {line[0] + offset * n, line[1]};  // the OL ends on its pulley
        appendMesh(scene, tubeMesh(shifted, 0.8 * r, static_cast<int>(k) + 1));
      }
      for (const auto& v : mu.via) {
        if (v.is_pulley) {
          const int i = model.pulleyIndex(v.name);
          appendMesh(scene, sphereMesh(mech.pulleyPosition(i, pose), 1.2, kPulleyLabel));
        } else {
          appendMesh(scene, sphereMesh(v.position_mm, 1.2, kViaLabel));
        }
      }
    }
    // Suspensions and bands as thin tubes between their ends.
    const Eigen::Matrix3d R_HG = pose.q_HG.toRotationMatrix();
    auto endPoint = [&](const ElasticEnd& e) -> Eigen::Vector3d {
      if (e.kind == ElasticEnd::Kind::Pulley) return mech.pulleyPosition(model.pulleyIndex(e.pulley), pose);
      return e.kind == ElasticEnd::Kind::Globe ? Eigen::Vector3d(R_HG * e.position_mm) : e.position_mm;
    };
    for (const auto& e : model.elastics)
      if (e.kind != ElasticSpec::Kind::Coupling && (endPoint(e.a) - endPoint(e.b)).norm() > 1e-6)
        appendMesh(scene, tubeMesh({endPoint(e.a), endPoint(e.b)}, 0.25, kElasticLabel));
    writeOrPrint(out, ext == "obj" ? objText(scene) : vtpText(scene));
    summary(std::to_string(scene.vertices.size()) + " vertices, " + std::to_string(scene.faces.size()) +
            " triangles (" + ext + ")");
    return 0;
  });
}

}  // namespace
STRABO_COMMAND("scene", "write the globe, strand paths, pulleys and trochlea as OBJ/VTP", &runScene);
}  // namespace strabo::cli
