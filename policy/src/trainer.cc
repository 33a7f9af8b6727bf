#include "sail/policy/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <type_traits>

#include "checkpoint.h"
#include "network.h"
#include "sail/common/check.h"
#include "sail/policy/action_frame.h"
#include "sail/policy/learning_curve.h"
#include "sail/policy/policy.h"

namespace sail::policy {
namespace {

namespace fs = std::filesystem;

using detail::Batch;

// Windows of `data`, normalised with the checkpoint's normalisers (the
// dataset's own, or those of the checkpoint a fine-tune starts from).
Batch MakeBatch(const TrainingSet& data, const detail::CheckpointMeta& meta, const PolicyConfig& c,
                const std::vector<std::pair<int, int>>& windows, std::mt19937_64* rng,
                bool random_crop) {
  const int b = static_cast<int>(windows.size());
  const PolicyLayout& l = data.layout();
  Batch out;
  out.obs = torch::empty({b, c.obs_horizon, l.obs_dim});
  out.actions = torch::empty({b, c.pred_horizon, l.action_dim});
  out.critical = torch::empty({b, c.pred_horizon});
  out.pad = torch::empty({b, c.pred_horizon}, torch::kBool);
  bool* pp = out.pad.data_ptr<bool>();
  float* po = out.obs.data_ptr<float>();
  float* pa = out.actions.data_ptr<float>();
  float* pc = out.critical.data_ptr<float>();
  const ActionFrame action_frame(c, l);
  Eigen::MatrixXd obs, actions;
  Eigen::VectorXd critical;
  for (int i = 0; i < b; ++i) {
    data.Window(windows[static_cast<size_t>(i)].first, windows[static_cast<size_t>(i)].second, &obs,
                &actions, &critical);
    action_frame.ToPolicy(obs, &actions);  // before obs is normalised: offsets in metres
    if (l.obs_dim > 0) obs = meta.obs_normalizer.Normalize(obs);
    actions = meta.action_normalizer.Normalize(actions);
    for (int r = 0; r < obs.rows(); ++r)
      for (int k = 0; k < obs.cols(); ++k) *po++ = static_cast<float>(obs(r, k));
    for (int r = 0; r < actions.rows(); ++r)
      for (int k = 0; k < actions.cols(); ++k) *pa++ = static_cast<float>(actions(r, k));
    for (int r = 0; r < critical.size(); ++r) *pc++ = static_cast<float>(critical[r]);
    const auto [demo, t] = windows[static_cast<size_t>(i)];
    const int samples = data.demos()[static_cast<size_t>(demo)].samples();
    for (int k = 0; k < c.pred_horizon; ++k) *pp++ = t + k >= samples;
  }
  // Frames of each camera, then a crop (random in training, centred otherwise).
  for (size_t cam = 0; cam < l.cameras.size(); ++cam) {
    const int h = l.image_height_px, w = l.image_width_px;
    torch::Tensor u8 = torch::empty({b, c.obs_horizon, h, w, 3}, torch::kUInt8);
    uint8_t* p = u8.data_ptr<uint8_t>();
    const size_t frame = static_cast<size_t>(h * w * 3);
    std::vector<std::pair<int, int>> offsets;
    const int ch = static_cast<int>(c.crop_fraction * h),
              cw = static_cast<int>(c.crop_fraction * w);
    for (int i = 0; i < b; ++i) {
      const auto [demo, t] = windows[static_cast<size_t>(i)];
      const dataset::ImageStack& s = data.demos()[static_cast<size_t>(demo)].images[cam];
      for (int k = 0; k < c.obs_horizon; ++k) {
        const size_t f = static_cast<size_t>(data.FrameIndex(demo, t, k));
        std::copy(s.rgb.begin() + static_cast<long>(f * frame),
                  s.rgb.begin() + static_cast<long>((f + 1) * frame), p);
        p += frame;
      }
      if (random_crop)
        offsets.emplace_back(static_cast<int>((*rng)() % static_cast<uint64_t>(h - ch + 1)),
                             static_cast<int>((*rng)() % static_cast<uint64_t>(w - cw + 1)));
      else
        offsets.emplace_back((h - ch) / 2, (w - cw) / 2);
    }
    out.images.push_back(detail::CropImages(u8, ch, cw, offsets));
  }
  return out;
}

// Linear warm-up, then cosine decay to 0 at the last step.
double LearningRate(const PolicyConfig& c, int step) {
  if (step < c.warmup_steps) return c.learning_rate * (step + 1) / std::max(1, c.warmup_steps);
  const double progress =
      static_cast<double>(step - c.warmup_steps) / std::max(1, c.train_steps - c.warmup_steps);
  return c.learning_rate * 0.5 * (1.0 + std::cos(M_PI * std::min(1.0, progress)));
}

// EMA decay of Diffusion Policy's EMAModel: 1 - (1 + step)^-power, at most ema_max_decay.
double EmaDecay(const PolicyConfig& c, int step) {
  return std::clamp(1.0 - std::pow(1.0 + step, -c.ema_power), 0.0, c.ema_max_decay);
}

void UpdateEma(torch::nn::Module& ema, torch::nn::Module& model, double decay) {
  torch::NoGradGuard no_grad;
  auto ep = ema.parameters(), mp = model.parameters();
  for (size_t i = 0; i < ep.size(); ++i) ep[i].mul_(decay).add_(mp[i], 1.0 - decay);
}

void CopyWeights(torch::nn::Module& to, torch::nn::Module& from) {
  torch::NoGradGuard no_grad;
  auto tp = to.parameters(), fp = from.parameters();
  for (size_t i = 0; i < tp.size(); ++i) tp[i].copy_(fp[i]);
}

void SaveModule(torch::nn::Module& m, const std::string& path) {
  torch::serialize::OutputArchive a;
  m.save(a);
  const std::string tmp = path + ".tmp";
  a.save_to(tmp);
  fs::rename(tmp, path);
}

// Printable values for CheckSameModel's message.
template <typename T>
std::string Text(const T& v) {
  std::ostringstream out;
  if constexpr (std::is_enum_v<T>)
    out << EnumName(v);
  else
    out << v;
  return out.str();
}
template <typename T>
std::string Text(const std::vector<T>& v) {
  std::ostringstream out;
  out << "[";
  for (size_t i = 0; i < v.size(); ++i) out << (i ? ", " : "") << v[i];
  out << "]";
  return out.str();
}

// Throws unless the checkpoint `theirs` holds a model that `config` and
// `layout` build and feed the same way: the same observations and actions,
// horizons and architecture. The one check before weights are carried over,
// by a resume and by a warm start alike; `doing` begins the message
// ("cannot resume '<dir>'").
void CheckSameModel(const detail::CheckpointMeta& theirs, const PolicyConfig& config,
                    const PolicyLayout& layout, const std::string& doing) {
  const PolicyConfig& tc = theirs.config;
  const PolicyLayout& tl = theirs.layout;
  const auto same = [&](const char* field, const auto& there, const auto& here) {
    SAIL_THROW_UNLESS(there == here, doing << ": it has another architecture or layout: " << field
                                           << " is " << Text(there) << " there and " << Text(here)
                                           << " here");
  };
  same("obs_keys", tl.obs_keys, layout.obs_keys);
  same("obs_key_dims", tl.obs_key_dims, layout.obs_key_dims);
  same("obs_dim", tl.obs_dim, layout.obs_dim);
  same("action_dim", tl.action_dim, layout.action_dim);
  same("action_source", tl.action_source, layout.action_source);
  same("cameras", tl.cameras, layout.cameras);
  same("backbone", tc.backbone, config.backbone);
  same("action_positions", tc.action_positions, config.action_positions);
  same("obs_horizon", tc.obs_horizon, config.obs_horizon);
  same("pred_horizon", tc.pred_horizon, config.pred_horizon);
  same("cond_horizon", tc.cond_horizon, config.cond_horizon);
  same("condition_input", tc.condition_input, config.condition_input);
  same("down_dims", tc.down_dims, config.down_dims);
  same("kernel_size", tc.kernel_size, config.kernel_size);
  same("group_norm_groups", tc.group_norm_groups, config.group_norm_groups);
  same("step_embed_dim", tc.step_embed_dim, config.step_embed_dim);
  same("image_feature_dim", tc.image_feature_dim, config.image_feature_dim);
  same("critical_head", tc.critical_head, config.critical_head);
  if (config.backbone == Backbone::kAct) {
    same("act.hidden_dim", tc.act.hidden_dim, config.act.hidden_dim);
    same("act.heads", tc.act.heads, config.act.heads);
    same("act.encoder_layers", tc.act.encoder_layers, config.act.encoder_layers);
    same("act.decoder_layers", tc.act.decoder_layers, config.act.decoder_layers);
    same("act.feedforward_dim", tc.act.feedforward_dim, config.act.feedforward_dim);
    same("act.latent_dim", tc.act.latent_dim, config.act.latent_dim);
  }
}

// Throws unless the data, scaled by `ours` to [-1, 1], lies within
// [-kReach, kReach] under the checkpoint's normaliser `theirs`: a
// fine-tune keeps the checkpoint's normalisers (its weights expect inputs
// scaled that way), so its data must be like the checkpoint's own.
void CheckNormalizerCovers(const LimitsNormalizer& theirs, const LimitsNormalizer& ours,
                           const char* what, const std::string& init_dir) {
  constexpr double kReach = 1.5;
  SAIL_THROW_UNLESS(theirs.dims() == ours.dims(),
                    "cannot start from '" << init_dir << "': " << what << " has " << theirs.dims()
                                          << " dims there, " << ours.dims() << " here");
  if (ours.dims() == 0) return;
  Eigen::MatrixXd limits(2, ours.dims());
  limits.row(0).setConstant(-1.0);
  limits.row(1).setConstant(1.0);
  const Eigen::MatrixXd reach = theirs.Normalize(ours.Unnormalize(limits)).cwiseAbs();
  Eigen::Index row = 0, dim = 0;
  const double worst = reach.maxCoeff(&row, &dim);
  SAIL_THROW_UNLESS(worst <= kReach, "cannot start from '"
                                         << init_dir << "': this dataset's " << what << " dim "
                                         << dim << " reaches " << worst
                                         << " under that checkpoint's normaliser (at most "
                                         << kReach << "): fine-tune on data like its own");
}

bool Every(int period, int step) { return period > 0 && step % period == 0; }

// One training run and its phases: start (fresh, warm or resumed), a
// gradient step, validation, a checkpoint, rollouts of the checkpoint.
class TrainingRun {
 public:
  TrainingRun(const TrainingSet& data, const PolicyConfig& c, const std::string& dir,
              const TrainEvaluation& evaluation)
      : data_(data),
        c_(c),
        dir_(dir),
        evaluation_(evaluation),
        model_(detail::BuildNetwork(c, data.layout())),
        ema_(detail::BuildNetwork(c, data.layout())),
        optimizer_(model_->module().parameters(), torch::optim::AdamWOptions(c.learning_rate)
                                                      .betas({c.adam_betas[0], c.adam_betas[1]})
                                                      .weight_decay(c.weight_decay)) {
    meta_.config = c;
    meta_.layout = data.layout();
    meta_.obs_normalizer = data.obs_normalizer();
    meta_.action_normalizer = data.action_normalizer();
    for (const auto& p : model_->module().parameters()) meta_.parameters += p.numel();
    // A fixed validation batch spread over the held-out windows.
    const auto& held_out = data.val_windows();
    const size_t most = static_cast<size_t>(c.val_windows);
    for (size_t i = 0; i < held_out.size() && val_windows_.size() < most;
         i += std::max<size_t>(1, held_out.size() / most))
      val_windows_.push_back(held_out[i]);
  }

