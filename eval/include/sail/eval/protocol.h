// Evaluation protocols: how an evaluation runs every method on each task,
// beyond the method's own settings (client/method.h). A protocol is a plain
// struct loaded from YAML; eval/protocols/ ships two:
//
//   fixed-delay  one modelled sensing-to-action delay in ms for every
//                method (--delay-ms), Diffusion Policy and its relatives
//                waiting out each inference with the robot holding, one
//                speed factor for every task (--speed): the real-robot-like
//                latency experiment.
//   paper        the SAIL paper's simulation protocol (its appendix
//                "Simulation Experiment Details" and the tables "Controller
//                and SAIL parameters for each simulated task" and "Optimal
//                Hyperparameter for Consistency Guiding"): the delay is the
//                4 actions the robot executes while inference runs (so it
//                scales with c), every method keeps executing its plan
//                meanwhile, 8 actions per chunk, and per task the speed
//                factor, SAIL's OSC stiffness and damping, its CFG weight
//                and its tracking-error bounds.
//
// Units: SI; stiffness in the OSC's 1/s^2 (controller/osc.h).
#pragma once

#include <map>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "sail/client/method.h"

namespace sail::eval {

// What a protocol sets for one task; unset fields keep the evaluation's
// (speed) or the method's own value.
struct TaskProtocol {
  double speed = 0.0;  // c of the fast methods (DP-Fast, BID-Fast, SAIL's c_fast); 0: unset
  // Of the methods with adaptive speed (SAIL and its ablations that keep
  // it): c_slow, the c of critical actions (their own: 1), and c_fast, the
  // c of the others (else `speed`); 0: unset. Precondition once set:
  // c_fast <= c_slow (c < 1 is faster).
  double sail_slow_speed = 0.0;
  double sail_fast_speed = 0.0;
  std::optional<controller::GainsSetting> sail_gains;  // of SAIL's high-gain methods
  double guidance_weight = -1;                         // SAIL's CFG weight w; < 0: unset
  double teb_pos_m = -1;                               // EAG's position bound; < 0: unset
  double teb_ori_rad = -1;                             // EAG's orientation bound; < 0: unset
};

struct EvalProtocol {
  std::string name = "fixed-delay";
  std::string file;  // where it was loaded from (empty: built in)
  // > 0: the delay is this many actions of the robot's plan
  // (client::PolicyRolloutOptions::delay_actions); 0: the evaluation's delay.
  int delay_actions = 0;
  int action_steps = 8;  // actions executed per chunk before the next observation
  // Diffusion Policy and its relatives keep executing their plan while
  // inference runs and place the new chunk latency-aware, as in the paper's
  // simulation (its DP has SOD 1.08: no pause per inference); false: they
  // wait with the robot holding.
  bool latency_aware_baselines = false;
  // Every evaluated task must have an entry (the paper's values exist for
  // its simulated tasks only).
  bool tasks_required = false;
  std::map<std::string, TaskProtocol> tasks;
};

// The built-in "fixed-delay" protocol (nothing per task).
EvalProtocol FixedDelayProtocol();

// A protocol by name (eval/protocols/<name>.yaml under the data tree) or by
// path to a YAML file. Throws sail::Error naming the file, field and line
// for unknown keys, bad values, and tasks that have no world.
EvalProtocol LoadProtocol(const std::string& name_or_path);

// Run-time overrides of a guided method's error-adaptive guidance (sail
// eval --guidance-weight, --teb-pos-m, --teb-ori-rad); < 0: unset. They
// apply after the protocol's, to methods that guide (weight > 0 by
// default); methods without guidance stay without.
struct GuidanceOverride {
  double weight = -1, teb_pos_m = -1, teb_ori_rad = -1;
  bool empty() const { return weight < 0 && teb_pos_m < 0 && teb_ori_rad < 0; }
};

// The speed factor the fast methods run at on `task`: the protocol's, else
// `speed`.
double SpeedFor(const EvalProtocol& protocol, const std::string& task, double speed);

// `method` as the protocol runs it on `task` (MethodByName at SpeedFor,
// then the protocol's placement, action steps, gains and guidance, then
// `guidance`). Throws sail::Error for an unknown method, or a task the
// protocol requires but does not list.
client::MethodSpec MethodFor(const EvalProtocol& protocol, const GuidanceOverride& guidance,
                             const std::string& task, const std::string& method, double speed);

// The protocol and overrides as JSON, for the results' settings file and
// remote workers, and back (throws sail::Error for anything else).
nlohmann::json ToJson(const EvalProtocol& protocol, const GuidanceOverride& guidance);
EvalProtocol ProtocolFromJson(const nlohmann::json& json, GuidanceOverride* guidance);

}  // namespace sail::eval
