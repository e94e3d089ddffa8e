#include "globe.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "core/error.hpp"
#include "core/log.hpp"

namespace strabo::recon {

GlobeFit fitSphere(const std::vector<Eigen::Vector3d>& pts) {
  if (pts.size() < 4)
    throw Error("sphere fit: need at least 4 points, got " + std::to_string(pts.size()));
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= double(pts.size());
  Eigen::MatrixXd A(pts.size(), 4);
  Eigen::VectorXd b(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d q = pts[i] - mean;
    A.row(i) << 2 * q.x(), 2 * q.y(), 2 * q.z(), 1.0;
    b(i) = q.squaredNorm();
  }
  const Eigen::Vector4d x = A.colPivHouseholderQr().solve(b);
  GlobeFit f;
  f.center_mm = mean + x.head<3>();
  const double r2 = x(3) + x.head<3>().squaredNorm();
  if (!(r2 > 0) || !std::isfinite(r2)) throw Error("sphere fit: degenerate point configuration");
  f.radius_mm = std::sqrt(r2);
  double ss = 0;
  for (const auto& p : pts) ss += std::pow((p - f.center_mm).norm() - f.radius_mm, 2);
  f.rms_mm = std::sqrt(ss / pts.size());
  f.inliers = static_cast<int>(pts.size());
  return f;
}

std::vector<Eigen::Vector3d> fibonacciSphere(int n) {
  std::vector<Eigen::Vector3d> dirs;
  dirs.reserve(static_cast<size_t>(std::max(0, n)));
  for (int i = 0; i < n; ++i) {
    const double z = 1 - 2 * (i + 0.5) / n, r = std::sqrt(1 - z * z),
                 phi = i * M_PI * (3 - std::sqrt(5.0));
    dirs.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
  }
  return dirs;
}

namespace {

struct ShellSampler {
  std::vector<Eigen::Vector3d> dirs = fibonacciSphere(60);  // 60 roughly uniform directions
};

double meanAt(const Volume& v, const Eigen::Vector3d& c, double r,
              const std::vector<Eigen::Vector3d>& dirs, int& inside) {
  double s = 0;
  int n = 0;
  for (const auto& d : dirs) {
    const double val = v.sampleWorld(c + r * d, std::nan(""));
    if (std::isnan(val)) continue;
    s += val, ++n;
  }
  inside += n;
  return n ? s / n : 0;
}

}  // namespace

std::vector<Eigen::Vector3d> coarseGlobeCandidates(const Volume& v, EyeSide eye,
                                                   const std::optional<Eigen::Vector3d>& hint,
                                                   int max_candidates) {
  static const ShellSampler shell;
  Eigen::Vector3d lo, hi;
  if (hint) {
    lo = *hint - Eigen::Vector3d::Constant(6.0);
    hi = *hint + Eigen::Vector3d::Constant(6.0);
  } else {
    // foreground bounding box (voxels above 20 % of the 99th percentile), in world
    std::vector<float> sorted = v.data;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() * 99 / 100, sorted.end());
    const float thr = 0.2f * sorted[sorted.size() * 99 / 100];
    lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double n = 0;
    for (int k = 0; k < v.nz; k += 2)
      for (int j = 0; j < v.ny; j += 2)
        for (int i = 0; i < v.nx; i += 2)
          if (v.at(i, j, k) > thr) {
            const Eigen::Vector3d p = v.worldFromVoxel({double(i), double(j), double(k)});
            lo = lo.cwiseMin(p), hi = hi.cwiseMax(p), sum += p, n += 1;
          }
    if (n == 0) throw Error("globe search: the image has no foreground");
    // A foreground wider than 100 mm is a head holding both orbits: search the requested side
    // of its midline (RAS: the right eye has the larger x). Narrower images hold one orbit.
    const double mid_x = sum.x() / n;
    if (hi.x() - lo.x() > 100.0) {
      if (eye == EyeSide::Right)
        lo.x() = std::max(lo.x(), mid_x);
      else
        hi.x() = std::min(hi.x(), mid_x);
    }
    // the globe centre lies within ~55 mm of the most anterior foreground (nose tip)
    lo.y() = std::max(lo.y(), hi.y() - 55.0);
  }
  std::vector<std::pair<double, Eigen::Vector3d>> scored;
  const double step = 2.0;
  // z planes in parallel, gathered in z order (the serial scan's order)
  std::vector<double> zs;
  for (double z = lo.z(); z <= hi.z(); z += step) zs.push_back(z);
  std::vector<std::vector<std::pair<double, Eigen::Vector3d>>> per_z(zs.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (long iz = 0; iz < static_cast<long>(zs.size()); ++iz)
    for (double y = lo.y(); y <= hi.y(); y += step)
      for (double x = lo.x(); x <= hi.x(); x += step) {
        const Eigen::Vector3d c(x, y, zs[iz]);
        // each radius's shell mean once per position (the three trial radii share 6 of their 18
        // shells; the radii are exact in binary, so equal ones compare equal): the same numbers
        // as recomputing them
        std::array<double, 18> radius, mean;
        std::array<int, 18> count;
        size_t n_cached = 0;
        auto shellMean = [&](double r, int& inside) {
          for (size_t q = 0; q < n_cached; ++q)
            if (radius[q] == r) {
              inside += count[q];
              return mean[q];
            }
          int n = 0;
          const double m = meanAt(v, c, r, shell.dirs, n);
          radius[n_cached] = r, mean[n_cached] = m, count[n_cached] = n, ++n_cached;
          inside += n;
          return m;
        };
        double best = -1e300;
        for (double R : {11.0, 12.0, 13.0}) {
          int in_ball = 0, in_shell = 0;
          double ball = 0;
          for (double r : {0.0, 3.0, R - 3.0}) ball += shellMean(r, in_ball) / 3.0;
          double sh = 0;
          for (double r : {R + 0.5, R + 1.5, R + 3.0}) sh += shellMean(r, in_shell) / 3.0;
          if (in_ball < 0.9 * 3 * 60 || in_shell < 0.7 * 3 * 60) continue;
          best = std::max(best, sh - ball);
        }
        if (best > -1e300) per_z[iz].emplace_back(best, c);
      }
  for (auto& pz : per_z) scored.insert(scored.end(), pz.begin(), pz.end());
  if (scored.empty())
    throw Error("globe search: no candidate globe position lies inside the image");
  std::sort(scored.begin(), scored.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });
  // best-scoring positions at least 10 mm apart (local maxima)
  std::vector<Eigen::Vector3d> out;
  for (const auto& sc : scored) {
    bool far = true;
    for (const auto& o : out) far &= (o - sc.second).norm() >= 10.0;
    if (far) out.push_back(sc.second);
    if (static_cast<int>(out.size()) >= max_candidates) break;
  }
  return out;
}

