#include "sail/policy/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "checkpoint.h"
#include "model.h"
#include "sail/common/check.h"
#include "sail/plot/line_plot.h"
#include "sail/policy/action_frame.h"
#include "sail/policy/policy.h"

namespace sail::policy {
namespace {

namespace fs = std::filesystem;

// One batch of windows as tensors (normalised).
struct Batch {
  torch::Tensor obs, actions, critical;  // (B, T_o, D), (B, H_p, A), (B, H_p)
  std::vector<torch::Tensor> images;     // per camera (B, T_o, 3, h, w)
};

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

// The training objective on one batch: noise prediction with the future-
// action condition given with probability p_cond, plus the critical head.
struct Losses {
  torch::Tensor diffusion, critical;
};
Losses Loss(detail::DiffusionModel& model, const detail::Diffusion& diffusion, const Batch& batch,
            const PolicyConfig& c) {
  const int64_t b = batch.actions.size(0);
  const torch::Tensor features = model->Features(batch.obs, batch.images);
  const torch::Tensor flag = torch::bernoulli(torch::full({b, 1}, c.p_cond));
  const torch::Tensor cond =
      batch.actions.slice(1, 0, c.cond_horizon).reshape({b, -1}) * flag;  // zeros: the null token
  const torch::Tensor global = model->GlobalCondition(features, cond, flag);
  const torch::Tensor noise = torch::randn_like(batch.actions);
  const torch::Tensor t = torch::randint(0, c.train_diffusion_steps, {b}, torch::kInt64);
  const torch::Tensor eps = model->unet->forward(diffusion.AddNoise(batch.actions, noise, t), t,
                                                 global, model->LocalCondition(cond, flag));
  Losses out;
  out.diffusion = torch::mse_loss(eps, noise);
  out.critical = c.critical_head ? torch::binary_cross_entropy_with_logits(
                                       model->critical->forward(features), batch.critical)
                                 : torch::zeros({});
  return out;
}

// Linear warm-up, then cosine decay to 0 at the last step.
double LearningRate(const PolicyConfig& c, int step) {
  if (step < c.warmup_steps) return c.learning_rate * (step + 1) / std::max(1, c.warmup_steps);
  const double progress =
      static_cast<double>(step - c.warmup_steps) / std::max(1, c.train_steps - c.warmup_steps);
  return c.learning_rate * 0.5 * (1.0 + std::cos(M_PI * std::min(1.0, progress)));
}

// EMA decay of Diffusion Policy's EMAModel: 1 - (1 + step)^-power, at most 0.9999.
double EmaDecay(const PolicyConfig& c, int step) {
  return std::clamp(1.0 - std::pow(1.0 + step, -c.ema_power), 0.0, 0.9999);
}

void UpdateEma(detail::DiffusionModel& ema, detail::DiffusionModel& model, double decay) {
  torch::NoGradGuard no_grad;
  auto ep = ema->parameters(), mp = model->parameters();
  for (size_t i = 0; i < ep.size(); ++i) ep[i].mul_(decay).add_(mp[i], 1.0 - decay);
}

void CopyWeights(detail::DiffusionModel& to, detail::DiffusionModel& from) {
  torch::NoGradGuard no_grad;
  auto tp = to->parameters(), fp = from->parameters();
  for (size_t i = 0; i < tp.size(); ++i) tp[i].copy_(fp[i]);
}

void SaveModule(torch::nn::Module& m, const std::string& path) {
  torch::serialize::OutputArchive a;
  m.save(a);
  const std::string tmp = path + ".tmp";
  a.save_to(tmp);
  fs::rename(tmp, path);
}

struct CurvePoint {
  int step = 0;
  double loss = 0.0, val_loss = -1.0, lr = 0.0;
  double success = -1.0;  // rollout success rate (< 0: not evaluated at this step)
};

// loss.csv (step, loss, val_loss, learning_rate, success; empty where not
// measured) and loss.png: the losses, and below them the success rate when
// rollouts were run.
void WriteCurve(const std::vector<CurvePoint>& curve, const std::string& dir) {
  std::ofstream csv(fs::path(dir) / "loss.csv");
  csv << "step,loss,val_loss,learning_rate,success\n";
  plot::LinePlot p;
  p.title = "training loss";
  p.x_label = "step";
  p.y_label = "loss (log)";
  p.log_y = true;
  plot::Series train{"train", {}, {}, plot::SeriesColor(0)},
      val{"validation", {}, {}, plot::SeriesColor(1), true};
  plot::LinePlot s;
  s.title = "success of rollouts of the checkpoint";
  s.x_label = "step";
  s.y_label = "success rate";
  s.y_min = 0.0, s.y_max = 1.0;
  plot::Series success{"rollouts", {}, {}, plot::SeriesColor(2), true};
  for (const auto& c : curve) {
    csv << c.step << "," << c.loss << "," << (c.val_loss >= 0 ? std::to_string(c.val_loss) : "")
        << "," << c.lr << "," << (c.success >= 0 ? std::to_string(c.success) : "") << "\n";
    train.x.push_back(c.step), train.y.push_back(c.loss);
    if (c.val_loss >= 0) val.x.push_back(c.step), val.y.push_back(c.val_loss);
    if (c.success >= 0) success.x.push_back(c.step), success.y.push_back(c.success);
  }
  p.series = {train};
  if (!val.x.empty()) p.series.push_back(val);
  if (train.x.empty()) return;
  const std::string png = (fs::path(dir) / "loss.png").string();
  if (success.x.empty()) {
    plot::SavePlot(p, png);
    return;
  }
  // The same step axis in both panels.
  train.x.front() = std::min(train.x.front(), success.x.front());
  s.series = {success};
  plot::SaveStackedPlots({p, s}, png);
}

// The rows of a loss.csv written by WriteCurve (also of the older files
// without the success column): each field by position, empty is -1.
std::vector<CurvePoint> ReadCurve(const std::string& path) {
  std::vector<CurvePoint> out;
  std::ifstream csv(path);
  std::string line;
  std::getline(csv, line);  // header
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream row(line);
    std::string field;
    while (std::getline(row, field, ',')) f.push_back(field);
    if (f.size() < 4) continue;
    auto number = [&](size_t i) { return i < f.size() && !f[i].empty() ? std::stod(f[i]) : -1.0; };
    CurvePoint p;
    try {
      p.step = std::stoi(f[0]);
      p.loss = number(1);
      p.val_loss = number(2);
      p.lr = number(3);
      p.success = number(4);
    } catch (const std::exception&) {
      SAIL_THROW(path << ": not a loss curve row: '" << line << "'");
    }
    out.push_back(p);
  }
  return out;
}

// Loads the EMA weights of the checkpoint in `init_dir` into `model` and
// takes over its normalisers (its weights expect inputs scaled that way). The
// checkpoint must describe the dataset's layout, and the dataset must lie
// within (about) the ranges the checkpoint was fitted on.
void WarmStart(const std::string& init_dir, detail::CheckpointMeta& meta,
               detail::DiffusionModel& model) {
  const detail::CheckpointMeta init = detail::ReadMeta(init_dir);
  detail::CheckWeightsDigest(init_dir, init);
  SAIL_THROW_UNLESS(init.layout.obs_keys == meta.layout.obs_keys &&
                        init.layout.obs_dim == meta.layout.obs_dim &&
                        init.layout.action_dim == meta.layout.action_dim &&
                        init.layout.action_source == meta.layout.action_source &&
                        init.config.action_positions == meta.config.action_positions &&
                        init.layout.cameras == meta.layout.cameras,
                    "cannot start from '"
                        << init_dir
                        << "': its observation/action layout differs from the dataset's (obs keys, "
                           "dims, action source and positions, cameras)");
  // The dataset's limits, [-1, 1] under its own normaliser, may reach
  // [-kReach, kReach] under the checkpoint's.
  constexpr double kReach = 1.5;
  auto check_covers = [&](const LimitsNormalizer& theirs, const LimitsNormalizer& ours,
                          const char* what) {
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
  };
  check_covers(init.obs_normalizer, meta.obs_normalizer, "observation");
  check_covers(init.action_normalizer, meta.action_normalizer, "action");
  meta.obs_normalizer = init.obs_normalizer;
  meta.action_normalizer = init.action_normalizer;
  detail::LoadParameters((fs::path(init_dir) / "model.pt").string(), init.config, init.layout,
                         model, "cannot start from '" + init_dir + "'",
                         init.weights == "float16" ? torch::kHalf : torch::kFloat);
}

}  // namespace

