// The diffusion policy end to end on synthetic data: it overfits one demo,
// classifier-free guidance on future actions picks the conditioned mode,
// checkpoints round-trip and refuse corruption and mismatches, training
// resumes, and training windows pad at the demo ends.
#include <gtest/gtest.h>

#include <unistd.h>
#include <atomic>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "sail/common/check.h"
#include "sail/policy/action_encoding.h"
#include "sail/policy/learning_curve.h"
#include "sail/policy/observation_keys.h"
#include "sail/policy/policy.h"
#include "sail/policy/probe.h"
#include "sail/policy/trainer.h"
#include "tiny_policy.h"

namespace sail::policy {
namespace {

namespace fs = std::filesystem;

using test_support::TempDir;

using test_support::TinyConfig;

PolicyLayout TinyLayout(int obs_dim, int action_dim) {
  return test_support::SyntheticLayout({"o"}, {obs_dim}, action_dim);
}

using test_support::CurveDemo;

TEST(TrainingSet, WindowsPadAtTheEnds) {
  PolicyConfig c = TinyConfig();
  c.obs_horizon = 2;
  const TrainingSet s = TrainingSet::FromDemos({CurveDemo(10)}, TinyLayout(1, 2), c, 0);
  EXPECT_EQ(s.train_windows().size(), 10u);
  Eigen::MatrixXd obs, actions;
  Eigen::VectorXd critical;
  s.Window(0, 0, &obs, &actions, &critical);
  EXPECT_EQ(obs(0, 0), obs(1, 0)) << "before the first sample: the first repeats";
  s.Window(0, 8, &obs, &actions, &critical);
  EXPECT_EQ(actions.rows(), 8);
  EXPECT_EQ(actions.row(1), actions.row(7)) << "past the last sample: the last repeats";
  EXPECT_DOUBLE_EQ(obs(1, 0), 8.0 / 9.0);
}

TEST(TrainingSet, GripperEventsLabelTheirNeighbourhood) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(20, 10);
  a.col(9).setConstant(0.08);
  a.block(10, 9, 10, 1).setConstant(0.0);
  const Eigen::VectorXd l = GripperEventLabels(a, 2);
  for (int t = 0; t < 20; ++t) EXPECT_EQ(l[t], (t >= 8 && t <= 12) ? 1.0 : 0.0) << t;
}

// A straight, steady reach gives AWE no cluster of waypoints: only the
// gripper rule, when asked, flags the grasp.
TEST(TrainingSet, DemoLabelsAddGripperEventsToTheMotionRule) {
  const int n = 20;
  Eigen::MatrixXd commanded = Eigen::MatrixXd::Zero(n, 10);
  commanded.col(9).setConstant(0.08);
  commanded.block(10, 9, 10, 1).setConstant(0.0);
  Eigen::MatrixXd reached = commanded;
  for (int t = 0; t < n; ++t) reached(t, 0) = 0.01 * t;
  const MotionLabelConfig motion;
  EXPECT_EQ(DemoCriticalLabels(commanded, reached, motion, 0).sum(), 0.0);
  const Eigen::VectorXd l = DemoCriticalLabels(commanded, reached, motion, 2);
  for (int t = 0; t < n; ++t) EXPECT_EQ(l[t], (t >= 8 && t <= 12) ? 1.0 : 0.0) << t;
  EXPECT_THROW(DemoCriticalLabels(commanded, reached.leftCols(9), motion, 2), Error);
}

// Two arms: arm 0 opens and closes, arm 1 also pre-shapes to 45 mm, with
// the sub-millimetre noise of a measured width. Validation demos do not count.
TEST(TrainingSet, ListsTheGripperWidthsEachArmIsCommanded) {
  auto demo = [](double preshape_m) {
    DemoArrays d;
    const int n = 12;
    d.obs = Eigen::MatrixXd::Zero(n, 1);
    d.actions = Eigen::MatrixXd::Zero(n, 20);
    d.actions.col(9).setConstant(0.085);
    d.actions.block(6, 9, 6, 1).setConstant(0.0);
    d.actions.col(19).setConstant(0.085);
    d.actions.block(2, 19, 4, 1).setConstant(preshape_m);
    d.actions(3, 19) += 0.0004;
    d.critical = Eigen::VectorXd::Zero(n);
    return d;
  };
  const TrainingSet s =
      TrainingSet::FromDemos({demo(0.045), demo(0.06)}, TinyLayout(1, 20), TinyConfig(), 1);
  ASSERT_EQ(s.layout().gripper_levels_m.size(), 2u);
  EXPECT_EQ(s.layout().gripper_levels_m[0], (std::vector<double>{0.0, 0.085}));
  EXPECT_EQ(s.layout().gripper_levels_m[1], (std::vector<double>{0.045, 0.085}));
  EXPECT_DOUBLE_EQ(NearestGripperLevel(0.05, s.layout().gripper_levels_m[1]), 0.045);
  EXPECT_DOUBLE_EQ(NearestGripperLevel(0.07, s.layout().gripper_levels_m[1]), 0.085);
  EXPECT_THROW(NearestGripperLevel(0.05, {}), Error);
  EXPECT_THROW(GripperLevels(Eigen::MatrixXd::Zero(3, 10), 1), Error);
}

// object_pos keeps each object's position and drops its quaternion; a
// dataset that records object_pos itself keeps its own.
TEST(ObservationKeys, ObjectPositionsAreDerivedFromObjectPoses) {
  dataset::RowMatrix poses(2, 14);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 14; ++c) poses(r, c) = 100 * r + c;
  std::map<std::string, dataset::RowMatrix> obs{{kObjectKey, poses}};
  AddDerivedObservations(&obs);
  const dataset::RowMatrix& pos = obs.at(kObjectPosKey);
  ASSERT_EQ(pos.cols(), 6);
  EXPECT_EQ(pos.row(1), (Eigen::RowVectorXd(6) << 100, 101, 102, 107, 108, 109).finished());
  obs[kObjectPosKey] = dataset::RowMatrix::Zero(2, 6);
  AddDerivedObservations(&obs);
  EXPECT_EQ(obs.at(kObjectPosKey).sum(), 0.0);
  EXPECT_THROW(ObjectPositions(dataset::RowMatrix::Zero(1, 8)), Error);
}