Eigen::Vector3d coarseGlobeCenter(const Volume& v, EyeSide eye,
                                  const std::optional<Eigen::Vector3d>& hint) {
  return coarseGlobeCandidates(v, eye, hint, 1).front();
}

double sphereCoverage(const std::vector<EdgePoint>& edges, const GlobeFit& g, double tol_mm) {
  static const ShellSampler dirs;  // 60 directions
  std::vector<char> hit(dirs.dirs.size(), 0);
  const double cos_lim = std::cos(0.25);  // ~14°: cells of the 60-direction sampling
  for (const auto& e : edges) {
    const Eigen::Vector3d d = e.p_world - g.center_mm;
    const double r = d.norm();
    if (std::abs(r - g.radius_mm) > tol_mm || r <= 0) continue;
    const Eigen::Vector3d u = d / r;
    for (size_t k = 0; k < dirs.dirs.size(); ++k)
      if (!hit[k] && u.dot(dirs.dirs[k]) > cos_lim) hit[k] = 1;
  }
  return std::count(hit.begin(), hit.end(), 1) / double(hit.size());
}

namespace {

// Radial refinement of a provisional sphere (see findGlobe). CHOSEN values, with reasons:
//  * 400 Fibonacci directions: ~2 mm spacing on a 12 mm sphere, finer than any rectus band;
//  * profiles sampled every 0.25 mm (a quarter voxel at 1 mm) from the centre to R0 + 6 mm;
//  * the derivative over ±0.5 mm (one voxel), no further smoothing (the fit is on 400 rays);
//  * vitreous level = median over the rays of the inner half-radius (homogeneous vitreous);
//    fat level = median over the rays of each ray's maximum in [R0 − 5, R0 + 6] (fat lies
//    around the globe in most directions, so the median is fat, not a single bright spot);
//  * a ray's globe wall is its FIRST dark→bright transition going outward from R0 − 5 mm: the
//    first local maximum of the radial derivative that is at least 40 % of that ray's largest
//    one and whose outside (+1.5 mm) is brighter than halfway to fat while its inside (−1.5 mm)
//    is within a quarter of the contrast of the vitreous. A rectus on the sclera is as dark as
//    the sclera, so on its rays the first transition is the muscle/fat boundary; those rays are
//    outliers at larger radius and are trimmed (2.5 × the MAD of the radial residual,
//    repeated) rather than being averaged in as the slice-wise Canny edges are.
struct RadialHit {
  Eigen::Vector3d p;
  double s;
};

std::vector<RadialHit> radialWallPoints(const Volume& v, const GlobeFit& g0, double& contrast) {
  const int n_dirs = 400;
  const double h = 0.25, s_max = g0.radius_mm + 6.0;
  const int ns = static_cast<int>(s_max / h) + 1;
  const std::vector<Eigen::Vector3d> dirs = fibonacciSphere(n_dirs);
  std::vector<std::vector<double>> prof;
  std::vector<int> ray_dir;
  for (int d = 0; d < n_dirs; ++d) {
    std::vector<double> p(ns);
    bool ok = true;
    for (int k = 0; k < ns && ok; ++k) {
      p[k] = v.sampleWorld(g0.center_mm + (k * h) * dirs[d], std::nan(""));
      ok = std::isfinite(p[k]);
    }
    if (ok) prof.push_back(std::move(p)), ray_dir.push_back(d);
  }
  contrast = 0;
  if (prof.size() < 30) return {};
  auto median = [](std::vector<double> x) {
    std::nth_element(x.begin(), x.begin() + x.size() / 2, x.end());
    return x[x.size() / 2];
  };
  const int k_in = static_cast<int>(0.5 * g0.radius_mm / h);
  const int k_lo = std::max(1, static_cast<int>((g0.radius_mm - 5.0) / h));
  std::vector<double> inner, maxima;
  for (const auto& p : prof) {
    for (int k = 0; k <= k_in; ++k) inner.push_back(p[k]);
    maxima.push_back(*std::max_element(p.begin() + k_lo, p.end()));
  }
  const double lv = median(inner), lf = median(maxima);
  contrast = lf - lv;
  if (!(contrast > 0)) return {};
  const int dk = static_cast<int>(std::lround(0.5 / h)),
            off = static_cast<int>(std::lround(1.5 / h));
  std::vector<RadialHit> hits;
  for (size_t r = 0; r < prof.size(); ++r) {
    const auto& p = prof[r];
    std::vector<double> D(ns, 0.0);
    for (int k = dk; k + dk < ns; ++k) D[k] = p[k + dk] - p[k - dk];
    double dmax = 0;
    for (int k = k_lo; k + dk < ns; ++k) dmax = std::max(dmax, D[k]);
    if (dmax <= 0) continue;
    for (int k0 = k_lo + 1; k0 + off < ns && k0 + dk + 1 < ns; ++k0) {
      if (D[k0] < 0.4 * dmax) continue;
      // one rise: the contiguous run with D ≥ 40 % of the ray's maximum; its peak (noise makes
      // local maxima on the rise's flank, so the run's first local maximum would be biased inward)
      int k = k0, k1 = k0;
      while (k1 + 1 + dk < ns && D[k1 + 1] >= 0.4 * dmax) ++k1;
      for (int q = k0; q <= k1; ++q)
        if (D[q] > D[k]) k = q;
      if (k - 1 < 0 || k + off >= ns || k - off < 0 || k + 1 >= ns) break;
      if (p[k + off] < lv + 0.5 * contrast || p[k - off] > lv + 0.25 * contrast) {
        k0 = k1;
        continue;
      }
      // sub-sample peak (parabola through the three derivative samples)
      const double den = D[k - 1] - 2 * D[k] + D[k + 1];
      const double frac = den < 0 ? 0.5 * (D[k - 1] - D[k + 1]) / den : 0.0;
      const double s = (k + std::clamp(frac, -0.5, 0.5)) * h;
      hits.push_back({g0.center_mm + s * dirs[ray_dir[r]], s});
      break;
    }
  }
  return hits;
}

GlobeFit trimmedSphere(std::vector<Eigen::Vector3d> pts) {
  // CHOSEN: drop residuals beyond 2.5 robust SDs (1.4826 × MAD), floor 0.5 mm, refit, ≤ 10 rounds
  GlobeFit f;
  for (int it = 0; it < 10; ++it) {
    f = fitSphere(pts);
    std::vector<double> res;
    for (const auto& q : pts) res.push_back(std::abs((q - f.center_mm).norm() - f.radius_mm));
    std::vector<double> sorted = res;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double tol = std::max(0.5, 2.5 * 1.4826 * sorted[sorted.size() / 2]);
    std::vector<Eigen::Vector3d> kept;
    for (size_t i = 0; i < pts.size(); ++i)
      if (res[i] <= tol) kept.push_back(pts[i]);
    if (kept.size() == pts.size() || kept.size() < 60) break;
    pts.swap(kept);
  }
  return f;
}

GlobeFit refineGlobeRadialOnce(const Volume& v, const GlobeFit& g0) {
  double contrast = 0;
  const auto hits = radialWallPoints(v, g0, contrast);
  std::vector<Eigen::Vector3d> pts;
  for (const auto& hh : hits) pts.push_back(hh.p);
  logDebug("globe radial refinement: " + std::to_string(hits.size()) +
           " rays with a dark→bright wall, contrast " + std::to_string(contrast));
  if (pts.size() < 60) return g0;  // CHOSEN: 15 % of the rays, too few to trust over the Canny fit
  const GlobeFit f = trimmedSphere(pts);
  logDebug("globe radial refinement: centre (" + std::to_string(f.center_mm.x()) + ", " +
           std::to_string(f.center_mm.y()) + ", " + std::to_string(f.center_mm.z()) + ") r " +
           std::to_string(f.radius_mm) + " from " + std::to_string(f.inliers) + " rays, rms " +
           std::to_string(f.rms_mm) + " (Canny fit r " + std::to_string(g0.radius_mm) + ")");
  if (!(f.radius_mm > 9 && f.radius_mm < 16) || (f.center_mm - g0.center_mm).norm() > 3.0)
    return g0;
  return f;
}
}  // namespace

