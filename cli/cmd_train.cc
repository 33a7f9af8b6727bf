// `sail train`: a diffusion policy from a demonstration dataset, with a
// progress bar, resumable checkpoints and a loss curve.
#include <cstdio>
#include <memory>

#include "cli/commands.h"
#include "sail/common/check.h"
#include "sail/common/progress.h"
#include "sail/policy/probe.h"
#include "sail/policy/trainer.h"

namespace sail::cli {
namespace {

struct TrainOptions {
  std::string dataset, config, out;
  bool resume = false;
  std::string init;  // checkpoint to fine-tune
  int steps = 0;     // override train_steps
  int batch = 0;     // override batch_size
};

void RunTrain(const TrainOptions& o) {
  policy::PolicyConfig config =
      o.config.empty() ? policy::PolicyConfig{} : policy::LoadPolicyConfig(o.config);
  if (o.steps > 0) config.train_steps = o.steps;
  if (o.batch > 0) config.batch_size = o.batch;
  policy::CheckPolicyConfig(config);
  const policy::TrainingSet data = policy::TrainingSet::Load(o.dataset, config);
  const policy::PolicyLayout& l = data.layout();
  std::printf(
      "train: task %s, %zu demos (%zu training windows, %zu validation), obs %d, actions %d (%s), "
      "%zu camera(s), %lld parameters\n",
      l.task.c_str(), data.demos().size(), data.train_windows().size(), data.val_windows().size(),
      l.obs_dim, l.action_dim, l.action_source.c_str(), l.cameras.size(),
      policy::CountParameters(config, l));
  ProgressBar bar("train", config.train_steps, std::max(1, config.train_steps / 50));
  const policy::TrainResult r = policy::TrainPolicy(
      data, config, o.out, o.resume,
      [&, first = true](const policy::TrainProgress& p) mutable {
        // A resumed run reports its first step after the checkpoint's.
        if (first && p.step > 10) bar.Resume(p.step - 10);
        first = false;
        char status[128];
        if (p.val_loss >= 0)
          std::snprintf(status, sizeof status, "loss %.4f  val %.4f  lr %.2e", p.loss, p.val_loss,
                        p.learning_rate);
        else
          std::snprintf(status, sizeof status, "loss %.4f  lr %.2e", p.loss, p.learning_rate);
        bar.Update(p.step, status);
      },
      o.init);
  bar.Finish();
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
      "Train a diffusion policy (ConditionalUnet1D, DDPM, future-action conditioning for "
      "classifier-free guidance, critical-action head) on a dataset from 'sail collect'. Writes "
      "policy.json + model.pt (EMA weights), train_state.pt (for --resume), loss.csv, loss.png.");
  c->add_option("--dataset", o->dataset, "dataset .hdf5")->required();
  c->add_option("--config", o->config,
                "policy config YAML (default: the built-in defaults, "
                "policy/configs/ has examples)");
  c->add_option("--out", o->out, "checkpoint directory")->required();
  c->add_flag("--resume", o->resume, "continue from the checkpoint in --out");
  c->add_option("--init", o->init,
                "start from this checkpoint's weights (fine-tune: same layout and normalisers, "
                "new optimiser and schedule; ignored when --resume finds a checkpoint in --out)");
  c->add_option("--steps", o->steps, "override train_steps");
  c->add_option("--batch", o->batch, "override batch_size");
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

}  // namespace sail::cli