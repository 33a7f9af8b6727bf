#include "sail/plot/line_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sail/common/check.h"

namespace sail::plot {
namespace {

std::string Tick(double v) {
  char buf[32];
  if (v != 0 && (std::abs(v) < 1e-2 || std::abs(v) >= 1e4))
    std::snprintf(buf, sizeof buf, "%.1e", v);
  else
    std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

cv::Scalar Bgr(const std::array<int, 3>& rgb) { return cv::Scalar(rgb[2], rgb[1], rgb[0]); }

}  // namespace

std::array<int, 3> SeriesColor(int i) {
  static const std::array<int, 3> colors[] = {{31, 119, 180},  {255, 127, 14},  {44, 160, 44},
                                              {214, 39, 40},   {148, 103, 189}, {140, 86, 75},
                                              {227, 119, 194}, {127, 127, 127}};
  return colors[static_cast<size_t>(i) % 8];
}

namespace {

cv::Mat Draw(const LinePlot& p) {
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  auto yv = [&](double y) { return p.log_y ? std::log10(y) : y; };
  for (const auto& s : p.series) {
    SAIL_THROW_UNLESS(s.x.size() == s.y.size(), "plot: series '" << s.name << "' has " << s.x.size()
                                                                 << " x and " << s.y.size()
                                                                 << " y values");
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || (p.log_y && s.y[i] <= 0)) continue;
      x0 = std::min(x0, s.x[i]), x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, yv(s.y[i])), y1 = std::max(y1, yv(s.y[i]));
    }
  }
  SAIL_THROW_UNLESS(std::isfinite(x0) && std::isfinite(y0), "plot '" << p.title << "': no points");
  if (std::isfinite(p.x_min) && std::isfinite(p.x_max) && p.x_max > p.x_min)
    x0 = p.x_min, x1 = p.x_max;
  if (x1 - x0 < 1e-12) x0 -= 0.5, x1 += 0.5;
  if (!p.log_y && std::isfinite(p.y_min) && std::isfinite(p.y_max) && p.y_max > p.y_min)
    y0 = p.y_min, y1 = p.y_max;
  if (y1 - y0 < 1e-12) y0 -= 0.5, y1 += 0.5;
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad, y1 += pad;

  cv::Mat img(p.height_px, p.width_px, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 80, right = 20, top = 58, bottom = 60;
  const int w = p.width_px - left - right, h = p.height_px - top - bottom;
  auto px = [&](double x, double y) {
    return cv::Point(left + static_cast<int>((x - x0) / (x1 - x0) * w),
                     top + h - static_cast<int>((yv(y) - y0) / (y1 - y0) * h));
  };
  const cv::Scalar ink(40, 40, 40), grid(225, 225, 225);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  // Grid and ticks.
  for (int k = 0; k <= 5; ++k) {
    const double xv = x0 + (x1 - x0) * k / 5, yk = y0 + (y1 - y0) * k / 5;
    const int gx = left + w * k / 5, gy = top + h - h * k / 5;
    cv::line(img, {gx, top}, {gx, top + h}, grid, 1);
    cv::line(img, {left, gy}, {left + w, gy}, grid, 1);
    const int label_x = k == 5 ? gx - 40 : gx - 18;  // the last label stays inside the image
    cv::putText(img, Tick(xv), {label_x, top + h + 20}, font, 0.45, ink, 1, cv::LINE_AA);
    cv::putText(img, Tick(p.log_y ? std::pow(10.0, yk) : yk), {5, gy + 5}, font, 0.45, ink, 1,
                cv::LINE_AA);
  }
  cv::rectangle(img, {left, top}, {left + w, top + h}, ink, 1);
  cv::putText(img, p.title, {left, 22}, font, 0.6, ink, 1, cv::LINE_AA);
  cv::putText(img, p.x_label, {left + w / 2 - 40, p.height_px - 15}, font, 0.5, ink, 1,
              cv::LINE_AA);
  cv::putText(img, p.y_label, {5, top - 10}, font, 0.45, ink, 1, cv::LINE_AA);
  // Series and legend.
  int legend_y = top + 18;
  for (const auto& s : p.series) {
    const cv::Scalar c = Bgr(s.rgb);
    bool have = false;
    cv::Point prev;
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || (p.log_y && s.y[i] <= 0)) {
        have = false;  // a gap
        continue;
      }
      const cv::Point q = px(s.x[i], s.y[i]);
      if (have) cv::line(img, prev, q, c, 2, cv::LINE_AA);
      if (s.markers) cv::circle(img, q, 4, c, cv::FILLED, cv::LINE_AA);
      prev = q;
      have = true;
    }
    if (!s.name.empty()) {
      cv::line(img, {left + w - 170, legend_y - 5}, {left + w - 145, legend_y - 5}, c, 3);
      cv::putText(img, s.name, {left + w - 138, legend_y}, font, 0.45, ink, 1, cv::LINE_AA);
      legend_y += 20;
    }
  }
  return img;
}

}  // namespace

void SavePlot(const LinePlot& p, const std::string& path) {
  SAIL_THROW_UNLESS(cv::imwrite(path, Draw(p)), "plot: cannot write '" << path << "'");
}

void SaveStackedPlots(const std::vector<LinePlot>& panels, const std::string& path) {
  SAIL_THROW_UNLESS(!panels.empty(), "plot: no panels to write to '" << path << "'");
  std::vector<cv::Mat> images;
  for (const LinePlot& p : panels) {
    SAIL_THROW_UNLESS(p.width_px == panels.front().width_px,
                      "plot: stacked panels need one width ('" << p.title << "' differs)");
    images.push_back(Draw(p));
  }
  cv::Mat img;
  cv::vconcat(images, img);
  SAIL_THROW_UNLESS(cv::imwrite(path, img), "plot: cannot write '" << path << "'");
}

}  // namespace sail::plot