// object_rel_pos: each object's position minus each arm's tool position,
// arm-major, for as many arms as the dataset has tool positions.
TEST(ObservationKeys, ObjectOffsetsFromEachToolAreDerived) {
  dataset::RowMatrix poses = dataset::RowMatrix::Zero(2, 14);
  poses.row(1).head(3) << 1.0, 2.0, 3.0;           // object 0
  poses.row(1).segment(7, 3) << -1.0, -2.0, -3.0;  // object 1
  dataset::RowMatrix arm0 = dataset::RowMatrix::Zero(2, 3), arm1 = arm0;
  arm0.row(1) << 0.5, 0.5, 0.5;
  arm1.row(1) << 0.0, 1.0, 0.0;
  std::map<std::string, dataset::RowMatrix> obs{
      {kObjectKey, poses}, {"robot0_eef_pos", arm0}, {"robot1_eef_pos", arm1}};
  AddDerivedObservations(&obs);
  const dataset::RowMatrix& rel = obs.at(kObjectRelPosKey);
  ASSERT_EQ(rel.cols(), 12);
  EXPECT_EQ(rel.row(1), (Eigen::RowVectorXd(12) << 0.5, 1.5, 2.5, -1.5, -2.5, -3.5,  // arm 0
                         1.0, 1.0, 3.0, -1.0, -3.0, -3.0)                            // arm 1
                            .finished());
  EXPECT_EQ(rel.row(0).norm(), 0.0);
  // Without tool positions there is nothing to derive; a mismatch is refused.
  std::map<std::string, dataset::RowMatrix> objects_only{{kObjectKey, poses}};
  AddDerivedObservations(&objects_only);
  EXPECT_EQ(objects_only.count(kObjectRelPosKey), 0u);
  EXPECT_THROW(ObjectRelativePositions(poses, {dataset::RowMatrix::Zero(3, 3)}), Error);
}

// Aggregated Actions resamples a demo at the starts of its merged actions.
TEST(TrainingSet, AggregatedDemosKeepTheObservationWhereEachActionStarts) {
  DemoArrays d;
  const int n = 30;
  d.obs.resize(n, 1);
  d.actions = Eigen::MatrixXd::Zero(n, 10);
  d.critical = Eigen::VectorXd::Zero(n);
  d.critical[5] = 1.0;
  for (int t = 0; t < n; ++t) {
    d.obs(t, 0) = t;
    d.actions(t, 0) = 0.0001 * t;  // slow: merged in fives (0.5 mm)
    d.actions(t, 9) = 0.08;
  }
  dataset::ImageStack frames;
  frames.height_px = frames.width_px = 1;
  for (int t = 0; t < n; ++t) frames.rgb.insert(frames.rgb.end(), 3, static_cast<uint8_t>(t));
  d.images.push_back(frames);
  const DemoArrays a = AggregateDemo(d);
  ASSERT_GT(a.samples(), 1);
  ASSERT_LT(a.samples(), n / 3) << "slow aligned steps are merged";
  EXPECT_EQ(a.actions.rows(), a.samples());
  EXPECT_EQ(a.images[0].frames(), a.samples());
  EXPECT_EQ(a.obs(0, 0), 0.0);
  double covered = 0;
  for (int j = 0; j < a.samples(); ++j) {
    // Each sample's observation and frame are those of the step it starts at.
    EXPECT_EQ(a.images[0].rgb[static_cast<size_t>(3 * j)], static_cast<uint8_t>(a.obs(j, 0)));
    covered += a.actions(j, 0);
  }
  EXPECT_NEAR(covered, 0.0001 * (n - 1), 1e-12) << "the displacements add up to the demo's";
  EXPECT_EQ(a.critical[0], 1.0) << "the merged action holding step 5 is critical";
}

TEST(DiffusionPolicy, OverfitsOneDemoAndReproducesIt) {
  PolicyConfig c = TinyConfig();
  c.train_steps = 1500;
  c.p_cond = 0.0;
  const TrainingSet data = TrainingSet::FromDemos({CurveDemo(12)}, TinyLayout(1, 2), c, 0);
  const std::string dir = TempDir("overfit");
  const TrainResult r = TrainPolicy(data, c, dir, false);
  EXPECT_LT(r.final_loss, 0.05) << "the denoiser should overfit a single demo";
  auto policy = LoadPolicy(dir);
  Eigen::MatrixXd obs, actions;
  Eigen::VectorXd critical;
  double worst = 0;
  for (int t : {0, 4, 8, 11}) {
    data.Window(0, t, &obs, &actions, &critical);
    const PolicyOutput out = policy->Predict({obs, {}}, nullptr, 0.0, 3);
    ASSERT_EQ(out.actions.rows(), 8);
    worst = std::max(worst, (out.actions - actions).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 0.05) << "samples should reproduce the training chunks (actions span [0, 1]); "
                            "final loss "
                         << r.final_loss;
  fs::remove_all(dir);
}

// The learning curve: rollouts of the checkpoint every N steps (run by the
// caller), their success in loss.csv and under the losses in loss.png, the
// best checkpoint kept in best/, and all of it carried over by a resume.
TEST(Training, RollsTheCheckpointOutEveryNStepsAndKeepsTheBest) {
  PolicyConfig c = TinyConfig();
  c.train_steps = 40;
  const TrainingSet data = TrainingSet::FromDemos({CurveDemo(12)}, TinyLayout(1, 2), c, 0);
  const std::string dir = TempDir("curve");
  fs::remove_all(dir);
  std::vector<int> steps;
  const std::vector<double> rates{0.2, 0.6, 0.4, 0.6};
  TrainEvaluation e;
  e.every_steps = 10;
  e.success = [&](const std::string& at, int step) {
    EXPECT_EQ(at, dir);
    EXPECT_TRUE(fs::exists(fs::path(dir) / "model.pt"));  // written for this step
    steps.push_back(step);
    return rates[steps.size() - 1];
  };
  c.train_steps = 30;  // stopped early, then resumed
  TrainResult r = TrainPolicy(data, c, dir, false, {}, {}, e);
  EXPECT_EQ(steps, (std::vector<int>{10, 20, 30}));
  EXPECT_DOUBLE_EQ(r.best_success, 0.6);
  EXPECT_EQ(r.best_step, 20);
  c.train_steps = 40;
  r = TrainPolicy(data, c, dir, true, {}, {}, e);
  EXPECT_EQ(steps, (std::vector<int>{10, 20, 30, 40}));
  EXPECT_EQ(r.best_step, 40) << "an equal rate later in training wins";
  std::ifstream best(fs::path(dir) / "best" / "best.json");
  const std::string best_text((std::istreambuf_iterator<char>(best)), {});
  EXPECT_NE(best_text.find("\"step\": 40"), std::string::npos) << best_text;
  EXPECT_NO_THROW(LoadPolicy((fs::path(dir) / "best").string()));
  // loss.csv: a success value at each rollout step, empty elsewhere.
  std::ifstream csv(fs::path(dir) / "loss.csv");
  std::string line, header;
  std::getline(csv, header);
  EXPECT_EQ(header, "step,loss,val_loss,learning_rate,success");
  int with_success = 0, rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    const std::string last = line.substr(line.rfind(',') + 1);
    if (!last.empty()) {
      ++with_success;
      EXPECT_EQ(line.substr(0, line.find(',')), std::to_string(10 * with_success)) << line;
    }
  }
  EXPECT_EQ(with_success, 4);
  EXPECT_EQ(rows, 4);  // a point every 10 steps
  EXPECT_TRUE(fs::exists(fs::path(dir) / "loss.png"));
  // A rate outside [0, 1] is an error, not a point.
  e.success = [](const std::string&, int) { return 1.5; };
  EXPECT_THROW(TrainPolicy(data, c, TempDir("curve_bad"), false, {}, {}, e), Error);
  fs::remove_all(dir);
  fs::remove_all(TempDir("curve_bad"));
}