GlobeFit refineGlobeRadial(const Volume& v, const std::vector<EdgePoint>& edges,
                           const GlobeFit& provisional) {
  // CHOSEN: a fixed-point iteration (rays recast from the refined centre, so they cross the wall
  // at right angles) until the centre moves < 0.1 mm, at most 5 passes (Colin27: 3).
  GlobeFit g = provisional;
  for (int pass = 0; pass < 5; ++pass) {
    const GlobeFit next = refineGlobeRadialOnce(v, g);
    const double moved =
        (next.center_mm - g.center_mm).norm() + std::abs(next.radius_mm - g.radius_mm);
    g = next;
    if (moved < 0.1) break;
  }
  if ((g.center_mm - provisional.center_mm).norm() > 4.0) return provisional;
  // The wall's position: the Canny edge points that lie on a ray's first dark→bright transition
  // (within 1 mm of it, CHOSEN: one voxel at 1 mm, ~3 pixels of the phantom; and within 0.15 rad
  // of that ray, CHOSEN: about the 400 rays' spacing). The rays pick which edges are the globe
  // wall; the edges, localised in-plane by Canny, place it (a ray's derivative peak through
  // thick slices sits ~σ²/R inside a blurred sphere: phantom r 11.94 vs 12.00).
  double contrast = 0;
  const auto hits = radialWallPoints(v, g, contrast);
  std::vector<Eigen::Vector3d> pts;
  const double cos_lim = std::cos(0.15);
  for (const auto& e : edges) {
    const Eigen::Vector3d d = e.p_world - g.center_mm;
    const double r = d.norm();
    if (std::abs(r - g.radius_mm) > 4.0 || r <= 0) continue;
    const Eigen::Vector3d u = d / r;
    double best = cos_lim, s_ray = -1;
    for (const auto& hh : hits) {
      const double c = u.dot((hh.p - g.center_mm) / hh.s);
      if (c > best) best = c, s_ray = hh.s;
    }
    if (s_ray > 0 && std::abs(r - s_ray) < 1.0) pts.push_back(e.p_world);
  }
  if (pts.size() < 60) return g;
  const GlobeFit f = trimmedSphere(pts);
  logDebug("globe: wall fit (" + std::to_string(f.center_mm.x()) + ", " +
           std::to_string(f.center_mm.y()) + ", " + std::to_string(f.center_mm.z()) + ") r " +
           std::to_string(f.radius_mm) + " from " + std::to_string(f.inliers) +
           " Canny points on the rays' walls (rays r " + std::to_string(g.radius_mm) +
           ", slice-wise Canny r " + std::to_string(provisional.radius_mm) + ")");
  if (!(f.radius_mm > 9 && f.radius_mm < 16) || (f.center_mm - g.center_mm).norm() > 2.0) return g;
  return f;
}

