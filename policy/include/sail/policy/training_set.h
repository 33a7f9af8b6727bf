// A demonstration dataset turned into training windows (no LibTorch): per
// demo the observation rows (the configured keys concatenated), the action
// rows (commanded or reached poses), critical flags, and camera frames; a
// window at sample t holds observations t-T_o+1 .. t and actions t .. t+H_p-1
// (both clamped at the demo's ends, i.e. edge padding). Demos are split by
// index into training and held-out validation demos.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "sail/dataset/dataset.h"
#include "sail/policy/config.h"
#include "sail/policy/normalizer.h"
#include "sail/policy/waypoints.h"

namespace sail::policy {

// What a policy consumes and produces; checked when a checkpoint is loaded
// against the robot/task it is used for.
struct PolicyLayout {
  std::string task, world;
  std::vector<std::string> obs_keys;
  std::vector<int> obs_key_dims;
  int obs_dim = 0;     // sum of obs_key_dims
  int action_dim = 0;  // 10 per arm
  std::vector<std::string> cameras;
  int image_height_px = 0, image_width_px = 0;
  ActionSource action_source = ActionSource::kReached;
  // Per arm, the gripper widths the training demos command (GripperLevels),
  // m; the runtime snaps predicted widths to them. Empty in checkpoints
  // written before the levels were recorded: the runtime then snaps to open
  // or closed.
  std::vector<std::vector<double>> gripper_levels_m;
};

// The observation column where key `k` (an index into obs_keys) starts.
// Precondition: k < obs_key_dims.size().
int ObsKeyColumn(const PolicyLayout& layout, size_t k);

struct DemoArrays {
  Eigen::MatrixXd obs;                      // (N, obs_dim)
  Eigen::MatrixXd actions;                  // (N, action_dim)
  Eigen::VectorXd critical;                 // (N) 0/1
  std::vector<dataset::ImageStack> images;  // one per camera
  int samples() const { return static_cast<int>(obs.rows()); }
};

// Critical flags from gripper events: samples within `window` of a change of
// any arm's gripper command (column 9 of each 10) by more than 5 mm.
Eigen::VectorXd GripperEventLabels(const Eigen::MatrixXd& actions, int window);

// SAIL's offline critical flags of one demo (what `sail label` writes):
// motion complexity of each arm's reached path (MotionCriticalLabels on
// columns 0-2 of each 10 of `reached`), or-ed over the arms, and, when
// gripper_window > 0, also GripperEventLabels(commanded, gripper_window).
// Scripted demos move straight and steadily through a grasp, so AWE puts few
// waypoints there and the motion rule alone can miss it. Precondition: both
// matrices have the same rows and 10 columns per arm.
Eigen::VectorXd DemoCriticalLabels(const Eigen::MatrixXd& commanded, const Eigen::MatrixXd& reached,
                                   const MotionLabelConfig& motion, int gripper_window);

// A demo as the Aggregated Actions baseline learns it (commanded actions
// in): one sample per merged action (AggregatedActionLabels), at the
// observation (and frame) where it starts; critical if any step it merges is.
DemoArrays AggregateDemo(const DemoArrays& demo);

class TrainingSet {
 public:
  // Reads every demo of `path`. Throws sail::Error when a key or camera is
  // missing, the dataset is empty, or demos disagree on dimensions.
  static TrainingSet Load(const std::string& path, const PolicyConfig& config);
  // From arrays in memory (tests, synthetic data); the first `val_demos`
  // demos at the end are held out.
  static TrainingSet FromDemos(std::vector<DemoArrays> demos, PolicyLayout layout,
                               const PolicyConfig& config, int val_demos);

  const PolicyLayout& layout() const { return layout_; }
  const std::vector<DemoArrays>& demos() const { return demos_; }
  // (demo, t) of every window, training and validation.
  const std::vector<std::pair<int, int>>& train_windows() const { return train_; }
  const std::vector<std::pair<int, int>>& val_windows() const { return val_; }
  // Fitted on the training demos; the action normaliser in the policy's
  // action frame (action_frame.h: for relative positions, over the offsets
  // of every training window).
  const LimitsNormalizer& obs_normalizer() const { return obs_norm_; }
  const LimitsNormalizer& action_normalizer() const { return action_norm_; }

  // The window's rows, unnormalised and in world positions: obs (T_o, obs_dim), actions (H_p,
  // action_dim), critical (H_p).
  void Window(int demo, int t, Eigen::MatrixXd* obs, Eigen::MatrixXd* actions,
              Eigen::VectorXd* critical) const;
  // Frame index of camera c for observation row k of window (demo, t).
  int FrameIndex(int demo, int t, int k) const;

 private:
  void Build(int val_demos);
  LimitsNormalizer FitActionNormalizer(int train_demos, const Eigen::MatrixXd& all_actions) const;
  PolicyConfig config_;
  PolicyLayout layout_;
  std::vector<DemoArrays> demos_;
  std::vector<std::pair<int, int>> train_, val_;
  LimitsNormalizer obs_norm_, action_norm_;
};

}  // namespace sail::policy
