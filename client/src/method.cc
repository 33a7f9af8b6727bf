#include "sail/client/method.h"

#include "sail/common/check.h"
#include "sail/common/strings.h"

namespace sail::client {
namespace {

// Diffusion Policy as deployed in its paper: commanded poses, the teleop
// controller, a chunk started when it arrives.
MethodSpec Dp(double c) {
  MethodSpec m;
  m.name = "dp";
  m.summary = "Diffusion Policy at demo speed: commanded poses, low-gain teleop controller";
  m.speed = {c, c, CriticalSource::kNone};
  return m;
}

// A baseline that is Diffusion Policy at demo speed on other action labels.
MethodSpec RelabelledDp(const std::string& name, const std::string& action_source,
                        const std::string& summary) {
  MethodSpec m = Dp(1.0);
  m.name = name;
  m.action_source = action_source;
  m.summary = summary;
  return m;
}

MethodSpec Sail(double c_fast) {
  MethodSpec m;
  m.name = "sail";
  m.summary =
      "SAIL: reached poses, high-gain OSC with feed-forward, latency-aware scheduling, "
      "error-adaptive guidance, adaptive speed";
  m.action_source = "reached";
  m.gains = "sim";
  m.feed_forward = true;
  m.placement = ChunkPlacement::kLatencyAware;
  m.speed = {c_fast, 1.0, CriticalSource::kHead};
  m.guidance = {1.0, 0.02, 0.05, true};
  m.bound_interval = true;
  return m;
}

}  // namespace

std::vector<std::string> MethodNames() {
  return {"dp",          "dp_fast",    "bid_fast",   "awe",       "aggregated_actions",
          "sail",        "sail_no_hg", "sail_no_as", "sail_no_c", "sail_commanded",
          "sail_gripper"};
}

MethodSpec MethodByName(const std::string& name, double c_fast) {
  SAIL_THROW_UNLESS(c_fast > 0 && c_fast <= 1.0,
                    "speed factor c must be in (0, 1] (c < 1 is faster), got " << c_fast);
  if (name == "dp") return Dp(1.0);
  if (name == "dp_fast") {
    MethodSpec m = Dp(c_fast);
    m.name = name;
    m.summary = "DP-Fast: Diffusion Policy with every interval scaled by a fixed c";
    return m;
  }
  // DP-Fast choosing each chunk among 8 samples by Bidirectional Decoding.
  if (name == "bid_fast") {
    MethodSpec m = Dp(c_fast);
    m.name = name;
    m.summary =
        "BID-Fast: DP-Fast executing the most coherent of 8 sampled chunks (Bidirectional "
        "Decoding)";
    m.bid.samples = 8;
    return m;
  }
  // Faster only through their labels: small aligned steps merged into one,
  // or each action a waypoint ahead.
  if (name == "aggregated_actions")
    return RelabelledDp(name, "aggregated",
                        "Aggregated Actions: Diffusion Policy on merged delta poses, at demo "
                        "speed, teleop controller");
  if (name == "awe")
    return RelabelledDp(name, "awe",
                        "AWE: Diffusion Policy trained on AWE waypoint labels, at demo speed, "
                        "teleop controller");
  MethodSpec m = Sail(c_fast);
  m.name = name;
  if (name == "sail") return m;
  if (name == "sail_no_hg") {
    m.gains = "teleop";
    m.feed_forward = false;
    m.summary = "SAIL -HG: SAIL with the low-gain teleop controller";
    return m;
  }
  if (name == "sail_no_as") {
    m.speed = {c_fast, c_fast, CriticalSource::kNone};
    m.summary = "SAIL -AS: SAIL at a fixed speed (no adaptive speed)";
    return m;
  }
  if (name == "sail_no_c") {
    m.guidance.weight = 0.0;
    m.summary = "SAIL -C: SAIL without consistency guidance";
    return m;
  }
  if (name == "sail_commanded") {
    m.action_source = "commanded";
    m.summary = "SAIL trained on commanded instead of reached poses";
    return m;
  }
  // The paper's alternative to the critical head: a chunk whose predicted
  // gripper command opens or closes runs at c_slow throughout.
  if (name == "sail_gripper") {
    m.speed.source = CriticalSource::kGripperEvent;
    m.summary = "SAIL with critical actions from predicted gripper events instead of the head";
    return m;
  }
  const std::string known = Join(MethodNames());
  SAIL_THROW("unknown method '" << name << "' (known: " << known << ")");
}

}  // namespace sail::client