long long CountParameters(const PolicyConfig& config, const PolicyLayout& layout) {
  detail::DiffusionModel m(config, layout);
  long long n = 0;
  for (const auto& p : m->parameters()) n += p.numel();
  return n;
}

TrainResult TrainPolicy(const TrainingSet& data, const PolicyConfig& c, const std::string& dir,
                        bool resume, const std::function<void(const TrainProgress&)>& progress,
                        const std::string& init_dir, const TrainEvaluation& evaluation) {
  SAIL_THROW_UNLESS(
      evaluation.every_steps >= 0 && (evaluation.every_steps == 0 || evaluation.success),
      "training rollouts: every_steps must be >= 0, with a success function");
  CheckPolicyConfig(c);
  SAIL_THROW_UNLESS(!data.train_windows().empty(), "training set has no training windows");
  ConfigureTorchThreads(c.threads);
  at::globalContext().setUserEnabledMkldnn(true);
  fs::create_directories(dir);
  torch::manual_seed(c.seed);
  detail::DiffusionModel model(c, data.layout()), ema(c, data.layout());
  detail::Diffusion diffusion(c);
  torch::optim::AdamW optimizer(model->parameters(), torch::optim::AdamWOptions(c.learning_rate)
                                                         .betas({0.95, 0.999})
                                                         .weight_decay(c.weight_decay));
  detail::CheckpointMeta meta;
  meta.config = c;
  meta.layout = data.layout();
  meta.obs_normalizer = data.obs_normalizer();
  meta.action_normalizer = data.action_normalizer();
  for (const auto& p : model->parameters()) meta.parameters += p.numel();

  // Resume from the last checkpoint of the same configuration.
  int start = 0;
  std::vector<CurvePoint> curve;
  const std::string state_path = (fs::path(dir) / "train_state.pt").string();
  if (resume && fs::exists(state_path)) {
    const detail::CheckpointMeta old = detail::ReadMeta(dir);
    SAIL_THROW_UNLESS(old.layout.obs_keys == meta.layout.obs_keys &&
                          old.layout.action_dim == meta.layout.action_dim &&
                          old.config.down_dims == c.down_dims &&
                          old.config.action_positions == c.action_positions &&
                          old.config.pred_horizon == c.pred_horizon,
                      "cannot resume '" << dir << "': it was trained with another configuration");
    // Its weights expect its normalisers (a fine-tune's are its init's).
    meta.obs_normalizer = old.obs_normalizer;
    meta.action_normalizer = old.action_normalizer;
    // The model and its EMA through their checked load (each parameter of
    // this configuration's shape); the optimizer's state follows the model's.
    const std::string where = "cannot resume '" + dir + "'";
    torch::serialize::InputArchive state, ma, oa;
    try {
      state.load_from(state_path);
      state.read("model", ma);
      state.read("optimizer", oa);
    } catch (const c10::Error& e) {
      SAIL_THROW(where << ": " << e.what_without_backtrace());
    }
    detail::LoadParameters(ma, old.config, old.layout, model, where + " (train_state.pt)");
    detail::LoadParameters((fs::path(dir) / "model.pt").string(), old.config, old.layout, ema,
                           where + " (model.pt)");
    try {
      optimizer.load(oa);
    } catch (const c10::Error& e) {
      SAIL_THROW(where << ": optimizer state: " << e.what_without_backtrace());
    }
    start = old.step;
    for (const CurvePoint& p : ReadCurve((fs::path(dir) / "loss.csv").string()))
      if (p.step <= start) curve.push_back(p);
    torch::manual_seed(c.seed + static_cast<uint64_t>(start));
  } else {
    if (!init_dir.empty()) WarmStart(init_dir, meta, model);
    CopyWeights(ema, model);
  }

  std::mt19937_64 rng(c.seed * 7919 + static_cast<uint64_t>(start));
  const auto& windows = data.train_windows();
  // A fixed validation batch (up to 256 windows, fixed noise), judged with the EMA weights.
  std::vector<std::pair<int, int>> val_windows;
  for (size_t i = 0; i < data.val_windows().size() && val_windows.size() < 256;
       i += std::max<size_t>(1, data.val_windows().size() / 256))
    val_windows.push_back(data.val_windows()[i]);
  auto validate = [&]() -> double {
    if (val_windows.empty()) return -1.0;
    torch::NoGradGuard no_grad;
    std::mt19937_64 vrng(1);
    const Batch vb = MakeBatch(data, meta, c, val_windows, &vrng, false);
    torch::manual_seed(12345);
    ema->eval();
    const double v = Loss(ema, diffusion, vb, c).diffusion.item<double>();
    ema->train();
    torch::manual_seed(c.seed + static_cast<uint64_t>(rng()));
    return v;
  };
  auto save = [&](int step, double val_loss) {
    meta.step = step;
    meta.val_loss = val_loss;
    SaveModule(*ema, (fs::path(dir) / "model.pt").string());
    torch::serialize::OutputArchive a, ma, oa;
    model->save(ma);
    optimizer.save(oa);
    a.write("model", ma);
    a.write("optimizer", oa);
    a.save_to(state_path + ".tmp");
    fs::rename(state_path + ".tmp", state_path);
    detail::WriteMeta(dir, meta);
    WriteCurve(curve, dir);
  };

  TrainResult result;
  result.parameters = meta.parameters;
  result.checkpoint_dir = dir;
  double running = 0.0, last_val = curve.empty() ? -1.0 : curve.back().val_loss;
  // The best rollouts so far (a resumed run's curve has them).
  for (const CurvePoint& p : curve)
    if (p.success >= 0 && p.success >= result.best_success)
      result.best_success = p.success, result.best_step = p.step;
  double last_success = -1.0;
  for (const CurvePoint& p : curve)
    if (p.success >= 0) last_success = p.success;
  // Rolls the checkpoint just written out, records the rate on the curve
  // and keeps the best checkpoint in <dir>/best/.
  auto evaluate = [&](int step) {
    const double rate = evaluation.success(dir, step);
    SAIL_THROW_UNLESS(rate >= 0 && rate <= 1, "training rollouts gave a success rate of " << rate);
    // Inference switches oneDNN off; training wants it (and its threads).
    ConfigureTorchThreads(c.threads);
    at::globalContext().setUserEnabledMkldnn(true);
    last_success = rate;
    if (curve.empty() || curve.back().step != step)
      curve.push_back({step, curve.empty() ? 0.0 : curve.back().loss, last_val, 0.0});
    curve.back().success = rate;
    if (rate >= result.best_success) {
      result.best_success = rate;
      result.best_step = step;
      const fs::path best = fs::path(dir) / "best";
      fs::create_directories(best);
      for (const char* f : {"policy.json", "model.pt"})
        fs::copy_file(fs::path(dir) / f, best / f, fs::copy_options::overwrite_existing);
      std::ofstream(best / "best.json")
          << "{\"step\": " << step << ", \"success\": " << rate << "}\n";
    }
    WriteCurve(curve, dir);
  };
  int running_n = 0;
  double step_time = 0.0;
  model->train();
  std::vector<std::pair<int, int>> picks(static_cast<size_t>(c.batch_size));
  for (int step = start; step < c.train_steps; ++step) {
    const auto t0 = std::chrono::steady_clock::now();
    for (auto& p : picks) p = windows[rng() % windows.size()];
    const Batch batch = MakeBatch(data, meta, c, picks, &rng, true);
    const double lr = LearningRate(c, step);
    for (auto& g : optimizer.param_groups())
      static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr);
    const Losses l = Loss(model, diffusion, batch, c);
    const torch::Tensor total = l.diffusion + 0.1 * l.critical;
    optimizer.zero_grad();
    total.backward();
    optimizer.step();
    UpdateEma(ema, model, EmaDecay(c, step));
    step_time += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    running += l.diffusion.item<double>();
    ++running_n;
    const bool last = step + 1 == c.train_steps;
    const bool log_point = (step + 1) % 10 == 0 || last;
    if ((c.val_every > 0 && (step + 1) % c.val_every == 0) || last) last_val = validate();
    if (log_point) {
      curve.push_back({step + 1, running / running_n,
                       (c.val_every > 0 && (step + 1) % c.val_every == 0) || last ? last_val : -1.0,
                       lr});
      if (progress)
        progress({step + 1, c.train_steps, running / running_n, last_val, lr, last_success});
      result.final_loss = running / running_n;
      running = 0.0;
      running_n = 0;
    }
    const bool rollouts =
        evaluation.every_steps > 0 && ((step + 1) % evaluation.every_steps == 0 || last);
    if ((c.checkpoint_every > 0 && (step + 1) % c.checkpoint_every == 0) || last || rollouts)
      save(step + 1, last_val);
    if (rollouts) evaluate(step + 1);
  }
  result.steps = c.train_steps;
  result.final_val_loss = last_val;
  result.mean_step_s = c.train_steps > start ? step_time / (c.train_steps - start) : 0.0;
  if (start >= c.train_steps) save(start, last_val);
  return result;
}

}  // namespace sail::policy