TEST(Training, AStopEndsAfterTheCurrentStepWithItsStateSavedAndAResumeGoesOn) {
  PolicyConfig c = TinyConfig();
  c.train_steps = 40;
  c.checkpoint_every = 1000;  // only the stop saves before the end
  c.log_every = 5;
  const TrainingSet data = TrainingSet::FromDemos({CurveDemo(12)}, TinyLayout(1, 2), c, 0);
  const std::string dir = TempDir("stop");
  fs::remove_all(dir);
  std::atomic<bool> stop{false};
  int last_step = 0;
  TrainResult r = TrainPolicy(
      data, c, dir, false,
      [&](const TrainProgress& p) {
        last_step = p.step;
        if (p.step >= 15) stop = true;  // as a SIGTERM handler would
      },
      {}, {}, &stop);
  EXPECT_TRUE(r.stopped);
  EXPECT_EQ(r.steps, 15);
  EXPECT_TRUE(fs::exists(fs::path(dir) / "train_state.pt"));
  stop = false;
  std::vector<int> resumed_steps;
  r = TrainPolicy(
      data, c, dir, true, [&](const TrainProgress& p) { resumed_steps.push_back(p.step); }, {}, {},
      &stop);
  EXPECT_FALSE(r.stopped);
  EXPECT_EQ(r.steps, 40);
  ASSERT_FALSE(resumed_steps.empty());
  EXPECT_EQ(resumed_steps.front(), 20) << "the resume starts after step 15, repeating none";
}

// Shipped checkpoints are packed to half precision: half the bytes, and the
// same predictions (same seed) up to the weights' rounding.
TEST(DiffusionPolicy, APackedCheckpointPredictsAsTheOriginalToWithinRounding) {
  PolicyConfig c = TinyConfig();
  c.train_steps = 300;
  const TrainingSet data = TrainingSet::FromDemos({CurveDemo(12)}, TinyLayout(1, 2), c, 0);
  const std::string dir = TempDir("pack"), packed = TempDir("packed");
  TrainPolicy(data, c, dir, false);
  PackPolicy(dir, packed);
  const auto bytes = [](const std::string& d) {
    return static_cast<double>(fs::file_size(fs::path(d) / "model.pt"));
  };
  EXPECT_LT(bytes(packed), 0.6 * bytes(dir));
  EXPECT_FALSE(fs::exists(fs::path(packed) / "train_state.pt"));
  auto full = LoadPolicy(dir), half = LoadPolicy(packed);
  EXPECT_EQ(half->layout().action_dim, full->layout().action_dim);
  Eigen::MatrixXd obs, actions;
  Eigen::VectorXd critical;
  double worst = 0;
  for (int t : {0, 5, 11}) {
    data.Window(0, t, &obs, &actions, &critical);
    const PolicyOutput a = full->Predict({obs, {}}, nullptr, 0.0, 7);
    const PolicyOutput b = half->Predict({obs, {}}, nullptr, 0.0, 7);
    worst = std::max(worst, (a.actions - b.actions).cwiseAbs().maxCoeff());
    const Eigen::MatrixXd cond = actions.topRows(c.cond_horizon);
    worst = std::max(worst, (full->Predict({obs, {}}, &cond, 1.0, 7).actions -
                             half->Predict({obs, {}}, &cond, 1.0, 7).actions)
                                .cwiseAbs()
                                .maxCoeff());
  }
  EXPECT_GT(worst, 0.0) << "the weights were rounded, so something should change";
  EXPECT_LT(worst, 2e-3) << "actions span [0, 1]";
  EXPECT_THROW(PackPolicy(TempDir("no_such_checkpoint"), packed), Error);
  fs::remove_all(dir);
  fs::remove_all(packed);
}

// Two modes for the same observation: the chunk goes up or down.
std::vector<DemoArrays> BimodalDemos() {
  std::vector<DemoArrays> demos;
  for (int k = 0; k < 8; ++k) {
    DemoArrays d;
    const int n = 12;
    const double sign = k % 2 == 0 ? 1.0 : -1.0;
    d.obs = Eigen::MatrixXd::Zero(n, 1);
    d.actions.resize(n, 1);
    for (int t = 0; t < n; ++t) d.actions(t, 0) = sign * (0.2 + 0.6 * t / (n - 1.0));
    d.critical = Eigen::VectorXd::Zero(n);
    demos.push_back(d);
  }
  return demos;
}

