// Policy cost on this machine. Diffusion: parameters, training step time at
// batch 64 and 256, DDIM-10 inference latency unguided (batch 1), guided at
// w = 1 (batch 1) and guided at w = 1.5 (conditional + unconditional in
// one batch of 2), for the small default UNet [64, 128, 256] and the
// paper's [256, 512, 1024]. ACT: training step at batch 64 and the latency
// of one chunk (batch 1, z = 0), 128 wide as policy/configs/act_*.yaml and
// 512 wide as ACT's reference (3200-unit feed-forward), 4 encoder layers and
// one decoder layer; and what temporal ensembling adds per step when a
// chunk arrives every control step (16 chunks kept). Low-dim Lift-sized
// observations (15 values x T_o 2, ACT T_o 1), 10-D actions, H_p 16.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "sail/client/temporal_ensemble.h"
#include "sail/common/process.h"
#include "sail/policy/policy.h"
#include "sail/policy/trainer.h"

namespace sail::policy {
namespace {

namespace fs = std::filesystem;

PolicyConfig Config(bool paper_size) {
  PolicyConfig c;
  c.obs_keys = {"o"};
  if (paper_size) c.down_dims = {256, 512, 1024};
  c.val_fraction = 0;
  c.val_every = 0;
  c.checkpoint_every = 0;
  return c;
}

TrainingSet Synthetic(const PolicyConfig& c) {
  PolicyLayout l;
  l.task = "bench";
  l.obs_keys = {"o"};
  l.obs_key_dims = {15};
  l.obs_dim = 15;
  l.action_dim = 10;
  l.action_source = ActionSource::kReached;
  std::vector<DemoArrays> demos;
  for (int k = 0; k < 4; ++k) {
    DemoArrays d;
    d.obs = Eigen::MatrixXd::Random(100, 15);
    d.actions = Eigen::MatrixXd::Random(100, 10);
    // The gripper column holds widths (a checkpoint lists them as its
    // levels and refuses negative ones): open or closed.
    d.actions.col(9) = (d.actions.col(9).array() > 0).cast<double>() * 0.08;
    d.critical = Eigen::VectorXd::Zero(100);
    demos.push_back(d);
  }
  return TrainingSet::FromDemos(demos, l, c, 0);
}

std::string TempDir(const std::string& name) {
  return (fs::temp_directory_path() / ("sail_bench_" + std::to_string(getpid()) + "_" + name))
      .string();
}

// The mean step of 5 training steps of `c`, and its parameters.
void MeasureTrainStep(benchmark::State& state, PolicyConfig c) {
  c.train_steps = 5;
  const TrainingSet data = Synthetic(c);
  const std::string dir = TempDir("train");
  for (auto _ : state) {
    const TrainResult r = TrainPolicy(data, c, dir, false);
    state.SetIterationTime(r.mean_step_s);
    state.counters["params"] = static_cast<double>(r.parameters);
  }
  fs::remove_all(dir);
}

void BM_TrainStep(benchmark::State& state) {
  PolicyConfig c = Config(state.range(0) != 0);
  c.batch_size = static_cast<int>(state.range(1));
  MeasureTrainStep(state, c);
}
BENCHMARK(BM_TrainStep)
    ->ArgNames({"paper", "batch"})
    ->Args({0, 64})
    ->Args({0, 256})
    ->Args({1, 64})
    ->Args({1, 256})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// A policy of `c` after one training step in `dir` (inference cost does not
// depend on the weights), loaded as the runtime loads it, on `threads`.
std::unique_ptr<Policy> OneStepPolicy(PolicyConfig c, const std::string& dir, int threads) {
  c.train_steps = 1;
  c.batch_size = 8;
  TrainPolicy(Synthetic(c), c, dir, false);
  auto policy = LoadPolicy(dir);
  ConfigureTorchThreads(threads);
  return policy;
}

void BM_Inference(benchmark::State& state) {
  const PolicyConfig c = Config(state.range(0) != 0);
  const std::string dir = TempDir("infer");
  auto policy = OneStepPolicy(c, dir, static_cast<int>(state.range(2)));
  // guidance 0: unguided (batch 1); 1: w = 1 as SAIL runs it (the
  // conditional rows only, batch 1); 2: w = 1.5 (both estimates, batch 2).
  const int64_t guidance = state.range(1);
  const double w = guidance == 1 ? 1.0 : 1.5;
  const Eigen::MatrixXd obs = Eigen::MatrixXd::Random(c.obs_horizon, 15);
  const Eigen::MatrixXd cond = Eigen::MatrixXd::Random(c.cond_horizon, 10);
  uint64_t seed = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(policy->Predict({obs, {}}, guidance ? &cond : nullptr, w, seed++));
  }
  fs::remove_all(dir);
}
BENCHMARK(BM_Inference)
    ->ArgNames({"paper", "guidance", "threads"})
    ->Args({0, 0, 1})
    ->Args({0, 1, 1})
    ->Args({0, 2, 1})
    ->Args({0, 0, 2})
    ->Args({0, 1, 2})
    ->Args({0, 2, 2})
    ->Args({1, 0, 2})
    ->Args({1, 1, 2})
    ->Args({1, 2, 2})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

// ACT as policy/configs/act_*.yaml (128 wide) or as its reference (512).
PolicyConfig ActConfig(bool reference_size) {
  PolicyConfig c = Config(false);
  c.backbone = Backbone::kAct;
  c.obs_horizon = 1;
  c.cond_horizon = 0;
  c.act.hidden_dim = reference_size ? 512 : 128;
  c.act.feedforward_dim = reference_size ? 3200 : 512;
  c.act.encoder_layers = 4;
  c.act.decoder_layers = 1;
  return c;
}

void BM_ActTrainStep(benchmark::State& state) {
  PolicyConfig c = ActConfig(state.range(0) != 0);
  c.batch_size = 64;
  MeasureTrainStep(state, c);
}
BENCHMARK(BM_ActTrainStep)
    ->ArgNames({"reference"})
    ->Arg(0)
    ->Arg(1)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

void BM_ActInference(benchmark::State& state) {
  const PolicyConfig c = ActConfig(state.range(0) != 0);
  const std::string dir = TempDir("act_infer");
  auto policy = OneStepPolicy(c, dir, static_cast<int>(state.range(1)));
  const Eigen::MatrixXd obs = Eigen::MatrixXd::Random(c.obs_horizon, 15);
  for (auto _ : state) benchmark::DoNotOptimize(policy->Predict({obs, {}}, nullptr, 0.0, 0));
  fs::remove_all(dir);
}
BENCHMARK(BM_ActInference)
    ->ArgNames({"reference", "threads"})
    ->Args({0, 1})
    ->Args({0, 2})
    ->Args({1, 1})
    ->Args({1, 2})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

// One control step of temporal ensembling as the runtime does it when a
// chunk arrives: forget the ended chunks, add the new one, and take the
// means at the times of the two rows an ACT method executes.
void BM_TemporalEnsembleStep(benchmark::State& state) {
  client::TemporalEnsemble ensemble(0.01);
  const Eigen::MatrixXd chunk = Eigen::MatrixXd::Random(16, 10);
  constexpr double kStep_s = 0.05;
  double t_s = 0.0;
  Eigen::VectorXd mean;
  for (auto _ : state) {
    client::ScheduledChunk c{chunk, {}};
    for (int j = 0; j < 16; ++j) c.times_s.push_back(t_s + j * kStep_s);
    ensemble.DropEndedBefore(t_s);
    ensemble.Add(std::move(c));
    ensemble.At(t_s, &mean);
    ensemble.At(t_s + kStep_s, &mean);
    benchmark::DoNotOptimize(mean.data());
    t_s += kStep_s;
  }
  state.counters["chunks_kept"] = ensemble.size();
}
BENCHMARK(BM_TemporalEnsembleStep)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace sail::policy

int main(int argc, char** argv) {
  sail::TuneAllocator();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
