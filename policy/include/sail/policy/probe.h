// Offline checks of a trained policy against demonstration windows: how far
// its unguided chunks are from what the demonstrator did, and how closely a
// guided chunk follows its condition when the condition is the demonstrator's
// own next H_c actions (the in-distribution case of the paper's appendix
// "Impact of Action Conditioning on Consistency Guidance"). A policy whose
// guided chunks ignore an in-distribution condition cannot give SAIL
// consistent chunks at run time, whatever the scheduler does.
// No simulator and no DDS in here.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "sail/policy/policy.h"
#include "sail/policy/training_set.h"

namespace sail::policy {

struct ProbeConfig {
  int windows = 64;                 // windows sampled evenly over the set's validation demos
  bool use_training_demos = false;  // probe training windows instead
  // Only windows starting before this sample of their demo (0: all), to
  // look at one phase, e.g. the first approach.
  int max_start_sample = 0;
  double guidance = 1.0;  // w of the guided chunks
  uint64_t seed = 0;
};

struct ProbeResult {
  int windows = 0;
  // Mean tool position error (first arm) of each predicted action against the
  // demonstrator's, per horizon step (H_p values), unguided.
  Eigen::VectorXd unguided_error_m;
  // Mean position error of the first H_c actions against the demonstrator's
  // (the condition), unguided and guided by that very condition.
  double unguided_head_error_m = 0.0;
  double guided_head_error_m = 0.0;
  // The same for the rest of the chunk (actions H_c .. H_p - 1).
  double unguided_tail_error_m = 0.0;
  double guided_tail_error_m = 0.0;
  // Per observation key (the layout's order): how far the first arm's last
  // unguided action moves, on average, when that key's values in every
  // observation row are shifted by `kSensitivityShift` of their normalised
  // range (same sampling seed). Near zero: the policy ignores the key (an
  // object it should reach for, say).
  std::vector<double> key_sensitivity_m;
};

// The shift of ProbeResult::key_sensitivity_m: 0.2 in normalised units, a
// tenth of each column's [-1, 1] range over the training demos.
inline constexpr double kSensitivityShift = 0.2;

// Runs the policy on sampled windows of `set` (built with the policy's own
// config, so observation keys and action source match). Throws sail::Error
// when the set has no windows of the requested kind (and start range) or its
// layout differs.
ProbeResult ProbePolicy(Policy& policy, const TrainingSet& set, const ProbeConfig& config);

}  // namespace sail::policy
