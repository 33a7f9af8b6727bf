// Line plots as PNG files (drawn with OpenCV): loss curves, success rate
// against speed or latency. Axes with ticks, a legend, optional log-y.
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace sail::plot {

struct Series {
  std::string name;
  std::vector<double> x, y;
  std::array<int, 3> rgb = {31, 119, 180};
  bool markers = false;
};

struct LinePlot {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  bool log_y = false;
  // A fixed y range (linear axes) when both are finite, e.g. [0, 1] for a
  // success rate; otherwise the data's.
  double y_min = NAN, y_max = NAN;
  // A fixed x range when both are finite (panels sharing one axis); otherwise the data's.
  double x_min = NAN, x_max = NAN;
  int width_px = 800, height_px = 500;
};

// Writes `plot` to `path` (PNG). Throws sail::Error when there is nothing to
// draw or the file cannot be written. Non-finite points are skipped and break
// the line there (gaps).
void SavePlot(const LinePlot& plot, const std::string& path);

// Writes the plots one above the other into one PNG at `path` (e.g. a loss
// and a success rate over the same steps). Throws as SavePlot does.
void SaveStackedPlots(const std::vector<LinePlot>& panels, const std::string& path);

// A qualitative colour for series i.
std::array<int, 3> SeriesColor(int i);

}  // namespace sail::plot