TEST(DiffusionPolicy, GuidanceFollowsTheGivenFutureActions) {
  PolicyConfig c = TinyConfig();
  c.train_steps = 600;
  c.p_cond = 0.5;
  c.critical_head = false;
  const TrainingSet data = TrainingSet::FromDemos(BimodalDemos(), TinyLayout(1, 1), c, 0);
  const std::string dir = TempDir("cfg");
  TrainPolicy(data, c, dir, false);
  auto policy = LoadPolicy(dir);
  const Eigen::MatrixXd obs = Eigen::MatrixXd::Zero(1, 1);
  // The condition: the start of an "up" chunk at t = 0.
  Eigen::MatrixXd up(2, 1);
  up << 0.2, 0.2 + 0.6 / 11;
  int unguided_up = 0, guided_up = 0;
  const int samples = 40;
  for (int s = 0; s < samples; ++s) {
    unguided_up += policy->Predict({obs, {}}, nullptr, 0.0, 100 + s).actions(7, 0) > 0;
    const PolicyOutput g = policy->Predict({obs, {}}, &up, 2.0, 100 + s);
    EXPECT_TRUE(g.guided);
    guided_up += g.actions(7, 0) > 0;
  }
  EXPECT_GE(guided_up, samples * 9 / 10) << "guided samples should follow the condition's mode";
  EXPECT_LT(unguided_up, samples * 8 / 10) << "unguided samples should use both modes";
  EXPECT_GT(guided_up, unguided_up + samples / 5);
  // At w = 1 only the conditional estimate is computed (eu + 1 (ec - eu)
  // = ec): the same chunk as the blend of both, up to rounding.
  for (int s = 0; s < 5; ++s) {
    const Eigen::MatrixXd one = policy->Predict({obs, {}}, &up, 1.0, 200 + s).actions;
    const Eigen::MatrixXd blended = policy->Predict({obs, {}}, &up, 1.0 - 1e-12, 200 + s).actions;
    EXPECT_LT((one - blended).cwiseAbs().maxCoeff(), 1e-4) << "seed " << 200 + s;
  }
  fs::remove_all(dir);
}

// Lines at offsets the observation does not reveal: only a condition can
// tell a chunk where to start.
std::vector<DemoArrays> OffsetDemos() {
  std::vector<DemoArrays> demos;
  for (int k = 0; k < 16; ++k) {
    DemoArrays d;
    const int n = 12;
    const double offset = -0.8 + 1.6 * k / 15.0;
    d.obs = Eigen::MatrixXd::Zero(n, 1);
    d.actions.resize(n, 3);  // ProbePolicy reads the first three columns as a position
    for (int t = 0; t < n; ++t) d.actions.row(t) << offset + 0.05 * t, 0.0, 0.0;
    d.critical = Eigen::VectorXd::Zero(n);
    demos.push_back(d);
  }
  return demos;
}

TEST(DiffusionPolicy, SequenceConditionIsFollowedClosely) {
  PolicyConfig c = TinyConfig();
  c.train_steps = 1500;
  c.p_cond = 0.5;
  c.critical_head = false;
  c.condition_input = policy::ConditionInput::kSequence;
  c.val_fraction = 0.25;
  const TrainingSet data = TrainingSet::FromDemos(OffsetDemos(), TinyLayout(1, 3), c, 4);
  const std::string dir = TempDir("seqcond");
  TrainPolicy(data, c, dir, false);
  auto policy = LoadPolicy(dir);
  EXPECT_EQ(policy->config().condition_input, ConditionInput::kSequence);  // kept in the checkpoint
  ProbeConfig pc;
  pc.windows = 24;
  pc.use_training_demos = true;
  const ProbeResult r = ProbePolicy(*policy, data, pc);
  EXPECT_EQ(r.windows, 24);
  ASSERT_EQ(r.unguided_error_m.size(), 8);
  // Unguided, the offset is a guess (spread over 1.6); guided, it is given.
  EXPECT_GT(r.unguided_head_error_m, 0.2);
  EXPECT_LT(r.guided_head_error_m, 0.3 * r.unguided_head_error_m)
      << "unguided " << r.unguided_head_error_m << ", guided " << r.guided_head_error_m;
  EXPECT_LT(r.guided_tail_error_m, 0.5 * r.unguided_tail_error_m);
  fs::remove_all(dir);
}

// A hand-written policy for the probe: the layout of `set`, chunks from
// Chunk(); the tests' answers follow from it.
class FixedPolicy : public Policy {
 public:
  FixedPolicy(const TrainingSet& set, PolicyConfig config)
      : set_(set), config_(std::move(config)) {}
  PolicyOutput Predict(const PolicyInput& in, const Eigen::MatrixXd* condition, double w,
                       uint64_t) override {
    PolicyOutput out;
    out.actions = Eigen::MatrixXd::Zero(config_.pred_horizon, set_.layout().action_dim);
    Chunk(in, condition, w, &out.actions);
    out.critical = Eigen::VectorXd::Zero(config_.pred_horizon);
    return out;
  }
  const PolicyLayout& layout() const override { return set_.layout(); }
  const PolicyConfig& config() const override { return config_; }

 protected:
  virtual void Chunk(const PolicyInput& in, const Eigen::MatrixXd* condition, double w,
                     Eigen::MatrixXd* actions) const = 0;

 private:
  const TrainingSet& set_;
  PolicyConfig config_;
};

// Policies with known answers for the probe: the demo itself, and one that
// ignores its condition.
class TruthPolicy : public FixedPolicy {
 public:
  TruthPolicy(const TrainingSet& set, PolicyConfig config, bool follow_condition)
      : FixedPolicy(set, std::move(config)), follow_(follow_condition) {}

 protected:
  void Chunk(const PolicyInput&, const Eigen::MatrixXd* condition, double w,
             Eigen::MatrixXd* actions) const override {
    actions->col(0).setConstant(0.5);
    if (follow_ && condition && w > 0) actions->topRows(condition->rows()) = *condition;
  }

 private:
  bool follow_;
};