  std::string StatePath() const { return (fs::path(dir_) / "train_state.pt").string(); }
  int start_step() const { return start_; }

  // A fresh run: random weights, or those of the checkpoint in `init_dir`
  // (a warm start, which also takes over its normalisers).
  void Start(const std::string& init_dir) {
    if (!init_dir.empty()) WarmStart(init_dir);
    CopyWeights(ema_->module(), model_->module());
    Seed();
  }

  // Continues from dir's train_state.pt (model and optimiser), model.pt
  // (the EMA) and loss.csv.
  void Resume() {
    const detail::CheckpointMeta old = detail::ReadMeta(dir_);
    const std::string where = "cannot resume '" + dir_ + "'";
    CheckSameModel(old, c_, data_.layout(), where);
    // Its weights expect its normalisers (a fine-tune's are its init's).
    meta_.obs_normalizer = old.obs_normalizer;
    meta_.action_normalizer = old.action_normalizer;
    // The model and its EMA through their checked load (each parameter of
    // this configuration's shape); the optimizer's state follows the model's.
    torch::serialize::InputArchive state, ma, oa;
    try {
      state.load_from(StatePath());
      state.read("model", ma);
      state.read("optimizer", oa);
    } catch (const c10::Error& e) {
      SAIL_THROW(where << ": " << e.what_without_backtrace());
    }
    detail::LoadParameters(ma, old.config, old.layout, model_->module(),
                           where + " (train_state.pt)");
    detail::LoadParameters((fs::path(dir_) / "model.pt").string(), old.config, old.layout,
                           ema_->module(), where + " (model.pt)");
    try {
      optimizer_.load(oa);
    } catch (const c10::Error& e) {
      SAIL_THROW(where << ": optimizer state: " << e.what_without_backtrace());
    }
    start_ = old.step;
    // The curve so far (a checkpoint without one resumes with an empty curve).
    const fs::path csv = fs::path(dir_) / "loss.csv";
    if (fs::exists(csv))
      for (const CurvePoint& p : ReadLearningCurve(csv.string()))
        if (p.step <= start_) curve_.push_back(p);
    if (!curve_.empty()) last_val_ = curve_.back().val_loss;
    // The best and latest rollouts so far.
    for (const CurvePoint& p : curve_)
      if (p.success >= 0) {
        last_success_ = p.success;
        if (p.success >= result_.best_success)
          result_.best_success = p.success, result_.best_step = p.step;
      }
    torch::manual_seed(c_.seed + static_cast<uint64_t>(start_));
    Seed();
  }

