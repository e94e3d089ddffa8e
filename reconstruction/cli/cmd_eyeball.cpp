// strabo eyeball: a detailed eyeball surface from a coronal and a sagittal T2 stack (§3.5).
#include <chrono>
#include <string>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "eyeball_reconstruct.hpp"
#include "volume/volume.hpp"

namespace strabo::cli {
namespace {

int runEyeball(int argc, char** argv) {
  CLI::App app(
      "Reconstruct a detailed eyeball from two T2-weighted stacks of one eye (NIfTI .nii/.nii.gz or DICOM "
      "series directories), a coronal and a sagittal one, in the same scanner world frame (dissertation "
      "3.5, Algorithms 2-3): per-slice threshold + hole filling, ICP of the sagittal onto the coronal "
      "boundary points (corrects head movement between the scans), a least-squares ellipsoid, then a Loop "
      "subdivision surface fitted to the merged points. Writes DIR/eyeball.json (segmentation, ICP "
      "transform and residual, ellipsoid centre / semi-axes / axes, surface fit residuals) and "
      "DIR/eyeball.obj (closed, world mm, RAS).",
      "strabo eyeball");
  std::string coronal, sagittal, out, level, surface = "loop", icp = "point-to-plane";
  recon::EyeballOptions opt;
  app.add_option("coronal", coronal, "coronal T2 stack: NIfTI file or DICOM series directory")->required();
  app.add_option("sagittal", sagittal, "sagittal T2 stack: NIfTI file or DICOM series directory")->required();
  app.add_option("--out", out, "output directory (created if needed)")->required();
  app.add_option("--surface", surface, "loop: Loop subdivision surface (Algorithm 3); ellipsoid: the ellipsoid only")
      ->check(CLI::IsMember({"loop", "ellipsoid"}))
      ->default_val("loop");
  app.add_option("--smoothness", opt.loop.smoothness, "weight of the subdivision surface's departure-from-ellipsoid smoothness")
      ->check(CLI::Range(0.0, 100.0))
      ->default_val(opt.loop.smoothness);
  app.add_option("--max-correspondence", opt.icp.max_correspondence_mm, "ICP pairs farther apart (mm) are not used")
      ->check(CLI::Range(0.1, 50.0))
      ->default_val(opt.icp.max_correspondence_mm);
  app.add_option("--icp", icp, "point-to-plane (default) or kabsch ICP steps")
      ->check(CLI::IsMember({"point-to-plane", "kabsch"}))
      ->default_val("point-to-plane");
  addLogLevelOption(app, level);
  app.footer(
      "Example:\n"
      "  strabo eyeball t2_coronal.nii.gz t2_sagittal.nii.gz --out right_eyeball\n"
      "  strabo eyeball dicom/coronal_t2/ dicom/sagittal_t2/ --surface ellipsoid --out eyeball\n"
      "The ICP transform maps sagittal world points onto the coronal ones (coronal = R sagittal + t);\n"
      "the outputs are in the coronal stack's world frame. Rotation about the centre of a near-spherical\n"
      "globe is barely observable from its boundary: trust the translation and the surface, not the\n"
      "rotation (see reconstruction/README.md).");
  return runApp(app, argc, argv, [&] {
    setLogLevel(parseLogLevel(level));
    opt.subdivision = surface == "loop";
    opt.icp.point_to_plane = icp == "point-to-plane";
    const auto t0 = std::chrono::steady_clock::now();
    Progress progress("eyeball", opt.subdivision ? 7 : 6);
    const Volume vc = readVolume(coronal);
    progress.update(1);
    const Volume vs = readVolume(sagittal);
    progress.update(2);
    const recon::EyeballReconstruction rec =
        recon::reconstructEyeball(vc, vs, opt, [&](int done, int) { progress.update(2 + done); });
    progress.finish();
    recon::writeEyeball(out, rec, opt, coronal, sagittal);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto& e = rec.ellipsoid;
    logInfo("eyeball: ellipsoid semi-axes " + std::to_string(e.semi_axes_mm.x()) + ", " +
            std::to_string(e.semi_axes_mm.y()) + ", " + std::to_string(e.semi_axes_mm.z()) + " mm (RMS " +
            std::to_string(e.rms_mm) + " mm)" +
            (rec.has_subdivision ? "; Loop surface RMS " + std::to_string(rec.loop.rms_mm) + " mm" : std::string()));
    logInfo("eyeball: wrote " + out + "/eyeball.json in " + std::to_string(secs) + " s");
    return 0;
  });
}

}  // namespace

STRABO_COMMAND("eyeball", "detailed eyeball surface from coronal + sagittal T2 stacks", &runEyeball);

}  // namespace strabo::cli
