// `sail train`: a diffusion policy from a demonstration dataset, with a
// progress bar, resumable checkpoints and a learning curve (losses, and the
// success of rollouts of the checkpoint every --rollout-every steps).
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "cli/commands.h"
#include "sail/client/method.h"
#include "sail/client/policy_runtime.h"
#include "sail/common/check.h"
#include "sail/common/progress.h"
#include "sail/policy/probe.h"
#include "sail/policy/trainer.h"
#include "sail/rollout/local_episode.h"

namespace sail::cli {
namespace {

// SIGTERM (a preempted or cancelled Slurm job) and SIGINT end a training
// after its current step with the state saved.
std::atomic<bool> g_stop_training{false};
std::atomic<int> g_stop_signal{0};
void StopTraining(int sig) {
  g_stop_signal = sig;
  g_stop_training = true;
  std::signal(sig, SIG_DFL);  // a second one ends it at once
}

struct TrainOptions {
  std::string dataset, config, out;
  bool resume = false;
  std::string init;  // checkpoint to fine-tune
  int steps = 0;     // override train_steps
  int batch = 0;     // override batch_size
  // Rollouts for the learning curve (0: none).
  int rollout_every = 0, rollout_episodes = 20;
  uint64_t rollout_seed = 500;
  std::string rollout_method;  // empty: by the policy's action source
  double rollout_speed = 1.0, rollout_delay_ms = 0.0;
};

// The method a policy's rollouts use by default: Diffusion Policy (or the
// baseline its labels belong to) at demo speed; SAIL for reached poses; ACT
// and SAIL on ACT for the ACT backbone.
std::string DefaultRolloutMethod(policy::Backbone backbone, policy::ActionSource action_source) {
  if (backbone == policy::Backbone::kAct)
    return action_source == policy::ActionSource::kReached ? "sail_act" : "act";
  switch (action_source) {
    case policy::ActionSource::kReached:
      return "sail";
    case policy::ActionSource::kAwe:
      return "awe";
    case policy::ActionSource::kAggregated:
      return "aggregated_actions";
    case policy::ActionSource::kCommanded:
      return "dp";
  }
  return "dp";
}

// Success rate of `episodes` in-process rollouts of the checkpoint in
// `dir` on its task, seeds first_seed... (kept apart from the demos' seeds
// and from the evaluation's, 1000 on).
double RolloutSuccess(const std::string& dir, const TrainOptions& o, const std::string& method) {
  const std::unique_ptr<policy::Policy> pi = policy::LoadPolicy(dir);
  rollout::LocalEpisode ep(worlds::LoadWorldSpec(pi->layout().task), controller::TeleopGains());
  client::PolicyRolloutOptions opts;
  opts.method = client::MethodByName(method, o.rollout_speed);
  opts.inference_delay_s = o.rollout_delay_ms / 1000.0;
  int ok = 0;
  for (int k = 0; k < o.rollout_episodes; ++k)
    ok += client::RunPolicyEpisode(&ep, pi.get(), o.rollout_seed + static_cast<uint64_t>(k), opts)
              .success;
  return static_cast<double>(ok) / o.rollout_episodes;
}

void RunTrain(const TrainOptions& o) {
  policy::PolicyConfig config =
      o.config.empty() ? policy::PolicyConfig{} : policy::LoadPolicyConfig(o.config);
  if (o.steps > 0) config.train_steps = o.steps;
  if (o.batch > 0) config.batch_size = o.batch;
  policy::CheckPolicyConfig(config);
  const policy::TrainingSet data = policy::TrainingSet::Load(o.dataset, config);
  const policy::PolicyLayout& l = data.layout();
  std::printf(
      "train: %s policy, task %s, %zu demos (%zu training windows, %zu validation), obs %d, "
      "actions %d (%s), %zu camera(s), %lld parameters\n",
      EnumName(config.backbone), l.task.c_str(), data.demos().size(), data.train_windows().size(),
      data.val_windows().size(), l.obs_dim, l.action_dim, EnumName(l.action_source),
      l.cameras.size(), policy::CountParameters(config, l));
  policy::TrainEvaluation evaluation;
  std::string method;
  if (o.rollout_every > 0) {
    SAIL_THROW_UNLESS(l.cameras.empty(),
                      "--rollout-every: rollouts in training are for low-dimensional policies");
    SAIL_THROW_UNLESS(o.rollout_episodes >= 1, "--rollout-episodes must be >= 1");
    method = o.rollout_method.empty() ? DefaultRolloutMethod(config.backbone, l.action_source)
                                      : o.rollout_method;
    const client::MethodSpec m = client::MethodByName(method, o.rollout_speed);
    SAIL_THROW_UNLESS(m.action_source == l.action_source && m.backbone == config.backbone,
                      "--rollout-method " << method << " runs " << EnumName(m.backbone) << " on "
                                          << EnumName(m.action_source) << " poses, not this "
                                          << EnumName(config.backbone) << " policy on "
                                          << EnumName(l.action_source) << " poses");
    evaluation.every_steps = o.rollout_every;
    evaluation.success = [&](const std::string& dir, int) {
      return RolloutSuccess(dir, o, method);
    };
    std::printf("train: every %d steps, %d rollouts (%s, c %.2f, delay %.0f ms, seeds %llu..)\n",
                o.rollout_every, o.rollout_episodes, method.c_str(), o.rollout_speed,
                o.rollout_delay_ms, static_cast<unsigned long long>(o.rollout_seed));
  }
  std::signal(SIGTERM, StopTraining);
  std::signal(SIGINT, StopTraining);
  ProgressBar bar("train", config.train_steps, std::max(1, config.train_steps / 50));
  const policy::TrainResult r = policy::TrainPolicy(
      data, config, o.out, o.resume,
      [&, first = true](const policy::TrainProgress& p) mutable {
        // A resumed run reports its first step after the checkpoint's.
        if (first && p.step > config.log_every) bar.Resume(p.step - config.log_every);
        first = false;
        char status[160];
        int at = 0;
        if (p.val_loss >= 0)
          at = std::snprintf(status, sizeof status, "loss %.4f  val %.4f  lr %.2e", p.loss,
                             p.val_loss, p.learning_rate);
        else
          at = std::snprintf(status, sizeof status, "loss %.4f  lr %.2e", p.loss, p.learning_rate);
        if (p.success >= 0 && at > 0 && at < static_cast<int>(sizeof status))
          std::snprintf(status + at, sizeof status - static_cast<size_t>(at), "  success %.2f",
                        p.success);
        bar.Update(p.step, status);
      },
      o.init, evaluation, &g_stop_training);
  bar.Finish();
  if (r.stopped) {
    std::printf(
        "train: stopped by signal %d after step %d, state saved in %s (--resume continues)\n",
        g_stop_signal.load(), r.steps, r.checkpoint_dir.c_str());
    std::fflush(stdout);
    std::exit(128 + g_stop_signal.load());
  }
  if (r.best_success >= 0)
    std::printf("train: best rollouts %.2f at step %d -> %s/best\n", r.best_success, r.best_step,
                r.checkpoint_dir.c_str());
  std::printf(
      "train: %d steps, final loss %.4f, validation %.4f, %.1f ms/step -> %s (loss.csv, "
      "loss.png)\n",
      r.steps, r.final_loss, r.final_val_loss, 1000 * r.mean_step_s, r.checkpoint_dir.c_str());
}

}  // namespace

void RegisterTrainCommand(CLI::App& app) {
  auto o = std::make_shared<TrainOptions>();
  CLI::App* c = app.add_subcommand(
      "train",
      "Train a policy on a dataset from 'sail collect': a diffusion policy (ConditionalUnet1D, "
      "DDPM, future-action conditioning for classifier-free guidance) or, with 'backbone: act' "
      "in the config, ACT (CVAE transformer, L1 + KL), either with a critical-action head. "
      "Writes "
      "policy.json + model.pt (EMA weights), train_state.pt (for --resume), loss.csv and "
      "loss.png (the learning curve: losses, and with --rollout-every the success of rollouts "
      "of the checkpoint, the best one kept in best/).");
  c->add_option("--dataset", o->dataset, "dataset .hdf5")->required();
  c->add_option("--config", o->config,
                "policy config YAML (default: the built-in defaults, "
                "policy/configs/ has examples, act_*.yaml for ACT)");
  c->add_option("--out", o->out, "checkpoint directory")->required();
  c->add_flag("--resume", o->resume, "continue from the checkpoint in --out");
  c->add_option("--init", o->init,
                "start from this checkpoint's weights (fine-tune: same layout and normalisers, "
                "new optimiser and schedule; ignored when --resume finds a checkpoint in --out)");
  c->add_option("--steps", o->steps, "override train_steps");
  c->add_option("--batch", o->batch, "override batch_size");
  c->add_option("--rollout-every", o->rollout_every,
                "every this many steps, roll the checkpoint out on its task in process and plot "
                "the success rate under the losses in loss.png (a success column in loss.csv); "
                "the best checkpoint so far is kept in <out>/best/ (0: no rollouts)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  c->add_option("--rollout-episodes", o->rollout_episodes, "rollouts each time")
      ->capture_default_str();
  c->add_option("--rollout-seed", o->rollout_seed,
                "first scenario seed of the rollouts (apart from the demos' 0.. and the "
                "evaluation's 1000..)")
      ->capture_default_str();
  c->add_option("--rollout-method", o->rollout_method,
                "method of the rollouts (default: dp for commanded poses, sail for reached, awe "
                "and aggregated_actions for theirs)");
  c->add_option("--rollout-speed", o->rollout_speed, "their speed factor c")->capture_default_str();
  c->add_option("--rollout-delay-ms", o->rollout_delay_ms, "their modelled delay")
      ->capture_default_str();
  c->callback([o] { RunTrain(*o); });
}

namespace {

struct ProbeOptions {
  std::string policy, dataset;
  policy::ProbeConfig config;
};

void RunProbe(const ProbeOptions& o) {
  const std::unique_ptr<policy::Policy> pi = policy::LoadPolicy(o.policy);
  const policy::TrainingSet set = policy::TrainingSet::Load(o.dataset, pi->config());
  const policy::ProbeResult r = policy::ProbePolicy(*pi, set, o.config);
  const int hc = pi->config().cond_horizon;
  std::printf("%s on %d %s windows of %s (first arm, tool position error against the demos):\n",
              o.policy.c_str(), r.windows, o.config.use_training_demos ? "training" : "validation",
              o.dataset.c_str());
  std::printf("  unguided, per action (mm):");
  for (Eigen::Index j = 0; j < r.unguided_error_m.size(); ++j)
    std::printf(" %.1f", 1e3 * r.unguided_error_m[j]);
  std::printf("\n  first %d actions: unguided %.1f mm, guided by the demo's own (w %.2f) %.1f mm\n",
              hc, 1e3 * r.unguided_head_error_m, o.config.guidance, 1e3 * r.guided_head_error_m);
  std::printf("  actions %d..%d: unguided %.1f mm, guided %.1f mm\n", hc,
              static_cast<int>(r.unguided_error_m.size()) - 1, 1e3 * r.unguided_tail_error_m,
              1e3 * r.guided_tail_error_m);
  std::printf(
      "  sensitivity (the last action moves, mm, when one key shifts by %.0f %% of its "
      "range):\n   ",
      100 * policy::kSensitivityShift / 2);
  const auto& keys = set.layout().obs_keys;
  for (size_t k = 0; k < keys.size(); ++k)
    std::printf(" %s %.1f", keys[k].c_str(), 1e3 * r.key_sensitivity_m[k]);
  std::printf("\n");
}

}  // namespace

void RegisterProbeCommand(CLI::App& app) {
  auto o = std::make_shared<ProbeOptions>();
  CLI::App* c = app.add_subcommand(
      "probe",
      "Check a trained policy offline against demo windows: the position error of its unguided "
      "chunks per action, and how closely guided chunks follow a condition taken from the demo "
      "itself (if they do not, SAIL's consistency guidance cannot work at run time).");
  c->add_option("--policy", o->policy, "checkpoint directory from 'sail train'")->required();
  c->add_option("--dataset", o->dataset,
                "dataset .hdf5 of the policy's task (with obs/critical if it was trained on "
                "dataset labels)")
      ->required();
  c->add_option("--windows", o->config.windows, "windows to probe")->capture_default_str();
  c->add_flag("--training-demos", o->config.use_training_demos,
              "probe the training demos' windows (default: the held-out validation demos)");
  c->add_option("--max-start", o->config.max_start_sample,
                "only windows starting before this sample of their demo, to look at one phase "
                "(demos are 20 Hz: 30 is the first 1.5 s; 0: all)")
      ->capture_default_str();
  c->add_option("--guidance", o->config.guidance, "guidance weight w")->capture_default_str();
  c->add_option("--seed", o->config.seed, "sampling seed")->capture_default_str();
  c->callback([o] { RunProbe(*o); });
}

void RegisterPackCommand(CLI::App& app) {
  auto from = std::make_shared<std::string>(), to = std::make_shared<std::string>();
  CLI::App* c = app.add_subcommand(
      "pack",
      "Copy the inference part of a checkpoint (policy.json, model.pt) with the weights in half "
      "precision: half the size, for shipping (policy/checkpoints/). sail loads them back into "
      "single precision; no training state is copied, so a packed checkpoint cannot be resumed.");
  c->add_option("--policy", *from, "checkpoint directory from 'sail train'")->required();
  c->add_option("--out", *to, "directory to write (created)")->required();
  c->callback([from, to] {
    policy::PackPolicy(*from, *to);
    const auto size = [](const std::string& dir) {
      return static_cast<double>(
          std::filesystem::file_size(std::filesystem::path(dir) / "model.pt"));
    };
    std::printf("pack: %s -> %s (model.pt %.1f MB -> %.1f MB)\n", from->c_str(), to->c_str(),
                size(*from) / 1e6, size(*to) / 1e6);
  });
}

}  // namespace sail::cli