  // One gradient step on a random batch, and the EMA update.
  void Step(int step) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto& windows = data_.train_windows();
    picks_.resize(static_cast<size_t>(c_.batch_size));
    for (auto& p : picks_) p = windows[rng_() % windows.size()];
    const Batch batch = MakeBatch(data_, meta_, c_, picks_, &rng_, true);
    lr_ = LearningRate(c_, step);
    for (auto& g : optimizer_.param_groups())
      static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr_);
    const detail::NetworkLoss l = model_->Loss(batch);
    optimizer_.zero_grad();
    l.total.backward();
    optimizer_.step();
    UpdateEma(ema_->module(), model_->module(), EmaDecay(c_, step));
    step_time_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    running_loss_ += l.reported.item<double>();
    ++running_n_;
  }

  // The diffusion loss of the EMA weights on the fixed validation batch
  // (fixed crops and noise); < 0 without held-out demos.
  void Validate() {
    last_val_ = -1.0;
    if (val_windows_.empty()) return;
    torch::NoGradGuard no_grad;
    std::mt19937_64 crops(kValidationCropSeed);
    const Batch vb = MakeBatch(data_, meta_, c_, val_windows_, &crops, false);
    torch::manual_seed(kValidationNoiseSeed);
    ema_->module().eval();
    last_val_ = ema_->Loss(vb).reported.item<double>();
    ema_->module().train();
    torch::manual_seed(c_.seed + static_cast<uint64_t>(rng_()));
  }

