#include "sail/client/method.h"

#include "sail/common/check.h"
#include "sail/common/strings.h"

namespace sail::client {
namespace {

// Diffusion Policy as deployed in its paper: commanded poses, the teleop
// controller, a chunk started when it arrives.
MethodSpec Dp(double c) {
  MethodSpec m;
  m.speed = {c, c, CriticalSource::kNone};
  return m;
}

// Diffusion Policy at demo speed trained on other action labels.
MethodSpec Relabelled(policy::ActionSource action_source) {
  MethodSpec m = Dp(1.0);
  m.action_source = action_source;
  return m;
}

MethodSpec Sail(double c_fast) {
  MethodSpec m;
  m.action_source = policy::ActionSource::kReached;
  m.gains = controller::GainsSetting::Parse("sim");
  m.feed_forward = true;
  m.placement = ChunkPlacement::kLatencyAware;
  m.speed = {c_fast, 1.0, CriticalSource::kHead};
  // Adaptive speed keeps the targets within half the arm's Cartesian
  // limits (controller::OscLimits, the Franka Panda's), leaving the other
  // half to the feedback that corrects the tracking error: at c 0.2 the
  // demonstrations' motion would otherwise ask for more than the arm can
  // give, the reached states lag the plan and guidance turns off.
  const controller::OscLimits arm;
  m.speed.max_tool_speed_m_s = 0.5 * arm.max_speed_m_s;
  m.speed.max_tool_angular_speed_rad_s = 0.5 * arm.max_angular_speed_rad_s;
  m.guidance = {1.0, 0.02, 0.05, true};
  m.bound_interval = true;
  return m;
}

// A method `m` on ACT as its paper deploys it: a chunk at every step
// (action_steps 1) kept consistent by temporal ensembling with m = 0.01
// instead of guidance.
MethodSpec OnAct(MethodSpec m) {
  m.backbone = policy::Backbone::kAct;
  m.guidance.weight = 0.0;
  m.action_steps = 1;
  m.ensemble_m = 0.01;
  return m;
}

// Every method: its name, summary and how it differs from the base it
// starts from (Diffusion Policy at demo speed, DP-Fast at c_fast or SAIL).
struct MethodRow {
  const char* name;
  const char* summary;
  MethodSpec (*make)(double c_fast);
};

const MethodRow kMethods[] = {
    {"dp", "Diffusion Policy at demo speed: commanded poses, low-gain teleop controller",
     [](double) { return Dp(1.0); }},
    {"dp_fast", "DP-Fast: Diffusion Policy with every interval scaled by a fixed c",
     [](double c) { return Dp(c); }},
    // DP-Fast choosing each chunk among 8 samples by Bidirectional Decoding.
    {"bid_fast",
     "BID-Fast: DP-Fast executing the most coherent of 8 sampled chunks (Bidirectional Decoding)",
     [](double c) {
       MethodSpec m = Dp(c);
       m.bid.samples = 8;
       return m;
     }},
    // Faster only through their labels: small aligned steps merged into one,
    // or each action a waypoint ahead.
    {"awe",
     "AWE: Diffusion Policy trained on AWE waypoint labels, at demo speed, teleop controller",
     [](double) { return Relabelled(policy::ActionSource::kAwe); }},
    {"aggregated_actions",
     "Aggregated Actions: Diffusion Policy on merged delta poses, at demo speed, teleop "
     "controller",
     [](double) { return Relabelled(policy::ActionSource::kAggregated); }},
    {"sail",
     "SAIL: reached poses, high-gain OSC with feed-forward, latency-aware scheduling, "
     "error-adaptive guidance, adaptive speed",
     Sail},
    {"sail_no_hg", "SAIL -HG: SAIL with the low-gain teleop controller",
     [](double c) {
       MethodSpec m = Sail(c);
       m.gains = controller::GainsSetting{};
       m.feed_forward = false;
       return m;
     }},
    {"sail_no_as", "SAIL -AS: SAIL at a fixed speed (no adaptive speed, no tool speed bound)",
     [](double c) {
       MethodSpec m = Sail(c);
       m.speed = {c, c, CriticalSource::kNone};
       return m;
     }},
    {"sail_no_c", "SAIL -C: SAIL without consistency guidance",
     [](double c) {
       MethodSpec m = Sail(c);
       m.guidance.weight = 0.0;
       return m;
     }},
    {"sail_commanded", "SAIL trained on commanded instead of reached poses",
     [](double c) {
       MethodSpec m = Sail(c);
       m.action_source = policy::ActionSource::kCommanded;
       return m;
     }},
    // The paper's alternative to the critical head: a chunk whose predicted
    // gripper command opens or closes runs at c_slow throughout.
    {"sail_gripper", "SAIL with critical actions from predicted gripper events instead of the head",
     [](double c) {
       MethodSpec m = Sail(c);
       m.speed.source = CriticalSource::kGripperEvent;
       return m;
     }},
    // ACT in Diffusion Policy's naive deployment (commanded poses, teleop
    // controller); the paper's SAIL on ACT, where only the consistency
    // mechanism differs.
    {"act", "ACT at demo speed: a chunk every step, temporal ensembling, teleop controller",
     [](double) { return OnAct(Dp(1.0)); }},
    {"act_fast", "ACT-Fast: ACT with every interval scaled by a fixed c",
     [](double c) { return OnAct(Dp(c)); }},
    {"sail_act",
     "SAIL on ACT: SAIL with temporal ensembling over the scheduled chunks in place of guidance",
     [](double c) { return OnAct(Sail(c)); }},
};

}  // namespace

std::string CheckpointKind(const MethodSpec& m) {
  const std::string source = EnumName(m.action_source);
  return m.backbone == policy::Backbone::kAct ? "act_" + source : source;
}

std::vector<std::string> MethodNames() {
  std::vector<std::string> names;
  for (const MethodRow& row : kMethods) names.emplace_back(row.name);
  return names;
}

MethodSpec MethodByName(const std::string& name, double c_fast) {
  SAIL_THROW_UNLESS(c_fast > 0 && c_fast <= 1.0,
                    "speed factor c must be in (0, 1] (c < 1 is faster), got " << c_fast);
  for (const MethodRow& row : kMethods) {
    if (name != row.name) continue;
    MethodSpec m = row.make(c_fast);
    m.name = row.name;
    m.summary = row.summary;
    return m;
  }
  SAIL_THROW("unknown method '" << name << "' (known: " << Join(MethodNames()) << ")");
}

}  // namespace sail::client