TEST(Probe, MeasuresHowCloselyTheConditionIsFollowed) {
  PolicyConfig c = TinyConfig();
  const TrainingSet data = TrainingSet::FromDemos(OffsetDemos(), TinyLayout(1, 3), c, 4);
  TruthPolicy follows(data, c, true), ignores(data, c, false);
  ProbeConfig pc;
  pc.windows = 1000;  // more than there are: all validation windows
  const ProbeResult f = ProbePolicy(follows, data, pc);
  EXPECT_EQ(f.windows, 4 * 12);
  EXPECT_GT(f.unguided_head_error_m, 0.1);
  EXPECT_NEAR(f.guided_head_error_m, 0.0, 1e-12);
  EXPECT_NEAR(f.guided_tail_error_m, f.unguided_tail_error_m, 1e-12);
  const ProbeResult i = ProbePolicy(ignores, data, pc);
  EXPECT_NEAR(i.guided_head_error_m, i.unguided_head_error_m, 1e-12);
  // Errors per action: a constant 0.5 against lines through known points.
  Eigen::MatrixXd obs, truth;
  Eigen::VectorXd crit;
  double expected0 = 0;
  for (const auto& [d, t] : data.val_windows()) {
    data.Window(d, t, &obs, &truth, &crit);
    expected0 += std::abs(truth(0, 0) - 0.5) / data.val_windows().size();
  }
  EXPECT_NEAR(f.unguided_error_m[0], expected0, 1e-9);
  // No condition horizon: refused.
  PolicyConfig none = c;
  none.cond_horizon = 0;
  TruthPolicy plain(data, none, true);
  EXPECT_THROW(ProbePolicy(plain, data, pc), Error);
}

// A policy whose chunk is the newest observation, times two, in x.
class ObsPolicy : public FixedPolicy {
 public:
  using FixedPolicy::FixedPolicy;

 protected:
  void Chunk(const PolicyInput& in, const Eigen::MatrixXd*, double,
             Eigen::MatrixXd* actions) const override {
    actions->col(0).setConstant(2.0 * in.obs(in.obs.rows() - 1, 0));
  }
};

TEST(Probe, MeasuresWhichObservationKeysMoveTheChunk) {
  PolicyConfig c = TinyConfig();
  std::vector<DemoArrays> demos = OffsetDemos();
  for (size_t k = 0; k < demos.size(); ++k)
    for (int t = 0; t < demos[k].samples(); ++t) demos[k].obs(t, 0) = 0.1 * k + 0.01 * t;
  const TrainingSet data = TrainingSet::FromDemos(demos, TinyLayout(1, 3), c, 4);
  ProbeConfig pc;
  pc.windows = 1000;
  // Shifting the key by 0.2 normalised units moves x by 2 x 0.2 / scale.
  ObsPolicy looks(data, c);
  const ProbeResult l = ProbePolicy(looks, data, pc);
  ASSERT_EQ(l.key_sensitivity_m.size(), 1u);
  EXPECT_NEAR(l.key_sensitivity_m[0], 2.0 * kSensitivityShift / data.obs_normalizer().scale()[0],
              1e-9);
  TruthPolicy blind(data, c, false);
  EXPECT_NEAR(ProbePolicy(blind, data, pc).key_sensitivity_m[0], 0.0, 1e-12);
  // Only windows starting before sample 3 of their demo: 3 of each of the 4.
  pc.max_start_sample = 3;
  EXPECT_EQ(ProbePolicy(looks, data, pc).windows, 4 * 3);
}

