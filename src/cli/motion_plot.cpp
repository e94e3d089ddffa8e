#include "cli/motion_plot.hpp"

#include <cmath>

#include "plot/plot.hpp"

namespace strabo::cli {

void plotMotion(const std::string& path, const CsvTable& t, const std::string& title) {
  auto col = [&](const std::string& name) {
    std::vector<double> v;
    const std::size_t c = t.column(name);
    for (const auto& r : t.rows) v.push_back(r[c]);
    return v;
  };
  const auto time = col("t_s");
  std::vector<double> tms;
  for (double x : time) tms.push_back(1e3 * x);
  plot::Panel pos{title + ": eye position", "time (ms)", "Fick angle (deg)", {}};
  for (const char* c : {"horizontal_deg", "vertical_deg", "torsion_deg"}) pos.series.push_back({c, tms, col(c)});
  bool has_target = false;
  for (const auto& c : t.columns) has_target = has_target || c == "target_horizontal_deg";
  if (has_target)
    for (const char* c : {"target_horizontal_deg", "target_vertical_deg"}) pos.series.push_back({c, tms, col(c)});
  plot::Panel vel{"speed", "time (ms)", "deg/s", {}};
  const auto h = col("horizontal_dps"), v = col("vertical_dps"), w = col("torsion_dps");
  std::vector<double> sp;
  for (std::size_t i = 0; i < h.size(); ++i) sp.push_back(std::sqrt(h[i] * h[i] + v[i] * v[i] + w[i] * w[i]));
  vel.series.push_back({"|Fick rate|", tms, sp});
  vel.series.push_back({"horizontal_dps", tms, h});
  vel.series.push_back({"vertical_dps", tms, v});
  plot::Panel inn{"innervation", "time (ms)", "a", {}};
  for (const auto& c : t.columns)
    if (c.rfind("a_", 0) == 0 && c.find("_OL") == std::string::npos) inn.series.push_back({c, tms, col(c)});
  inn.ymin = 0;
  inn.ymax = 1;
  plot::writePanels(path, {pos, vel, inn}, 1, 1000, 1100);
}

}  // namespace strabo::cli