  // A row of the learning curve for the steps since the last one.
  void Log(int step, bool validated, const std::function<void(const TrainProgress&)>& progress) {
    const double loss = running_loss_ / running_n_;
    curve_.push_back({step, loss, validated ? last_val_ : -1.0, lr_});
    if (progress) progress({step, c_.train_steps, loss, last_val_, lr_, last_success_});
    result_.final_loss = loss;
    running_loss_ = 0.0;
    running_n_ = 0;
  }

  // policy.json, model.pt (EMA), train_state.pt, loss.csv and loss.png.
  void Save(int step) {
    meta_.step = step;
    meta_.val_loss = last_val_;
    SaveModule(ema_->module(), (fs::path(dir_) / "model.pt").string());
    torch::serialize::OutputArchive a, ma, oa;
    model_->module().save(ma);
    optimizer_.save(oa);
    a.write("model", ma);
    a.write("optimizer", oa);
    a.save_to(StatePath() + ".tmp");
    fs::rename(StatePath() + ".tmp", StatePath());
    detail::WriteMeta(dir_, meta_);
    WriteCurve();
  }

  // Rolls the checkpoint just saved out, records the rate on the curve and
  // keeps the best checkpoint in <dir>/best/.
  void Evaluate(int step) {
    const double rate = evaluation_.success(dir_, step);
    SAIL_THROW_UNLESS(rate >= 0 && rate <= 1, "training rollouts gave a success rate of " << rate);
    // Inference switches oneDNN off; training wants it (and its threads).
    ConfigureTorchThreads(c_.threads);
    at::globalContext().setUserEnabledMkldnn(true);
    last_success_ = rate;
    if (curve_.empty() || curve_.back().step != step)
      curve_.push_back({step, curve_.empty() ? 0.0 : curve_.back().loss, last_val_, 0.0});
    curve_.back().success = rate;
    if (rate >= result_.best_success) {
      result_.best_success = rate;
      result_.best_step = step;
      const fs::path best = fs::path(dir_) / "best";
      fs::create_directories(best);
      for (const char* f : {"policy.json", "model.pt"})
        fs::copy_file(fs::path(dir_) / f, best / f, fs::copy_options::overwrite_existing);
      std::ofstream(best / "best.json")
          << "{\"step\": " << step << ", \"success\": " << rate << "}\n";
    }
    WriteCurve();
  }

