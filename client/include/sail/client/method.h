// The ways to run a policy that the paper compares (Table 1 and the
// ablations), as plain settings of one runtime: which actions the policy
// was trained on, which controller tracks them, how chunks are scheduled,
// guidance and speed. Select by name (MethodByName); every field can be
// overridden afterwards (e.g. the speed of DP-Fast).
#pragma once

#include <string>
#include <vector>

#include "sail/client/action_scheduler.h"
#include "sail/client/guidance.h"
#include "sail/client/speed_modulation.h"
#include "sail/controller/osc.h"
#include "sail/policy/bid.h"
#include "sail/policy/config.h"

namespace sail::client {

struct MethodSpec {
  std::string name;
  std::string summary;
  // The policy's training target and network (the checkpoint must match;
  // runners check both).
  policy::ActionSource action_source = policy::ActionSource::kCommanded;
  policy::Backbone backbone = policy::Backbone::kDiffusion;
  controller::GainsSetting gains;  // the demonstrations' teleop gains unless set
  bool feed_forward = false;       // spline velocity as feed-forward
  ChunkPlacement placement = ChunkPlacement::kAtArrival;
  // Actions executed before the next observation (receding horizon).
  int action_steps = 8;
  SpeedConfig speed;
  GuidanceConfig guidance{0.0, 0.02, 0.05, true};
  // Bound delta_t below by delay / (H_p - H_c) (SAIL); off for the baselines.
  bool bound_interval = false;
  // ACT's temporal ensembling (temporal_ensemble.h) when >= 0, with this
  // decay m: every chunk is kept for as long as its schedule lasts, and each
  // action executed is the weighted mean of every kept chunk's prediction
  // for its scheduled time (ACT's, with action_steps 1: a chunk per step).
  // < 0: off, the new chunk replaces the old plan.
  double ensemble_m = -1.0;
  // Bidirectional Decoding: sample bid.samples chunks per decision, execute
  // the most coherent one (BID-Fast); off (0) for the others.
  policy::BidConfig bid;
};

// dp, dp_fast, bid_fast, awe, aggregated_actions, sail, sail_no_hg, sail_no_as, sail_no_c,
// sail_commanded, sail_gripper (adaptive speed from predicted gripper events);
// on ACT: act, act_fast, sail_act (SAIL with temporal ensembling in place of
// guidance).
// `c_fast` sets the fast speed factor of the fast methods (DP-Fast's fixed
// c; SAIL's c_fast; SAIL's c_slow stays 1). Throws sail::Error for an
// unknown name, listing the known ones.
MethodSpec MethodByName(const std::string& name, double c_fast = 0.5);
std::vector<std::string> MethodNames();

// The kind of checkpoint a method runs, as evaluation names checkpoints
// (<task>_<kind>): the action source ("commanded", "reached", ...),
// prefixed "act_" for the ACT backbone.
std::string CheckpointKind(const MethodSpec& m);

}  // namespace sail::client
