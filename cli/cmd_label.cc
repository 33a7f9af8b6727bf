// `sail label`: SAIL's offline critical-action labels (AWE waypoints +
// DBSCAN, paper appendix) written into a dataset as obs/critical, for
// training the critical head (policy config critical_labels: dataset).
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "cli/commands.h"
#include "sail/common/check.h"
#include "sail/common/progress.h"
#include "sail/dataset/dataset.h"
#include "sail/plot/line_plot.h"
#include "sail/policy/action_encoding.h"
#include "sail/policy/training_set.h"
#include "sail/policy/waypoints.h"

namespace sail::cli {
namespace {

struct LabelOptions {
  std::string dataset, out, plot;
  int plot_demo = 0;
  policy::MotionLabelConfig config;
  int gripper_window = 0;  // samples each side of a gripper change also flagged (0: off)
};

// One arm's reached positions (N x 3) from the actions.
Eigen::MatrixXd ArmPositions(const dataset::Demo& d, int arm) {
  return d.actions_reached.middleCols(policy::kActionDimsPerArm * arm, 3);
}

void SaveLabelPlot(const dataset::Demo& d, const Eigen::VectorXd& s,
                   const policy::MotionLabelConfig& c, bool gripper_events,
                   const std::string& path) {
  plot::LinePlot p;
  p.title = gripper_events ? "critical actions (AWE + DBSCAN, gripper events), first arm"
                           : "critical actions (AWE + DBSCAN), first arm";
  p.x_label = "time (s)";
  p.y_label = "reached position (m)";
  const Eigen::MatrixXd pos = ArmPositions(d, 0);
  const char* axis[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    plot::Series line{axis[k], d.timestamps_s, {}, plot::SeriesColor(k)};
    for (Eigen::Index r = 0; r < pos.rows(); ++r) line.y.push_back(pos(r, k));
    p.series.push_back(line);
  }
  plot::Series crit{"critical (z where flagged)", {}, {}, {214, 39, 40}, true};
  plot::Series way{"AWE waypoints (z)", {}, {}, {0, 0, 0}, true};
  crit.x = d.timestamps_s;  // NaN (not drawn) where not critical
  for (Eigen::Index r = 0; r < pos.rows(); ++r) crit.y.push_back(s[r] > 0.5 ? pos(r, 2) : NAN);
  for (int w : policy::AweWaypoints(pos, c.awe_error_m)) {
    way.x.push_back(d.timestamps_s[static_cast<size_t>(w)]);
    way.y.push_back(pos(w, 2));
  }
  p.series.push_back(crit);
  p.series.push_back(way);
  plot::SavePlot(p, path);
}

void RunLabel(const LabelOptions& o) {
  const std::string out = o.out.empty() ? o.dataset : o.out;
  // Written next to the destination, then renamed: the input is never half-written.
  const std::string tmp = out + ".labelling";
  double critical_fraction = 0.0;
  long long samples = 0;
  {
    dataset::DatasetReader in(o.dataset);
    dataset::DatasetWriter writer(tmp, in.env_args_json());
    const auto& names = in.demo_names();
    SAIL_THROW_UNLESS(
        o.plot_demo >= 0 && o.plot_demo < static_cast<int>(names.size()),
        "--plot-demo " << o.plot_demo << ": the dataset has " << names.size() << " demos");
    ProgressBar bar("label", static_cast<long long>(names.size()),
                    std::max<long long>(1, static_cast<long long>(names.size()) / 10));
    for (size_t k = 0; k < names.size(); ++k) {
      dataset::Demo d = in.Read(names[k], /*with_images=*/true);
      Eigen::VectorXd s;
      try {
        s = policy::DemoCriticalLabels(d.actions, d.actions_reached, o.config, o.gripper_window);
      } catch (const Error& e) {
        SAIL_THROW(o.dataset << ", " << names[k] << ": " << e.what());
      }
      d.obs["critical"] = s;
      writer.Append(d);
      critical_fraction += s.sum();
      samples += s.size();
      if (!o.plot.empty() && static_cast<int>(k) == o.plot_demo)
        SaveLabelPlot(d, s, o.config, o.gripper_window > 0, o.plot);
      bar.Update(static_cast<long long>(k + 1));
    }
    bar.Finish();
    writer.Close();
  }
  std::filesystem::rename(tmp, out);
  std::printf("label: %lld samples, %.1f%% critical -> %s (obs/critical)%s%s\n", samples,
              100.0 * critical_fraction / std::max<long long>(1, samples), out.c_str(),
              o.plot.empty() ? "" : ", plot ", o.plot.c_str());
}

}  // namespace

void RegisterLabelCommand(CLI::App& app) {
  auto o = std::make_shared<LabelOptions>();
  CLI::App* c = app.add_subcommand(
      "label",
      "Label critical actions in a dataset by motion complexity (AWE waypoints on the reached "
      "trajectory, DBSCAN on the waypoints; SAIL appendix) and write them as obs/critical, for "
      "training with critical_labels: dataset.");
  c->add_option("--dataset", o->dataset, "dataset .hdf5 from 'sail collect'")->required();
  c->add_option("--out", o->out, "write here instead of replacing --dataset");
  c->add_option("--plot", o->plot, "PNG of one labelled demo");
  c->add_option("--plot-demo", o->plot_demo, "which demo to plot")->capture_default_str();
  c->add_option("--awe-error", o->config.awe_error_m, "AWE error budget tau (m)")
      ->capture_default_str();
  c->add_option("--eps", o->config.cluster_eps_m, "DBSCAN eps (m)")->capture_default_str();
  c->add_option("--min-points", o->config.cluster_min_points, "DBSCAN minPts")
      ->capture_default_str();
  c->add_option("--gripper-window", o->gripper_window,
                "also flag the samples within this many of a commanded gripper change (the "
                "gripper-event rule beside the motion rule; scripted demos pass grasps too "
                "steadily for AWE to mark them; 0: off)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  c->callback([o] { RunLabel(*o); });
}

}  // namespace sail::cli