TEST(Checkpoint, RoundTripsAndRefusesBadFiles) {
  PolicyConfig c = TinyConfig();
  c.train_steps = 30;
  const TrainingSet data = TrainingSet::FromDemos({CurveDemo(16)}, TinyLayout(1, 2), c, 0);
  const std::string dir = TempDir("ckpt");
  TrainPolicy(data, c, dir, false);
  const Eigen::MatrixXd obs = Eigen::MatrixXd::Constant(1, 1, 0.5);
  const PolicyOutput a = LoadPolicy(dir)->Predict({obs, {}}, nullptr, 0, 9);
  const PolicyOutput b = LoadPolicy(dir)->Predict({obs, {}}, nullptr, 0, 9);
  EXPECT_EQ(a.actions, b.actions) << "same checkpoint, same seed: same output";
  EXPECT_EQ(a.critical, b.critical);
  const PolicyOutput other = LoadPolicy(dir)->Predict({obs, {}}, nullptr, 0, 10);
  EXPECT_NE(a.actions, other.actions);
  // Wrong input shapes are errors, not crashes.
  EXPECT_THROW(LoadPolicy(dir)->Predict({Eigen::MatrixXd::Zero(1, 3), {}}, nullptr, 0, 1), Error);
  // Mismatched layout.
  auto policy = LoadPolicy(dir);
  PolicyLayout other_robot = policy->layout();
  other_robot.action_dim = 20;
  EXPECT_THROW(CheckLayoutMatches(policy->layout(), other_robot), Error);
  EXPECT_NO_THROW(CheckLayoutMatches(policy->layout(), policy->layout()));

  auto error_of = [](const std::string& d) -> std::string {
    try {
      LoadPolicy(d);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error_of("/nonexistent/ckpt").find("is not a directory"), std::string::npos);
  // policy.json records the SHA-256 of the model.pt written with it.
  const auto read_text = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), {});
  };
  const std::string meta_text = read_text(fs::path(dir) / "policy.json");
  ASSERT_NE(meta_text.find("\"weights_sha256\": \""), std::string::npos) << meta_text;
  // A checkpoint whose policy.json records no digest (written before it was
  // recorded) loads without the check: the loader's own checks then apply.
  const auto forget_digest = [&](const std::string& d) {
    std::string text = read_text(fs::path(d) / "policy.json");
    const size_t at = text.find("\"weights_sha256\": \"");
    ASSERT_NE(at, std::string::npos);
    const size_t start = at + std::string("\"weights_sha256\": \"").size();
    text.erase(start, text.find('"', start) - start);
    std::ofstream(fs::path(d) / "policy.json", std::ios::trunc) << text;
  };
  // Corrupt weights: refused by the digest, and without one by the loader.
  const std::string corrupt = TempDir("corrupt");
  fs::copy(dir, corrupt);
  std::ofstream(fs::path(corrupt) / "model.pt", std::ios::trunc) << "garbage";
  EXPECT_NE(error_of(corrupt).find("model.pt is not the file its policy.json was written with"),
            std::string::npos)
      << error_of(corrupt);
  forget_digest(corrupt);
  EXPECT_NE(error_of(corrupt).find("model.pt does not match policy.json or is corrupt"),
            std::string::npos)
      << error_of(corrupt);
  // One flipped byte in the weights, which the loader alone cannot see.
  {
    const std::string flipped = TempDir("flipped");
    fs::copy(dir, flipped);
    std::string bytes = read_text(fs::path(flipped) / "model.pt");
    bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0x10);
    std::ofstream(fs::path(flipped) / "model.pt", std::ios::binary | std::ios::trunc) << bytes;
    EXPECT_NE(error_of(flipped).find("corrupt, or another checkpoint's weights"), std::string::npos)
        << error_of(flipped);
    fs::remove_all(flipped);
  }
  // Weights of another architecture (kernel size 5 against 3) beside this policy.json:
  // every parameter is there, some of another shape.
  const std::string narrow = TempDir("narrow"), swapped = TempDir("swapped");
  PolicyConfig k5 = c;
  k5.kernel_size = 5;
  k5.train_steps = 1;
  TrainPolicy(data, k5, narrow, false);
  fs::copy(dir, swapped);
  fs::copy_file(fs::path(narrow) / "model.pt", fs::path(swapped) / "model.pt",
                fs::copy_options::overwrite_existing);
  EXPECT_NE(error_of(swapped).find("is not the file its policy.json was written with"),
            std::string::npos)
      << error_of(swapped);
  forget_digest(swapped);
  EXPECT_NE(error_of(swapped).find("another architecture"), std::string::npos) << error_of(swapped);
  // The checkpoint with `from` in its policy.json replaced by `to`: the load error.
  const std::string versioned = TempDir("version");
  fs::copy(dir, versioned);
  auto edited_error = [&](const std::string& from, const std::string& to) {
    std::ifstream in(fs::path(dir) / "policy.json");
    std::string text((std::istreambuf_iterator<char>(in)), {});
    EXPECT_NE(text.find(from), std::string::npos) << from;
    if (text.find(from) != std::string::npos) text.replace(text.find(from), from.size(), to);
    std::ofstream(fs::path(versioned) / "policy.json", std::ios::trunc) << text;
    return error_of(versioned);
  };
  // Another format version.
  const std::string version_error = edited_error("\"version\": 1", "\"version\": 99");
  EXPECT_NE(version_error.find("format version 99"), std::string::npos) << version_error;
  // A version or format of another JSON kind is the same refusal, not an
  // escaped nlohmann type_error (found by fuzz/checkpoint_json_fuzzer).
  const std::string string_version_error = edited_error("\"version\": 1", "\"version\": \"1\"");
  EXPECT_NE(string_version_error.find("format version \"1\", this build reads version 1"),
            std::string::npos)
      << string_version_error;
  const std::string number_format_error =
      edited_error("\"format\": \"", "\"format\": 7, \"x\": \"");
  EXPECT_NE(number_format_error.find("is not a"), std::string::npos) << number_format_error;
  // Gripper widths listed for another number of arms (a 2-D action lists none).
  const std::string levels_error =
      edited_error("\"gripper_levels_m\": []", "\"gripper_levels_m\": [[0.0, 0.08]]");
  EXPECT_NE(levels_error.find("lists 1 arms for 2 action dims"), std::string::npos) << levels_error;
  // Sizes that would allocate terabytes or run for hours are refused before
  // anything is allocated, naming the field.
  const std::string dims_error =
      edited_error("\"down_dims\": [\n      32,\n      64\n    ]", "\"down_dims\": [32, 1048576]");
  EXPECT_NE(dims_error.find("down_dims entries must be in [1, 4096], got 1048576"),
            std::string::npos)
      << dims_error;
  // A size written as a huge float would be cast to int (undefined); found by
  // fuzz/checkpoint_json_fuzzer.
  const std::string float_error =
      edited_error("\"train_diffusion_steps\": 100", "\"train_diffusion_steps\": 1e300");
  EXPECT_NE(float_error.find("'/config/train_diffusion_steps' is 1e+300, out of range"),
            std::string::npos)
      << float_error;
  const std::string steps_error =
      edited_error("\"train_diffusion_steps\": 100", "\"train_diffusion_steps\": 2000000000");
  EXPECT_NE(steps_error.find("train_diffusion_steps must be in [1, 10000], got 2000000000"),
            std::string::npos)
      << steps_error;
  // TorchScript code inside model.pt that does not parse (the archive's own
  // kind of corruption: its parser throws std::runtime_error, which used to
  // abort the process).
  {
    const std::string mangled = TempDir("mangled");
    fs::copy(dir, mangled);
    const fs::path weights = fs::path(mangled) / "model.pt";
    std::ifstream in(weights, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    in.close();
    const size_t at = bytes.find("class ");
    ASSERT_NE(at, std::string::npos) << "no TorchScript code in model.pt";
    bytes.replace(at, 6, "def ((");
    std::ofstream(weights, std::ios::binary | std::ios::trunc) << bytes;
    forget_digest(mangled);
    const std::string code_error = error_of(mangled);
    EXPECT_NE(code_error.find("model.pt does not match policy.json or is corrupt"),
              std::string::npos)
        << code_error;
    fs::remove_all(mangled);
  }
  // Code that crashes LibTorch's TorchScript parser itself (a segfault in
  // parseClassConstant, found by fuzz/checkpoint_weights_fuzzer): read in a
  // child process first, so the crash becomes an error naming the file, and
  // never read again here.
  {
    const std::string crashing = TempDir("crashing");
    fs::copy(dir, crashing);
    const fs::path weights = fs::path(crashing) / "model.pt";
    std::string bytes = read_text(weights);
    const size_t at = bytes.find("__buffers__ = []");
    ASSERT_NE(at, std::string::npos) << "no class constants in model.pt's code";
    bytes.replace(at, 11, "__bUffers__");
    std::ofstream(weights, std::ios::binary | std::ios::trunc) << bytes;
    forget_digest(crashing);
    // Whether LibTorch's parser crashes on it or refuses it varies from one
    // process to the next; either way this process gets an error.
    const std::string crash_error = error_of(crashing);
    EXPECT_TRUE(crash_error.find("model.pt' crashed LibTorch's reader") != std::string::npos ||
                crash_error.find("model.pt does not match policy.json or is corrupt") !=
                    std::string::npos)
        << crash_error;
    fs::remove_all(crashing);
  }
  // Not JSON.
  std::ofstream(fs::path(versioned) / "policy.json", std::ios::trunc) << "{ not json";
  EXPECT_NE(error_of(versioned).find("not valid JSON"), std::string::npos);
  for (const auto& d : {dir, corrupt, versioned, narrow, swapped}) fs::remove_all(d);
}