  // The run ends after `done` steps instead of config.train_steps.
  void StoppedAt(int done) {
    end_ = done;
    result_.stopped = true;
  }

  TrainResult Result() const {
    TrainResult r = result_;
    const int end = end_ >= 0 ? end_ : c_.train_steps;
    r.parameters = meta_.parameters;
    r.checkpoint_dir = dir_;
    r.steps = end;
    r.final_val_loss = last_val_;
    r.mean_step_s = end > start_ ? step_time_s_ / (end - start_) : 0.0;
    return r;
  }

 private:
  // Seeds of the validation batch: the same crops and noise at every step.
  static constexpr uint64_t kValidationCropSeed = 1, kValidationNoiseSeed = 12345;
  // The window sampler's seed, from the config's seed and the first step.
  static constexpr uint64_t kSamplerSeedFactor = 7919;

  void Seed() { rng_.seed(c_.seed * kSamplerSeedFactor + static_cast<uint64_t>(start_)); }

  // Loads the EMA weights of the checkpoint in `init_dir` into the model and
  // takes over its normalisers.
  void WarmStart(const std::string& init_dir) {
    const detail::CheckpointMeta init = detail::ReadMeta(init_dir);
    detail::CheckWeightsDigest(init_dir, init);
    CheckSameModel(init, c_, data_.layout(), "cannot start from '" + init_dir + "'");
    CheckNormalizerCovers(init.obs_normalizer, meta_.obs_normalizer, "observation", init_dir);
    CheckNormalizerCovers(init.action_normalizer, meta_.action_normalizer, "action", init_dir);
    meta_.obs_normalizer = init.obs_normalizer;
    meta_.action_normalizer = init.action_normalizer;
    detail::LoadParameters((fs::path(init_dir) / "model.pt").string(), init.config, init.layout,
                           model_->module(), "cannot start from '" + init_dir + "'",
                           init.weights == "float16" ? torch::kHalf : torch::kFloat);
  }