GlobeFit findGlobe(const Volume& v, const std::vector<EdgePoint>& edges, EyeSide eye,
                   const std::optional<Eigen::Vector3d>& hint) {
  const auto cands = coarseGlobeCandidates(v, eye, hint, hint ? 3 : 12);
  GlobeFit best;
  double best_cov = -1, best_score = -1e300;
  std::string last_error;
  for (const auto& c : cands) {
    try {
      const GlobeFit g = fitGlobe(edges, c);
      if (g.radius_mm < 10.0 || g.radius_mm > 14.5) continue;
      if (hint && (g.center_mm - *hint).norm() > 10.0) continue;
      // The vitreous is homogeneous: no edges in the central 40 % of the radius.
      int core = 0;
      for (const auto& e : edges) core += (e.p_world - g.center_mm).norm() < 0.4 * g.radius_mm;
      const double core_fraction = core / std::max(1.0, double(g.inliers));
      const double cov = sphereCoverage(edges, g, 1.0);
      const double score = cov - 5.0 * core_fraction - 0.5 * g.rms_mm;
      logDebug("globe candidate (" + std::to_string(g.center_mm.x()) + ", " +
               std::to_string(g.center_mm.y()) + ", " + std::to_string(g.center_mm.z()) + ") r " +
               std::to_string(g.radius_mm) + " coverage " + std::to_string(cov) + " core edges " +
               std::to_string(core) + " / " + std::to_string(g.inliers) + " rms " +
               std::to_string(g.rms_mm) + " score " + std::to_string(score));
      if (score > best_score) best_score = score, best_cov = cov, best = g;
    } catch (const Error& e) {
      last_error = e.what();
    }
  }
  if (best_cov < 0)
    throw Error("globe search: no sphere of radius 10–14.5 mm is supported by the image's edges" +
                (last_error.empty() ? std::string() : " (" + last_error + ")") +
                "; give --globe-center X,Y,Z (world mm)");
  if (best_cov < 0.5)
    logWarning("globe search: the best sphere is supported by edges over only " +
               std::to_string(int(100 * best_cov)) + " % of its surface");
  return refineGlobeRadial(v, edges, best);
}

GlobeFit fitGlobe(const std::vector<EdgePoint>& edges, const Eigen::Vector3d& c0) {
  Eigen::Vector3d c = c0;
  double r = 12.0, band = 4.0;
  GlobeFit f;
  for (int it = 0; it < 8; ++it) {
    std::vector<Eigen::Vector3d> pts;
    for (const auto& e : edges) {
      const double d = (e.p_world - c).norm();
      if (std::abs(d - r) < band) pts.push_back(e.p_world);
    }
    if (pts.size() < 30)
      throw Error("globe fit: only " + std::to_string(pts.size()) +
                  " edge points near the expected globe (need 30)");
    f = fitSphere(pts);
    if (f.radius_mm < 9 || f.radius_mm > 16)
      throw Error("globe fit: sphere radius " + std::to_string(f.radius_mm) +
                  " mm is not a globe (expected 9–16 mm)");
    c = f.center_mm, r = f.radius_mm;
    band = std::max(0.75, band * 0.6);
  }
  return f;
}

}  // namespace strabo::recon