// Every shipped checkpoint records its weights' digest and loads with it
// checked, so a clone with a damaged or swapped model.pt fails loudly.
TEST(Checkpoint, EveryShippedCheckpointRecordsItsWeightsDigestAndLoads) {
  const fs::path root = fs::path(SAIL_TEST_DATA_DIR) / "policy" / "checkpoints";
  int checked = 0;
  for (const auto& entry : fs::directory_iterator(root)) {
    if (!fs::exists(entry.path() / "model.pt")) continue;
    std::ifstream in(entry.path() / "policy.json");
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    EXPECT_NE(text.find("\"weights_sha256\": \""), std::string::npos) << entry.path();
    EXPECT_NO_THROW(LoadPolicy(entry.path().string())) << entry.path();
    ++checked;
  }
  EXPECT_GE(checked, 17);
}

TEST(DiffusionPolicy, ImagePoliciesTrainAndPredict) {
  PolicyConfig c = TinyConfig();
  c.obs_keys = {};
  c.cameras = {"wrist"};
  c.obs_horizon = 2;
  c.train_steps = 4;
  c.batch_size = 4;
  c.image_feature_dim = 16;
  PolicyLayout l = TinyLayout(0, 2);
  l.obs_keys = {};
  l.obs_key_dims = {};
  l.cameras = {"wrist"};
  l.image_height_px = 24;
  l.image_width_px = 32;
  DemoArrays d = CurveDemo(6);
  d.obs.resize(6, 0);
  dataset::ImageStack s;
  s.height_px = 24;
  s.width_px = 32;
  for (int i = 0; i < 6 * 24 * 32 * 3; ++i) s.rgb.push_back(static_cast<uint8_t>(i % 251));
  d.images = {s};
  const TrainingSet data = TrainingSet::FromDemos({d}, l, c, 0);
  const std::string dir = TempDir("image");
  const TrainResult r = TrainPolicy(data, c, dir, false);
  EXPECT_TRUE(std::isfinite(r.final_loss));
  auto policy = LoadPolicy(dir);
  dataset::ImageStack frames = s;
  frames.rgb.resize(2 * 24 * 32 * 3);
  const PolicyOutput out = policy->Predict({Eigen::MatrixXd::Zero(2, 0), {frames}}, nullptr, 0, 1);
  EXPECT_EQ(out.actions.rows(), 8);
  EXPECT_TRUE(out.actions.allFinite());
  // Frames of the wrong size are refused.
  dataset::ImageStack small = frames;
  small.width_px = 16;
  EXPECT_THROW(policy->Predict({Eigen::MatrixXd::Zero(2, 0), {small}}, nullptr, 0, 1), Error);
  fs::remove_all(dir);
}