  void WriteCurve() const {
    WriteLearningCurve(curve_, (fs::path(dir_) / "loss.csv").string());
    PlotLearningCurve(curve_, (fs::path(dir_) / "loss.png").string());
  }

  const TrainingSet& data_;
  const PolicyConfig& c_;
  const std::string dir_;
  const TrainEvaluation& evaluation_;
  std::unique_ptr<detail::Network> model_, ema_;
  torch::optim::AdamW optimizer_;
  detail::CheckpointMeta meta_;
  std::vector<std::pair<int, int>> val_windows_;
  std::vector<std::pair<int, int>> picks_;  // the training batch's windows, kept allocated
  std::mt19937_64 rng_;
  std::vector<CurvePoint> curve_;
  TrainResult result_;
  int start_ = 0;
  int end_ = -1;  // the step a stop ended the run at (-1: config.train_steps)
  double lr_ = 0.0, last_val_ = -1.0, last_success_ = -1.0;
  double running_loss_ = 0.0, step_time_s_ = 0.0;
  int running_n_ = 0;
};

}  // namespace

long long CountParameters(const PolicyConfig& config, const PolicyLayout& layout) {
  const std::unique_ptr<detail::Network> m = detail::BuildNetwork(config, layout);
  long long n = 0;
  for (const auto& p : m->module().parameters()) n += p.numel();
  return n;
}

TrainResult TrainPolicy(const TrainingSet& data, const PolicyConfig& c, const std::string& dir,
                        bool resume, const std::function<void(const TrainProgress&)>& progress,
                        const std::string& init_dir, const TrainEvaluation& evaluation,
                        const std::atomic<bool>* stop) {
  SAIL_THROW_UNLESS(
      evaluation.every_steps >= 0 && (evaluation.every_steps == 0 || evaluation.success),
      "training rollouts: every_steps must be >= 0, with a success function");
  CheckPolicyConfig(c);
  SAIL_THROW_UNLESS(!data.train_windows().empty(), "training set has no training windows");
  ConfigureTorchThreads(c.threads);
  at::globalContext().setUserEnabledMkldnn(true);
  fs::create_directories(dir);
  torch::manual_seed(c.seed);

  TrainingRun run(data, c, dir, evaluation);
  if (resume && fs::exists(run.StatePath()))
    run.Resume();
  else
    run.Start(init_dir);
  for (int step = run.start_step(); step < c.train_steps; ++step) {
    run.Step(step);
    const int done = step + 1;
    const bool last = done == c.train_steps;
    const bool validate = Every(c.val_every, done) || last;
    const bool rollouts =
        evaluation.every_steps > 0 && (Every(evaluation.every_steps, done) || last);
    if (validate) run.Validate();
    if (Every(c.log_every, done) || last) run.Log(done, validate, progress);
    const bool saved = Every(c.checkpoint_every, done) || last || rollouts;
    if (saved) run.Save(done);
    if (rollouts) run.Evaluate(done);
    // Asked to stop: the state of this step is what a resume starts from.
    if (stop && stop->load() && !last) {
      if (!saved) run.Save(done);
      run.StoppedAt(done);
      break;
    }
  }
  if (run.start_step() >= c.train_steps) run.Save(run.start_step());
  return run.Result();
}

}  // namespace sail::policy
