#include "sail/policy/learning_curve.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

#include "sail/common/check.h"
#include "sail/plot/line_plot.h"

namespace sail::policy {
namespace {

constexpr const char* kHeader = "step,loss,val_loss,learning_rate,success";

// A value, or an empty field where `measured` is false.
void WriteField(std::ostream& out, double value, bool measured) {
  out << ',';
  if (measured) out << value;
}

}  // namespace

void WriteLearningCurve(const std::vector<CurvePoint>& curve, const std::string& csv_path) {
  // Through a temporary file and a rename: a crash mid-write leaves the
  // previous curve whole, so a resume can always read it.
  const std::string tmp = csv_path + ".tmp";
  std::ofstream csv(tmp);
  SAIL_THROW_UNLESS(csv, "cannot write the learning curve to '" << tmp << "'");
  csv << std::setprecision(std::numeric_limits<double>::max_digits10) << kHeader << "\n";
  for (const CurvePoint& p : curve) {
    csv << p.step;
    WriteField(csv, p.loss, true);
    WriteField(csv, p.val_loss, p.val_loss >= 0);
    WriteField(csv, p.learning_rate, true);
    WriteField(csv, p.success, p.success >= 0);
    csv << "\n";
  }
  csv.close();
  SAIL_THROW_UNLESS(csv, "cannot write the learning curve to '" << tmp << "'");
  std::error_code error;
  std::filesystem::rename(tmp, csv_path, error);
  SAIL_THROW_UNLESS(!error,
                    "cannot write the learning curve to '" << csv_path << "': " << error.message());
}

std::vector<CurvePoint> ReadLearningCurve(const std::string& csv_path) {
  std::ifstream csv(csv_path);
  SAIL_THROW_UNLESS(csv, "cannot read the learning curve '" << csv_path << "'");
  std::vector<CurvePoint> out;
  std::string line;
  std::getline(csv, line);  // header
  for (int row = 2; std::getline(csv, line); ++row) {
    std::vector<std::string> f;
    std::stringstream fields(line);
    for (std::string field; std::getline(fields, field, ',');) f.push_back(field);
    if (!line.empty() && line.back() == ',') f.emplace_back();  // an empty last field
    const auto number = [&](size_t i) {
      if (i >= f.size() || f[i].empty()) return -1.0;
      size_t used = 0;
      const double v = std::stod(f[i], &used);
      if (used != f[i].size()) throw std::invalid_argument(f[i]);
      return v;
    };
    CurvePoint p;
    try {
      if (f.size() < 4) throw std::invalid_argument("too few fields");
      p.step = std::stoi(f[0]);
      p.loss = number(1);
      p.val_loss = number(2);
      p.learning_rate = number(3);
      p.success = number(4);
    } catch (const std::exception&) {
      SAIL_THROW(csv_path << ", row " << row << ": not a learning curve row ('" << kHeader
                          << "'): '" << line << "'");
    }
    out.push_back(p);
  }
  return out;
}

void PlotLearningCurve(const std::vector<CurvePoint>& curve, const std::string& png_path) {
  if (curve.empty()) return;
  plot::LinePlot losses;
  losses.title = "training loss";
  losses.x_label = "step";
  losses.y_label = "loss (log)";
  losses.log_y = true;
  plot::Series train{"train", {}, {}, plot::SeriesColor(0)},
      val{"validation", {}, {}, plot::SeriesColor(1), true},
      success{"rollouts", {}, {}, plot::SeriesColor(2), true};
  for (const CurvePoint& p : curve) {
    train.x.push_back(p.step), train.y.push_back(p.loss);
    if (p.val_loss >= 0) val.x.push_back(p.step), val.y.push_back(p.val_loss);
    if (p.success >= 0) success.x.push_back(p.step), success.y.push_back(p.success);
  }
  losses.series = {train};
  if (!val.x.empty()) losses.series.push_back(val);
  if (success.x.empty()) {
    plot::SavePlot(losses, png_path);
    return;
  }
  plot::LinePlot rollouts;
  rollouts.title = "success of rollouts of the checkpoint";
  rollouts.x_label = "step";
  rollouts.y_label = "success rate";
  rollouts.y_min = 0.0, rollouts.y_max = 1.0;
  rollouts.series = {success};
  // The same step axis in both panels.
  losses.x_min = rollouts.x_min = std::min(train.x.front(), success.x.front());
  losses.x_max = rollouts.x_max = std::max(train.x.back(), success.x.back());
  plot::SaveStackedPlots({losses, rollouts}, png_path);
}

}  // namespace sail::policy
