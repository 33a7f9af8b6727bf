// `sail rollout`: a trained policy on a task's seeds, in-process and in
// lockstep, the way Diffusion Policy is deployed (predict a chunk, execute
// its first actions, predict again); reports the success rate.
#include <cstdio>

#include "cli/commands.h"
#include "sail/common/check.h"
#include "sail/common/progress.h"
#include "sail/rollout/policy_rollout.h"

namespace sail::cli {
namespace {

struct RolloutOptions {
  std::string policy, task, world;
  int seeds = 10;
  uint64_t first_seed = 1000;
  double speed = 1.0;
  int action_steps = 8;
  std::string gain = "teleop";
  bool trace = false;
};

controller::OscGains ParseGain(const std::string& g, bool* feed_forward) {
  *feed_forward = g != "teleop";
  if (g == "teleop") return controller::TeleopGains();
  if (g == "high") return controller::HighGains();
  if (g == "sim") return controller::SimHighGains();
  double kp = 0;
  try {
    kp = std::stod(g);
  } catch (const std::exception&) {
    SAIL_THROW("--gain must be teleop, high, sim or a stiffness Kp, got '" << g << "'");
  }
  SAIL_THROW_UNLESS(kp > 0, "--gain stiffness must be positive");
  return controller::OscGains::FromStiffness(kp, kp, 1.0);
}

std::string Row(const Eigen::RowVectorXd& r) {
  std::string s;
  char buf[24];
  for (Eigen::Index i = 0; i < std::min<Eigen::Index>(r.size(), 10); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.3f", i ? "," : "", r[i]);
    s += buf;
  }
  return s;
}

void RunRollout(const RolloutOptions& o) {
  auto policy = policy::LoadPolicy(o.policy);
  const std::string task = o.task.empty() ? policy->layout().task : o.task;
  rollout::LocalEpisode ep(worlds::LoadWorldSpec(o.world.empty() ? task : o.world),
                           controller::TeleopGains());
  rollout::PolicyRolloutOptions opts;
  opts.speed = o.speed;
  opts.action_steps = o.action_steps;
  opts.gains = ParseGain(o.gain, &opts.feed_forward);
  if (o.trace)
    opts.on_chunk = [](double t, const policy::PolicyInput& in, const policy::PolicyOutput& out) {
      std::printf("t %6.2f  obs[-1] %s  chunk[0] %s  chunk[-1] %s  critical %.2f  gripper", t,
                  Row(in.obs.row(in.obs.rows() - 1)).c_str(), Row(out.actions.row(0)).c_str(),
                  Row(out.actions.row(out.actions.rows() - 1)).c_str(), out.critical.maxCoeff());
      for (Eigen::Index k = 0; k < out.actions.rows(); ++k) std::printf(" %.3f", out.actions(k, 9));
      std::printf("\n");
    };
  ProgressBar bar("rollout " + task, o.seeds, std::max(1, o.seeds / 10));
  int ok = 0;
  double time_ok = 0, infer = 0;
  for (int k = 0; k < o.seeds; ++k) {
    const rollout::PolicyRolloutResult r =
        rollout::RunPolicyEpisode(&ep, policy.get(), o.first_seed + static_cast<uint64_t>(k), opts);
    ok += r.success;
    if (r.success) time_ok += r.time_s;
    infer += r.mean_inference_s;
    char status[96];
    std::snprintf(status, sizeof status, "success %d/%d", ok, k + 1);
    bar.Update(k + 1, status);
  }
  bar.Finish();
  std::printf(
      "%s: policy %s, speed %.2f, gain %s: success %d/%d (%.0f%%), mean time of successes %.2f s, "
      "inference %.1f ms\n",
      task.c_str(), o.policy.c_str(), o.speed, o.gain.c_str(), ok, o.seeds,
      100.0 * ok / std::max(1, o.seeds), ok ? time_ok / ok : 0.0,
      1000 * infer / std::max(1, o.seeds));
}

}  // namespace

void RegisterRolloutCommand(CLI::App& app) {
  auto o = std::make_shared<RolloutOptions>();
  CLI::App* c = app.add_subcommand(
      "rollout",
      "Run a trained low-dimensional policy on seeds of its task in-process (lockstep, no DDS): "
      "predict a chunk, execute its first --action-steps actions spaced speed x 50 ms, repeat. "
      "Reports the success rate.");
  c->add_option("--policy", o->policy, "checkpoint directory from 'sail train'")->required();
  c->add_option("--task", o->task, "task (default: the one the policy was trained on)");
  c->add_option("--world", o->world, "world file (default: the task's)");
  c->add_option("--seeds", o->seeds, "episodes")->capture_default_str();
  c->add_option("--seed", o->first_seed, "first seed (collected demos use 0, 1, ...)")
      ->capture_default_str();
  c->add_option("--speed", o->speed, "speed factor c (action interval c x 50 ms)")
      ->capture_default_str();
  c->add_option("--action-steps", o->action_steps, "actions executed per chunk")
      ->capture_default_str();
  c->add_option("--gain", o->gain, "controller: teleop (low gain), high, sim, or a stiffness Kp")
      ->capture_default_str();
  c->add_flag("--trace", o->trace,
              "print every predicted chunk (time, newest observation, first and last action)");
  c->callback([o] { RunRollout(*o); });
}

}  // namespace sail::cli
