#include "strands.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"

namespace strabo::recon {

namespace {

double closestT(const BSplineCurve& c, const Eigen::Vector3d& p, double t) {
  for (int it = 0; it < 8; ++it) {
    const Eigen::Vector3d r = c.evaluate(t) - p, d1 = c.evaluate(t, 1), d2 = c.evaluate(t, 2);
    const double g = r.dot(d1), h = d1.squaredNorm() + r.dot(d2);
    if (h <= 1e-12) break;
    const double nt = std::clamp(t - g / h, 0.0, 1.0);
    if (std::abs(nt - t) < 1e-12) break;
    t = nt;
  }
  return t;
}

}  // namespace

SurfaceStrands strandsOnSurface(const BSplineSurface& s, int n_strands, int n_control, int samples) {
  if (n_strands < 1 || n_control < 4 || samples < 2 * n_control)
    throw Error("strands: need n_strands >= 1, n_control >= 4 and samples >= 2 n_control (got " +
                std::to_string(n_strands) + ", " + std::to_string(n_control) + ", " + std::to_string(samples) + ")");
  SurfaceStrands out;
  double ss_all = 0;
  long n_all = 0;
  for (int i = 0; i < n_strands; ++i) {
    const double u = double(i) / n_strands;
    std::vector<Eigen::Vector3d> X(samples);
    for (int j = 0; j < samples; ++j) X[j] = s.evaluate(u, double(j) / (samples - 1));
    // chord-length start
    std::vector<double> t(samples, 0.0);
    for (int j = 1; j < samples; ++j) t[j] = t[j - 1] + (X[j] - X[j - 1]).norm();
    for (auto& x : t) x /= t.back();
    BSplineCurve curve(std::vector<Eigen::Vector3d>(n_control, X.front()), false);
    for (int round = 0; round < 6; ++round) {
      Eigen::MatrixXd A(samples, n_control), B(samples, 3);
      for (int j = 0; j < samples; ++j) {
        A.row(j) = curve.basisRow(t[j]);
        B.row(j) = X[j].transpose();
      }
      const Eigen::MatrixXd P = A.colPivHouseholderQr().solve(B);
      std::vector<Eigen::Vector3d> cp(n_control);
      for (int k = 0; k < n_control; ++k) cp[k] = P.row(k).transpose();
      curve.setControlPoints(cp);
      if (round < 5)
        for (int j = 1; j + 1 < samples; ++j) t[j] = closestT(curve, X[j], t[j]);
    }
    double ss = 0;
    for (int j = 0; j < samples; ++j) ss += (curve.evaluate(closestT(curve, X[j], t[j])) - X[j]).squaredNorm();
    out.rms_mm.push_back(std::sqrt(ss / samples));
    ss_all += ss, n_all += samples;
    out.curves.push_back(std::move(curve));
  }
  out.rms_all_mm = std::sqrt(ss_all / n_all);
  return out;
}

}  // namespace strabo::recon