TEST(Trainer, ResumesFromItsCheckpointAndWritesTheLossCurve) {
  PolicyConfig c = TinyConfig();
  c.train_steps = 20;
  c.checkpoint_every = 10;
  const TrainingSet data = TrainingSet::FromDemos({CurveDemo(16)}, TinyLayout(1, 2), c, 0);
  const std::string dir = TempDir("resume");
  TrainPolicy(data, c, dir, false);
  c.train_steps = 40;
  int first_step = -1;
  const TrainResult r = TrainPolicy(data, c, dir, true, [&](const TrainProgress& p) {
    if (first_step < 0) first_step = p.step;
  });
  EXPECT_EQ(first_step, 30) << "resumed after step 20 (progress every 10 steps)";
  EXPECT_EQ(r.steps, 40);
  EXPECT_TRUE(fs::exists(fs::path(dir) / "loss.png"));
  std::ifstream csv(fs::path(dir) / "loss.csv");
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 1 + 4) << "header + one row per 10 steps";
  // Another architecture cannot resume this checkpoint.
  PolicyConfig other = c;
  other.down_dims = {32, 128};
  other.train_steps = 50;
  EXPECT_THROW(TrainPolicy(data, other, dir, true), Error);
  // Nor one whose parameters differ only in shape (kernel size 5 against 3),
  // which LibTorch's Module::load alone would take: CheckSameModel names it
  // before any weight loads.
  PolicyConfig kernel = c;
  kernel.kernel_size = 5;
  kernel.train_steps = 50;
  try {
    TrainPolicy(data, kernel, dir, true);
    ADD_FAILURE() << "resumed another kernel size";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("another architecture"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(LearningCurve, RoundTripsThroughItsCsvAndNamesABadRow) {
  const std::vector<CurvePoint> curve = {{10, 1.0 / 3.0, -1.0, 1e-4, -1.0},
                                         {20, 0.123456789012345, 0.2, 9.2216396275100759e-05, 0.55},
                                         {30, 0.1, -1.0, 0.0, 1.0}};
  const std::string csv = TempDir("curve_csv") + ".csv";
  WriteLearningCurve(curve, csv);
  const std::vector<CurvePoint> back = ReadLearningCurve(csv);
  ASSERT_EQ(back.size(), curve.size());
  for (size_t i = 0; i < curve.size(); ++i) {
    EXPECT_EQ(back[i].step, curve[i].step);
    EXPECT_EQ(back[i].loss, curve[i].loss) << "row " << i << ": exact, so a resume continues it";
    EXPECT_EQ(back[i].val_loss, curve[i].val_loss);
    EXPECT_EQ(back[i].learning_rate, curve[i].learning_rate);
    EXPECT_EQ(back[i].success, curve[i].success);
  }
  const std::string png = TempDir("curve_png") + ".png";
  PlotLearningCurve(curve, png);
  EXPECT_TRUE(fs::exists(png));
  std::ofstream(csv, std::ios::app) << "40,0.1,x,0.0,\n";
  try {
    ReadLearningCurve(csv);
    ADD_FAILURE() << "read a malformed row";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("row 5"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadLearningCurve(TempDir("no_curve") + ".csv"), Error);
  fs::remove(csv);
  fs::remove(png);
}

// A resume and a warm start carry weights over after the same check, whose
// message names the field that differs.
TEST(Trainer, ResumeAndWarmStartRefuseAnotherModelNamingTheField) {
  PolicyConfig c = TinyConfig();
  c.train_steps = 10;
  const TrainingSet data = TrainingSet::FromDemos({CurveDemo(16)}, TinyLayout(1, 2), c, 0);
  const std::string base = TempDir("same_model");
  TrainPolicy(data, c, base, false);
  PolicyConfig other = c;
  other.cond_horizon = c.cond_horizon + 1;
  other.train_steps = 20;
  const TrainingSet other_data =
      TrainingSet::FromDemos({CurveDemo(16)}, TinyLayout(1, 2), other, 0);
  const auto message = [](const std::function<void()>& train) -> std::string {
    try {
      train();
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  const std::string resumed = message([&] { TrainPolicy(other_data, other, base, true); });
  const std::string warm =
      message([&] { TrainPolicy(other_data, other, TempDir("same_model_warm"), false, {}, base); });
  for (const std::string& m : {resumed, warm})
    EXPECT_NE(m.find("cond_horizon is " + std::to_string(c.cond_horizon) + " there and " +
                     std::to_string(other.cond_horizon) + " here"),
              std::string::npos)
        << m;
  EXPECT_NE(resumed.find("cannot resume"), std::string::npos) << resumed;
  EXPECT_NE(warm.find("cannot start from"), std::string::npos) << warm;
  fs::remove_all(base);
  fs::remove_all(TempDir("same_model_warm"));
}

// The training constants of the config are the ones training uses, and
// the checkpoint keeps them.
TEST(Trainer, UsesTheConfigsTrainingConstantsAndKeepsThem) {
  PolicyConfig c = TinyConfig();
  c.train_steps = 10;
  const TrainingSet data = TrainingSet::FromDemos({CurveDemo(16)}, TinyLayout(1, 2), c, 0);
  const std::string base = TempDir("constants_base"), weighted = TempDir("constants_weighted"),
                    other = TempDir("constants_other");
  TrainPolicy(data, c, base, false);
  PolicyConfig w = c;
  w.critical_loss_weight = 0.0;
  TrainPolicy(data, w, weighted, false);
  const Eigen::MatrixXd obs = Eigen::MatrixXd::Constant(1, 1, 0.5);
  // Low-dimensional features have no weights, so the weight acts on the
  // critical head only, and since Adam's steps do not scale with the
  // gradient, only a weight of 0 (an untrained head) shows.
  const Eigen::VectorXd a = LoadPolicy(base)->Predict({obs, {}}, nullptr, 0, 7).critical;
  const Eigen::VectorXd b = LoadPolicy(weighted)->Predict({obs, {}}, nullptr, 0, 7).critical;
  ASSERT_EQ(a.size(), b.size());
  EXPECT_GT((a - b).cwiseAbs().maxCoeff(), 1e-3) << "critical_loss_weight changed nothing";
  PolicyConfig o = c;
  o.adam_betas = {0.9, 0.99};
  o.ema_max_decay = 0.5;
  o.val_windows = 3;
  o.log_every = 5;
  TrainPolicy(data, o, other, false);
  const PolicyConfig back = LoadPolicy(other)->config();
  EXPECT_EQ(back.adam_betas, o.adam_betas);
  EXPECT_DOUBLE_EQ(back.ema_max_decay, 0.5);
  EXPECT_EQ(back.val_windows, 3);
  EXPECT_EQ(back.log_every, 5);
  EXPECT_DOUBLE_EQ(LoadPolicy(weighted)->config().critical_loss_weight, 0.0);
  EXPECT_EQ(ReadLearningCurve((fs::path(other) / "loss.csv").string()).size(), 2u)
      << "a row every log_every (5) of 10 steps";
  for (const auto& d : {base, weighted, other}) fs::remove_all(d);
}

TEST(Trainer, FineTunesFromAnotherCheckpointsWeights) {
  PolicyConfig c = TinyConfig();
  c.train_steps = 200;
  const TrainingSet data = TrainingSet::FromDemos({CurveDemo(16)}, TinyLayout(1, 2), c, 0);
  const std::string base = TempDir("base"), tuned = TempDir("tuned"), fresh = TempDir("fresh");
  TrainPolicy(data, c, base, false);
  // One step at a vanishing learning rate, on data a little beyond the
  // base's ranges: the fine-tune keeps the base's weights and normalisers
  // (the same chunks), also when resumed; the same step from scratch has
  // random weights.
  DemoArrays near = CurveDemo(16);
  near.actions.array() += 0.2;
  const TrainingSet nearby = TrainingSet::FromDemos({near}, TinyLayout(1, 2), c, 0);
  PolicyConfig one = c;
  one.train_steps = 1;
  one.learning_rate = 1e-12;
  TrainPolicy(nearby, one, tuned, false, {}, base);
  TrainPolicy(data, one, fresh, false);
  const Eigen::MatrixXd obs = Eigen::MatrixXd::Constant(1, 1, 0.5);
  const Eigen::MatrixXd a = LoadPolicy(base)->Predict({obs, {}}, nullptr, 0, 7).actions;
  const Eigen::MatrixXd b = LoadPolicy(tuned)->Predict({obs, {}}, nullptr, 0, 7).actions;
  const Eigen::MatrixXd f = LoadPolicy(fresh)->Predict({obs, {}}, nullptr, 0, 7).actions;
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_GT((a - f).cwiseAbs().maxCoeff(), 1e-2);
  PolicyConfig two = one;
  two.train_steps = 2;
  two.checkpoint_every = 1;
  TrainPolicy(nearby, two, tuned, true);
  const Eigen::MatrixXd r = LoadPolicy(tuned)->Predict({obs, {}}, nullptr, 0, 7).actions;
  EXPECT_LT((a - r).cwiseAbs().maxCoeff(), 1e-5) << "resumed with the base's normalisers";
  // Data far outside its ranges, another architecture or a missing checkpoint are refused.
  DemoArrays shifted = CurveDemo(16);
  shifted.actions.array() += 1.0;
  const TrainingSet moved = TrainingSet::FromDemos({shifted}, TinyLayout(1, 2), c, 0);
  EXPECT_THROW(TrainPolicy(moved, one, TempDir("moved"), false, {}, base), Error);
  PolicyConfig wide = one;
  wide.down_dims = {32, 128};
  EXPECT_THROW(TrainPolicy(data, wide, TempDir("wide"), false, {}, base), Error);
  EXPECT_THROW(TrainPolicy(data, one, TempDir("none"), false, {}, TempDir("missing")), Error);
  for (const auto& d : {base, tuned, fresh, TempDir("moved"), TempDir("wide"), TempDir("none")})
    fs::remove_all(d);
}

}  // namespace
}  // namespace sail::policy
