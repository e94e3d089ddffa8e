// PLplot (cairo PNG) line plots for the sensitivity studies. Kept in its own file so only it
// includes PLplot.
#include <plstream.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/io.hpp"
#include "strain/sensitivity.hpp"

namespace strabo::strain {

void plotStudy(const std::string& path, const SensitivityStudy& st) {
  if (st.points.empty()) throw Error("cannot plot '" + path + "': the study has no points");
  std::vector<double> x, ymax, ymean;
  for (const auto& p : st.points) {
    x.push_back(p.parameter);
    ymax.push_back(p.max_error);
    ymean.push_back(p.mean_error);
  }
  const double x0 = std::min(0.0, *std::min_element(x.begin(), x.end()));
  const double x1 = *std::max_element(x.begin(), x.end());
  const double y1 = 1.1 * std::max(1e-6, *std::max_element(ymax.begin(), ymax.end()));
  AtomicOutput out(path);
  {
    auto pls = std::make_unique<plstream>();
    pls->sdev("pngcairo");
    pls->sfnam(out.tempPath().c_str());
    pls->spage(0, 0, 800, 600, 0, 0);
    pls->scolbg(255, 255, 255);
    pls->init();
    pls->scol0(15, 0, 0, 0);  // axes and labels in black on the white background
    pls->col0(15);
    pls->env(x0, x1 + 0.02 * (x1 - x0), 0.0, y1, 0, 0);
    const std::string title = "Strain error: " + st.name;
    pls->lab(st.parameter_label.c_str(), "absolute strain error", title.c_str());
    pls->scol0(1, 200, 30, 30);
    pls->col0(1);
    pls->width(2);
    pls->line(int(x.size()), x.data(), ymax.data());
    pls->poin(int(x.size()), x.data(), ymax.data(), 17);
    pls->scol0(2, 30, 30, 200);
    pls->col0(2);
    pls->line(int(x.size()), x.data(), ymean.data());
    pls->poin(int(x.size()), x.data(), ymean.data(), 4);
    pls->col0(1);
    pls->mtex("t", -2.0, 0.04, 0.0, "max |s - s0|");
    pls->col0(2);
    pls->mtex("t", -3.5, 0.04, 0.0, "mean |s - s0|");
  }  // plstream destructor finishes the file
  out.commit();
}

}  // namespace strabo::strain
