// Line and contour plots as PNG (PLplot's cairo driver) or SVG (PLplot's own SVG driver, which
// writes text as <text> elements, so an SVG's labels are searchable; cairo's writes glyph
// outlines), written atomically. The format follows the file extension (.png or .svg). Only
// plot.cpp includes PLplot.
#pragma once
#include <string>
#include <vector>

namespace strabo::plot {

enum class Symbol { Dot, Square };

struct Series {
  std::string label;
  std::vector<double> x, y;
  bool markers = false;  ///< draw points instead of a line (a non-finite point breaks a line)
  int colour = -1;       ///< palette index; -1: by position in the panel
  Symbol symbol = Symbol::Dot;  ///< marker shape
};

struct Panel {
  std::string title, xlabel, ylabel;
  std::vector<Series> series;
  /// Optional fixed axis ranges (used when min < max).
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;
  bool equal_axes = false;
  double xtick = 0, ytick = 0;  ///< major tick and grid-line step (0: automatic)
  std::string caption{};        ///< one line under the panel
};

/// Panels stacked in `columns` columns. @throws Error on an empty panel or a bad extension.
void writePanels(const std::string& path, const std::vector<Panel>& panels, int columns = 1,
                 int width_px = 1000, int height_px = 0);

/// A contour plot of z over a regular grid (x[i], y[j]) with z[j][i], with labelled levels.
struct Contour {
  std::string title, xlabel, ylabel;
  std::vector<double> x, y;
  std::vector<std::vector<double>> z;  ///< z[j][i] at (x[i], y[j])
  std::vector<double> levels;
};
void writeContours(const std::string& path, const std::vector<Contour>& panels, int columns = 2);

}  // namespace strabo::plot
