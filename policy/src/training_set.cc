#include "sail/policy/training_set.h"

#include <algorithm>
#include <cmath>

#include "sail/common/check.h"
#include "sail/policy/action_encoding.h"
#include "sail/policy/action_frame.h"
#include "sail/policy/observation_keys.h"
#include "sail/policy/waypoints.h"

namespace sail::policy {

Eigen::VectorXd GripperEventLabels(const Eigen::MatrixXd& actions, int window) {
  const Eigen::Index n = actions.rows();
  Eigen::VectorXd labels = Eigen::VectorXd::Zero(n);
  for (Eigen::Index arm = 0; arm * kActionDimsPerArm < actions.cols(); ++arm) {
    for (Eigen::Index t = 1; t < n; ++t) {
      if (!GripperChangesAt(actions, arm, t)) continue;
      for (Eigen::Index k = std::max<Eigen::Index>(0, t - window);
           k <= std::min<Eigen::Index>(n - 1, t + window); ++k)
        labels[k] = 1.0;
    }
  }
  return labels;
}

Eigen::VectorXd DemoCriticalLabels(const Eigen::MatrixXd& commanded, const Eigen::MatrixXd& reached,
                                   const MotionLabelConfig& motion, int gripper_window) {
  SAIL_THROW_UNLESS(commanded.rows() == reached.rows() && commanded.cols() == reached.cols() &&
                        reached.cols() % kActionDimsPerArm == 0,
                    "critical labels: commanded " << commanded.rows() << "x" << commanded.cols()
                                                  << " and reached " << reached.rows() << "x"
                                                  << reached.cols()
                                                  << " actions differ or are not 10 per arm");
  // Motion complexity per arm, or-ed: a step is critical when any arm's is.
  Eigen::VectorXd s = Eigen::VectorXd::Zero(reached.rows());
  for (Eigen::Index arm = 0; arm * kActionDimsPerArm < reached.cols(); ++arm)
    s = s.cwiseMax(MotionCriticalLabels(reached.middleCols(kActionDimsPerArm * arm, 3), motion));
  // Gripper events on top, when asked.
  if (gripper_window > 0) s = s.cwiseMax(GripperEventLabels(commanded, gripper_window));
  return s;
}

DemoArrays AggregateDemo(const DemoArrays& d) {
  DemoArrays out;
  const std::vector<int> starts =
      AggregatedActionLabels(d.actions, kAggregateMaxNorm_m, kAggregateMinCosine, &out.actions);
  const Eigen::Index m = static_cast<Eigen::Index>(starts.size());
  out.obs.resize(m, d.obs.cols());
  out.critical.resize(m);
  for (Eigen::Index j = 0; j < m; ++j) {
    // The observation where the merged action starts; critical if any step is.
    const Eigen::Index s = starts[static_cast<size_t>(j)];
    const Eigen::Index e = j + 1 < m ? starts[static_cast<size_t>(j + 1)] : d.obs.rows();
    out.obs.row(j) = d.obs.row(s);
    out.critical[j] = d.critical.segment(s, std::max<Eigen::Index>(e - s, 1)).maxCoeff();
  }
  for (const dataset::ImageStack& in : d.images) {
    dataset::ImageStack kept;
    kept.height_px = in.height_px;
    kept.width_px = in.width_px;
    const size_t frame = static_cast<size_t>(in.height_px) * in.width_px * 3;
    for (int s : starts)
      kept.rgb.insert(kept.rgb.end(), in.rgb.begin() + static_cast<std::ptrdiff_t>(s * frame),
                      in.rgb.begin() + static_cast<std::ptrdiff_t>((s + 1) * frame));
    out.images.push_back(std::move(kept));
  }
  return out;
}

int ObsKeyColumn(const PolicyLayout& layout, size_t k) {
  int col = 0;
  for (size_t i = 0; i < k; ++i) col += layout.obs_key_dims[i];
  return col;
}

TrainingSet TrainingSet::Load(const std::string& path, const PolicyConfig& config) {
  CheckPolicyConfig(config);
  dataset::DatasetReader reader(path);
  SAIL_THROW_UNLESS(!reader.demo_names().empty(), "dataset '" << path << "' has no demos");
  const dataset::DatasetReader::Origin origin = reader.origin();
  PolicyLayout layout;
  layout.task = origin.task;
  layout.world = origin.world;
  layout.obs_keys = config.obs_keys;
  layout.cameras = config.cameras;
  layout.action_source = config.action_source;
  std::vector<DemoArrays> demos;
  for (const auto& name : reader.demo_names()) {
    dataset::Demo d = reader.Read(name, !config.cameras.empty());
    AddDerivedObservations(&d.obs);
    const std::string where = "dataset '" + path + "' " + name;
    DemoArrays a;
    // Observation keys, concatenated in config order.
    std::vector<int> dims;
    Eigen::Index cols = 0;
    for (const auto& key : config.obs_keys) {
      const auto it = d.obs.find(key);
      SAIL_THROW_UNLESS(it != d.obs.end(), where << ": no observation '" << key << "'");
      dims.push_back(static_cast<int>(it->second.cols()));
      cols += it->second.cols();
    }
    a.obs.resize(d.num_samples(), cols);
    Eigen::Index at = 0;
    for (const auto& key : config.obs_keys) {
      const dataset::RowMatrix& m = d.obs.at(key);
      a.obs.middleCols(at, m.cols()) = m;
      at += m.cols();
    }
    if (config.action_source == ActionSource::kReached)
      a.actions = d.actions_reached;
    else if (config.action_source == ActionSource::kAwe)
      a.actions = AweWaypointActions(d.actions, config.awe_error_m);
    else
      a.actions = d.actions;
    if (config.critical_labels == CriticalLabels::kDataset) {
      const auto it = d.obs.find("critical");
      SAIL_THROW_UNLESS(it != d.obs.end(), where << ": no obs/critical labels (run 'sail label' "
                                                    "first, or use critical_labels: gripper)");
      a.critical = it->second.col(0);
    } else {
      a.critical = GripperEventLabels(d.actions, config.gripper_event_window);
    }
    for (const auto& camera : config.cameras) {
      const auto it = d.images.find(camera);
      SAIL_THROW_UNLESS(it != d.images.end(), where << ": no images of camera '" << camera << "'");
      a.images.push_back(it->second);
    }
    if (config.action_source == ActionSource::kAggregated) a = AggregateDemo(a);
    if (demos.empty()) {
      layout.obs_key_dims = dims;
      layout.obs_dim = static_cast<int>(cols);
      layout.action_dim = static_cast<int>(a.actions.cols());
      if (!a.images.empty()) {
        layout.image_height_px = a.images[0].height_px;
        layout.image_width_px = a.images[0].width_px;
      }
    }
    SAIL_THROW_UNLESS(dims == layout.obs_key_dims && a.actions.cols() == layout.action_dim,
                      where << ": observation or action dimensions differ from demo_0's");
    for (const auto& s : a.images)
      SAIL_THROW_UNLESS(
          s.height_px == layout.image_height_px && s.width_px == layout.image_width_px,
          where << ": all cameras must have one image size");
    demos.push_back(std::move(a));
  }
  const int val = static_cast<int>(std::floor(config.val_fraction * demos.size()));
  return FromDemos(std::move(demos), layout, config, val);
}

TrainingSet TrainingSet::FromDemos(std::vector<DemoArrays> demos, PolicyLayout layout,
                                   const PolicyConfig& config, int val_demos) {
  SAIL_THROW_UNLESS(!demos.empty(), "training set: no demos");
  SAIL_THROW_UNLESS(val_demos >= 0 && val_demos < static_cast<int>(demos.size()),
                    "training set: " << val_demos << " validation demos of " << demos.size());
  TrainingSet s;
  s.config_ = config;
  s.layout_ = std::move(layout);
  s.demos_ = std::move(demos);
  s.Build(val_demos);
  return s;
}

void TrainingSet::Build(int val_demos) {
  const int first_val = static_cast<int>(demos_.size()) - val_demos;
  Eigen::Index obs_rows = 0, action_rows = 0;
  for (int d = 0; d < first_val; ++d) {
    obs_rows += demos_[static_cast<size_t>(d)].obs.rows();
    action_rows += demos_[static_cast<size_t>(d)].actions.rows();
  }
  Eigen::MatrixXd all_obs(obs_rows, layout_.obs_dim), all_actions(action_rows, layout_.action_dim);
  Eigen::Index o = 0, a = 0;
  for (int d = 0; d < static_cast<int>(demos_.size()); ++d) {
    const DemoArrays& demo = demos_[static_cast<size_t>(d)];
    SAIL_THROW_UNLESS(demo.samples() > 0 && demo.actions.rows() == demo.samples() &&
                          demo.critical.size() == demo.samples(),
                      "training set: demo " << d << " has inconsistent arrays");
    auto& windows = d < first_val ? train_ : val_;
    for (int t = 0; t < demo.samples(); ++t) windows.emplace_back(d, t);
    if (d >= first_val) continue;
    all_obs.middleRows(o, demo.obs.rows()) = demo.obs;
    all_actions.middleRows(a, demo.actions.rows()) = demo.actions;
    o += demo.obs.rows();
    a += demo.actions.rows();
  }
  if (layout_.obs_dim > 0) obs_norm_ = LimitsNormalizer::Fit(all_obs, config_.normalizer_min_range);
  action_norm_ = FitActionNormalizer(first_val, all_actions);
  // The gripper widths the training demos command, per arm.
  layout_.gripper_levels_m.assign(static_cast<size_t>(layout_.action_dim / kActionDimsPerArm), {});
  for (size_t arm = 0; arm < layout_.gripper_levels_m.size(); ++arm)
    layout_.gripper_levels_m[arm] = GripperLevels(all_actions, static_cast<Eigen::Index>(arm));
}

LimitsNormalizer TrainingSet::FitActionNormalizer(int train_demos,
                                                  const Eigen::MatrixXd& all_actions) const {
  const ActionFrame frame(config_, layout_);
  if (!frame.relative()) return LimitsNormalizer::Fit(all_actions, config_.normalizer_min_range);
  // Relative positions: the limits over every step of every training window
  // (an action's offset depends on the window's observation), streamed.
  SAIL_THROW_UNLESS(all_actions.allFinite(), "normaliser: data contains NaN or inf");
  Eigen::VectorXd lo = Eigen::VectorXd::Constant(layout_.action_dim, HUGE_VAL);
  Eigen::VectorXd hi = Eigen::VectorXd::Constant(layout_.action_dim, -HUGE_VAL);
  Eigen::MatrixXd obs, actions;
  Eigen::VectorXd critical;
  for (int d = 0; d < train_demos; ++d) {
    for (int t = 0; t < demos_[static_cast<size_t>(d)].samples(); ++t) {
      Window(d, t, &obs, &actions, &critical);
      frame.ToPolicy(obs, &actions);
      lo = lo.cwiseMin(actions.colwise().minCoeff().transpose());
      hi = hi.cwiseMax(actions.colwise().maxCoeff().transpose());
    }
  }
  return LimitsNormalizer::FromLimits(lo, hi, config_.normalizer_min_range);
}

void TrainingSet::Window(int demo, int t, Eigen::MatrixXd* obs, Eigen::MatrixXd* actions,
                         Eigen::VectorXd* critical) const {
  const DemoArrays& d = demos_.at(static_cast<size_t>(demo));
  const int n = d.samples();
  const int to = config_.obs_horizon, hp = config_.pred_horizon;
  obs->resize(to, layout_.obs_dim);
  for (int k = 0; k < to; ++k) obs->row(k) = d.obs.row(std::clamp(t - to + 1 + k, 0, n - 1));
  actions->resize(hp, layout_.action_dim);
  critical->resize(hp);
  for (int k = 0; k < hp; ++k) {
    const int r = std::min(t + k, n - 1);
    actions->row(k) = d.actions.row(r);
    (*critical)[k] = d.critical[r];
  }
}

int TrainingSet::FrameIndex(int demo, int t, int k) const {
  const int n = demos_.at(static_cast<size_t>(demo)).samples();
  return std::clamp(t - config_.obs_horizon + 1 + k, 0, n - 1);
}

}  // namespace sail::policy
