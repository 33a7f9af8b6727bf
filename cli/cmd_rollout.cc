// `sail rollout`: a trained policy on a task's seeds in lockstep, in process
// or as the DDS client of a running `sail server`, run by one of the paper's
// methods (DP, DP-Fast, SAIL and its ablations); reports success, time,
// guidance and exhaustion.
#include <cmath>
#include <cstdio>

#include "cli/commands.h"
#include "cli/dds_options.h"
#include "cli/enum_option.h"
#include "cli/stream_table.h"
#include "sail/client/dds_episode.h"
#include "sail/client/policy_runtime.h"
#include "sail/common/check.h"
#include "sail/common/latency.h"
#include "sail/common/progress.h"
#include "sail/common/strings.h"
#include "sail/eval/protocol.h"
#include "sail/eval/runner.h"
#include "sail/protocol/dds.h"
#include "sail/rollout/local_episode.h"

namespace sail::cli {
namespace {

struct RolloutOptions {
  std::string policy, weak_policy, task, world, method = "dp";
  int seeds = 10;
  uint64_t first_seed = 1000;
  double speed = 0.5;
  double delay_ms = 0.0;
  int delay_actions = -1;  // < 0: the protocol's
  std::string protocol = "fixed-delay";
  eval::GuidanceOverride guidance;
  std::string delay_jitter;
  std::string latency_file;
  bool measured_delay = false;
  bool realtime = false;
  int action_steps = -1;                     // < 0: the protocol's
  double max_tool_speed_m_s = -1;            // < 0: the method's
  double max_tool_angular_speed_rad_s = -1;  // < 0: the method's
  std::string gain;                          // empty: the method's
  bool trace = false;
  eval::Transport transport = eval::Transport::kProcess;
  DdsOptions dds;  // --transport dds
};

// The first `count` values of a row, comma-separated (all of them by default).
std::string Row(const Eigen::RowVectorXd& r, Eigen::Index count = -1) {
  std::string s;
  char buf[24];
  const Eigen::Index n = count < 0 ? r.size() : std::min(r.size(), count);
  for (Eigen::Index i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%s%.3f", i ? "," : "", r[i]);
    s += buf;
  }
  return s;
}

void RunRollout(const RolloutOptions& o) {
  auto policy = policy::LoadPolicy(o.policy);
  const std::string task = o.task.empty() ? policy->layout().task : o.task;
  worlds::WorldSpec spec = worlds::LoadWorldSpec(o.world.empty() ? task : o.world);
  // In process, or the client of a served world of the same file.
  std::unique_ptr<protocol::Participant> participant;
  std::unique_ptr<client::RobotEpisode> episode;
  client::DdsEpisode* dds_episode = nullptr;  // the same, over DDS
  if (o.transport == eval::Transport::kProcess) {
    episode = std::make_unique<rollout::LocalEpisode>(std::move(spec), controller::TeleopGains());
  } else {
    participant = std::make_unique<protocol::Participant>(MakeDdsConfig(o.dds));
    client::DdsEpisodeConfig dds;
    // Real time: the states do not wait for object poses, so neither do we.
    if (o.realtime) dds.object_wait_s = 0.002;
    auto remote = std::make_unique<client::DdsEpisode>(*participant, std::move(spec),
                                                       controller::TeleopGains(), dds);
    dds_episode = remote.get();
    episode = std::move(remote);
  }
  client::RobotEpisode& ep = *episode;
  client::PolicyRolloutOptions opts;
  const eval::EvalProtocol protocol = eval::LoadProtocol(o.protocol);
  opts.method = eval::MethodFor(protocol, o.guidance, task, o.method, o.speed);
  if (o.action_steps >= 0) opts.method.action_steps = o.action_steps;
  if (o.max_tool_speed_m_s >= 0) opts.method.speed.max_tool_speed_m_s = o.max_tool_speed_m_s;
  if (o.max_tool_angular_speed_rad_s >= 0)
    opts.method.speed.max_tool_angular_speed_rad_s = o.max_tool_angular_speed_rad_s;
  opts.delay_actions = o.delay_actions >= 0 ? o.delay_actions : protocol.delay_actions;
  if (!o.gain.empty()) {
    opts.method.gains = controller::GainsSetting::Parse(o.gain);
    opts.method.feed_forward = opts.method.gains.high_gain();
  }
  SAIL_THROW_UNLESS(o.delay_ms >= 0, "--delay-ms must be >= 0");
  opts.inference_delay_s = o.delay_ms / 1000.0;
  // The inference stream of a latency file: its fixed part adds to --delay-ms.
  if (!o.latency_file.empty()) {
    const LatencySpec inference = LoadLatencyConfig(o.latency_file).inference;
    opts.inference_delay_s += inference.fixed_s;
    opts.inference_jitter = inference;
    opts.inference_jitter.fixed_s = 0.0;
  }
  if (!o.delay_jitter.empty())
    opts.inference_jitter = ParseLatencySpec(o.delay_jitter, "inference");
  opts.measured_delay = o.measured_delay;
  std::unique_ptr<policy::Policy> weak;
  if (!o.weak_policy.empty()) {
    SAIL_THROW_UNLESS(opts.method.bid.samples >= 2,
                      "--weak-policy is BID's forward contrast: use it with --method bid_fast");
    weak = policy::LoadPolicy(o.weak_policy);
    opts.bid_weak = weak.get();
  }
  SAIL_THROW_UNLESS(!o.realtime || o.transport == eval::Transport::kDds,
                    "--realtime drives a served world: use it with --transport dds against "
                    "'sail server --clock realtime'");
  opts.async_inference = o.realtime;
  if (o.trace)
    opts.on_chunk = [](double t, const policy::PolicyInput& in, const policy::PolicyOutput& out,
                       double w) {
      std::printf("t %6.2f  w %.1f  obs[-1] %s  chunk[0] %s  chunk[-1] %s  critical %.2f  gripper",
                  t, w, Row(in.obs.row(in.obs.rows() - 1)).c_str(),
                  Row(out.actions.row(0), 10).c_str(),
                  Row(out.actions.row(out.actions.rows() - 1), 10).c_str(),
                  out.critical.size() ? out.critical.maxCoeff() : 0.0);
      for (Eigen::Index k = 0; k < out.actions.rows(); ++k) std::printf(" %.3f", out.actions(k, 9));
      std::printf("\n");
    };
  ProgressBar bar("rollout " + task, o.seeds, std::max(1, o.seeds / 10));
  int ok = 0, exhaustions = 0, stale_guided = 0, speed_bounded = 0;
  double time_ok = 0, infer = 0, guided = 0, speed = 0;
  for (int k = 0; k < o.seeds; ++k) {
    const client::PolicyRolloutResult r =
        client::RunPolicyEpisode(&ep, policy.get(), o.first_seed + static_cast<uint64_t>(k), opts);
    ok += r.success;
    if (r.success) time_ok += r.time_s;
    infer += r.mean_inference_s;
    guided += r.guided_ratio();
    speed += r.mean_speed_factor;
    exhaustions += r.schedule.exhaustions;
    stale_guided += r.stale_guided_inferences;
    speed_bounded += r.speed_bounded_intervals;
    char status[96];
    std::snprintf(status, sizeof status, "success %d/%d", ok, k + 1);
    bar.Update(k + 1, status);
  }
  bar.Finish();
  const double n = std::max(1, o.seeds);
  std::printf(
      "%s: method %s, policy %s, c %.2f, delay %s%s, gains %s: success %d/%d (%.0f%%), mean "
      "time of successes %.2f s, mean c %.2f, guided %.0f%%, action exhaustions %d, inference "
      "%.1f ms\n",
      task.c_str(), o.method.c_str(), o.policy.c_str(), opts.method.speed.c_fast,
      (opts.delay_actions > 0
           ? std::to_string(opts.delay_actions) + " actions"
           : std::to_string(static_cast<int>(std::lround(1e3 * opts.inference_delay_s))) + " ms")
          .c_str(),
      opts.inference_jitter.is_zero()
          ? (opts.measured_delay ? " + measured" : "")
          : (" + jitter up to " +
             std::to_string(static_cast<int>(1e3 * LatencyPlanningBound(opts.inference_jitter))) +
             " ms")
                .c_str(),
      opts.method.gains.name.c_str(), ok, o.seeds, 100.0 * ok / n, ok ? time_ok / ok : 0.0,
      speed / n, 100 * guided / n, exhaustions, 1000 * infer / n);
  if (stale_guided > 0)
    std::printf(
        "  %d guided chunks arrived after the action following their H_c conditioned ones was "
        "due, so their executed actions were unguided (a measured delay longer than guidance "
        "covers, or a chunk whose actions run faster than those of the plan it replaced)\n",
        stale_guided);
  if (speed_bounded > 0)
    std::printf("  %d intervals stretched to keep the tool within %.2f m/s and %.2f rad/s\n",
                speed_bounded, opts.method.speed.max_tool_speed_m_s,
                opts.method.speed.max_tool_angular_speed_rad_s);
  // Over DDS: the last episode's latency per stream, as both sides measured it.
  if (dds_episode) {
    PrintStreamHeader(stdout);
    PrintStreams(stdout, "client", dds_episode->health().streams);
    PrintStreams(stdout, "server", dds_episode->server_streams());
  }
}

}  // namespace

void RegisterRolloutCommand(CLI::App& app) {
  auto o = std::make_shared<RolloutOptions>();
  CLI::App* c = app.add_subcommand(
      "rollout",
      "Run a trained low-dimensional policy on seeds of its task in lockstep, in process or "
      "(--transport dds) as the client of a running 'sail server', the way --method runs it "
      "(dp, dp_fast, awe, aggregated_actions, sail and its ablations; act, act_fast and sail_act "
      "on ACT policies; see docs/sail.md), with a "
      "modelled inference delay in sim time. Reports success, time, guided-inference ratio and "
      "action exhaustions; over DDS also the latency per stream both sides measured.");
  c->add_option("--policy", o->policy, "checkpoint directory from 'sail train'")->required();
  c->add_option("--weak-policy", o->weak_policy,
                "bid_fast: an early checkpoint of the same training, for BID's forward contrast "
                "(default: the samples are contrasted among themselves)");
  c->add_option("--task", o->task, "task (default: the one the policy was trained on)");
  c->add_option("--world", o->world, "world file (default: the task's)");
  c->add_option("--seeds", o->seeds, "episodes")->capture_default_str();
  c->add_option("--seed", o->first_seed, "first seed (collected demos use 0, 1, ...)")
      ->capture_default_str();
  c->add_option("--method", o->method, "how to run the policy: " + Join(client::MethodNames()))
      ->capture_default_str();
  c->add_option("--speed", o->speed,
                "fast speed factor c (interval c x 50 ms) of dp_fast and SAIL's c_fast")
      ->capture_default_str();
  c->add_flag("--realtime", o->realtime,
              "hardware-in-the-loop rehearsal: with --transport dds against 'sail server --clock "
              "realtime' (or a robot), inference runs on its own thread while the control loop "
              "keeps tracking; --delay-ms and --latency add on top of what it really takes");
  c->add_flag("--measured-delay", o->measured_delay,
              "add each inference's measured wall-clock time to the delay (rehearsal; results "
              "then depend on this machine)");
  c->add_option("--latency", o->latency_file,
                "latency file (experiments/latency/): its inference stream is the delay, added "
                "to --delay-ms; --delay-jitter overrides its jitter");
  c->add_option("--delay-jitter", o->delay_jitter,
                "delay drawn per inference on top of --delay-ms, latency syntax as 'sail server "
                "--state-latency' (e.g. uniform_s=0.02 or histogram=<file>; no drops)");
  c->add_option("--delay-ms", o->delay_ms, "modelled sensing-to-action delay (sim time)")
      ->capture_default_str();
  c->add_option("--delay-actions", o->delay_actions,
                "the delay as the paper simulates it: a chunk arrives once the robot has "
                "executed this many more actions (so it scales with c; instead of --delay-ms; "
                "default: the protocol's, 0 for fixed-delay)")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--protocol", o->protocol,
                "fixed-delay, paper (the SAIL paper's simulation protocol for Lift, Can, Square "
                "and Stack: a delay of 4 actions, every method executing meanwhile, the task's c, "
                "SAIL's gains, CFG weight and tracking-error bounds; see sail eval --help) or a "
                "protocol .yaml")
      ->capture_default_str();
  c->add_option("--guidance-weight", o->guidance.weight,
                "CFG weight w of a guided method (default: the protocol's, else 1)")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--teb-pos-m", o->guidance.teb_pos_m,
                "position tracking-error bound of error-adaptive guidance (default: the "
                "protocol's, else 0.02)")
      ->check(CLI::PositiveNumber);
  c->add_option("--teb-ori-rad", o->guidance.teb_ori_rad,
                "orientation tracking-error bound of error-adaptive guidance (default: the "
                "protocol's, else 0.05)")
      ->check(CLI::PositiveNumber);
  c->add_option("--action-steps", o->action_steps,
                "actions executed per chunk (default: the protocol's, 8)");
  c->add_option("--max-tool-speed", o->max_tool_speed_m_s,
                "m/s: stretch the intervals of any chunk whose tool targets would move faster "
                "(0: unbounded; default: the method's)")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--max-tool-angular-speed", o->max_tool_angular_speed_rad_s,
                "rad/s: the same for the tool's rotation (0: unbounded; default: the method's)")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--gain", o->gain,
                "override the method's controller: teleop (low gain), high, sim, a stiffness Kp "
                "or Kp:damping_ratio (e.g. 3000:0.5)");
  c->add_flag("--trace", o->trace,
              "print every predicted chunk (time, newest observation, first and last action)");
  AddEnumOption(c, "--transport", &o->transport,
                "process: step the world here; dds: drive a lockstep 'sail server' serving the "
                "world (start it with --object-rate-hz at the control rate, 500)");
  AddDdsOptions(c, &o->dds, "commander");
  c->callback([o] { RunRollout(*o); });
}

}  // namespace sail::cli
