// Evaluation protocols: the shipped paper protocol has the paper's values,
// methods run as a protocol says, bad protocol files are refused with the
// file, line and field, and a rerun with another protocol is refused.
#include "sail/eval/protocol.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "../temp_path.h"
#include "sail/common/check.h"
#include "sail/eval/runner.h"

namespace sail::eval {
namespace {

std::string Written(const std::string& name, const std::string& text) {
  const std::string path = sail::testing::TempPath("protocol_test_" + name + ".yaml");
  std::ofstream(path) << text;
  return path;
}

std::string LoadError(const std::string& text) {
  const std::string path = Written("bad", text);
  try {
    LoadProtocol(path);
  } catch (const Error& e) {
    std::remove(path.c_str());
    return e.what();
  }
  std::remove(path.c_str());
  return "";
}

// The appendix tables "Controller and SAIL parameters for each simulated
// task" and "Optimal Hyperparameter for Consistency Guiding".
TEST(Protocol, ThePaperProtocolHasThePapersSettingsPerTask) {
  const EvalProtocol p = LoadProtocol("paper");
  EXPECT_EQ(p.name, "paper");
  EXPECT_EQ(p.delay_actions, 4);
  EXPECT_EQ(p.action_steps, 8);
  EXPECT_TRUE(p.latency_aware_baselines);
  ASSERT_EQ(p.tasks.size(), 4u);
  struct Row {
    const char* task;
    double c;
    const char* gains;
    double w, pos_m, ori_rad;
  };
  for (const Row& r :
       {Row{"lift", 0.2, "3000:0.5", 1, 0.02, 0.05}, Row{"can", 0.5, "3000:0.5", 0, 0.02, 0.05},
        Row{"square", 1.0, "1000:1.0", 1, 0.02, 0.05},
        Row{"stack", 0.2, "3000:0.75", 0, 0.01, 0.03}}) {
    const TaskProtocol& t = p.tasks.at(r.task);
    EXPECT_DOUBLE_EQ(t.speed, r.c) << r.task;
    ASSERT_TRUE(t.sail_gains) << r.task;
    EXPECT_EQ(t.sail_gains->name, r.gains) << r.task;
    EXPECT_DOUBLE_EQ(t.guidance_weight, r.w) << r.task;
    EXPECT_DOUBLE_EQ(t.teb_pos_m, r.pos_m) << r.task;
    EXPECT_DOUBLE_EQ(t.teb_ori_rad, r.ori_rad) << r.task;
  }
  EXPECT_EQ(LoadProtocol("fixed-delay").delay_actions, 0);
}

TEST(Protocol, MethodsRunAsTheProtocolSaysOnEachTask) {
  const EvalProtocol paper = LoadProtocol("paper");
  const GuidanceOverride none;
  const client::MethodSpec sail = MethodFor(paper, none, "lift", "sail", 0.5);
  EXPECT_DOUBLE_EQ(sail.speed.c_fast, 0.2);
  EXPECT_DOUBLE_EQ(sail.speed.c_slow, 1.0);
  EXPECT_EQ(sail.gains.name, "3000:0.5");
  EXPECT_DOUBLE_EQ(sail.guidance.weight, 1.0);
  EXPECT_EQ(sail.action_steps, 8);
  // ACT's methods predict a chunk every step (temporal ensembling) under
  // any protocol; SAIL on ACT takes SAIL's speeds and gains.
  const client::MethodSpec sail_act = MethodFor(paper, none, "lift", "sail_act", 0.5);
  EXPECT_EQ(sail_act.action_steps, 1);
  EXPECT_DOUBLE_EQ(sail_act.speed.c_fast, 0.2);
  EXPECT_EQ(sail_act.gains.name, "3000:0.5");
  EXPECT_EQ(sail_act.placement, client::ChunkPlacement::kLatencyAware);
  EXPECT_EQ(MethodFor(paper, none, "lift", "act_fast", 0.5).action_steps, 1);
  // Can and Stack run SAIL without CFG; Stack with tighter bounds.
  const client::MethodSpec stack = MethodFor(paper, none, "stack", "sail", 0.5);
  EXPECT_DOUBLE_EQ(stack.guidance.weight, 0.0);
  EXPECT_DOUBLE_EQ(stack.guidance.max_pos_m, 0.01);
  EXPECT_DOUBLE_EQ(stack.guidance.max_rot_rad, 0.03);
  EXPECT_EQ(MethodFor(paper, none, "square", "sail", 0.5).gains.name, "1000:1.0");
  // Diffusion Policy keeps its controller and c, executing while it infers.
  const client::MethodSpec dp = MethodFor(paper, none, "lift", "dp", 0.5);
  EXPECT_EQ(dp.gains.name, "teleop");
  EXPECT_DOUBLE_EQ(dp.speed.c_fast, 1.0);
  EXPECT_EQ(dp.placement, client::ChunkPlacement::kLatencyAware);
  EXPECT_DOUBLE_EQ(MethodFor(paper, none, "lift", "dp_fast", 0.5).speed.c_fast, 0.2);
  EXPECT_EQ(MethodFor(paper, none, "lift", "sail_no_hg", 0.5).gains.name, "teleop");
  // The paper has no values for the real-robot tasks.
  EXPECT_THROW(MethodFor(paper, none, "stacking_cups", "sail", 0.5), Error);
  // Fixed delay: the methods as they are, at the evaluation's c.
  const EvalProtocol fixed = FixedDelayProtocol();
  const client::MethodSpec cups = MethodFor(fixed, none, "stacking_cups", "dp_fast", 0.4);
  EXPECT_DOUBLE_EQ(cups.speed.c_fast, 0.4);
  EXPECT_EQ(cups.placement, client::ChunkPlacement::kAtArrival);
  // Overrides reach the guided methods only.
  GuidanceOverride g;
  g.weight = 2.0;
  g.teb_pos_m = 0.04;
  const client::MethodSpec guided = MethodFor(fixed, g, "lift", "sail", 0.5);
  EXPECT_DOUBLE_EQ(guided.guidance.weight, 2.0);
  EXPECT_DOUBLE_EQ(guided.guidance.max_pos_m, 0.04);
  EXPECT_DOUBLE_EQ(guided.guidance.max_rot_rad, 0.05);
  EXPECT_DOUBLE_EQ(MethodFor(fixed, g, "lift", "sail_no_c", 0.5).guidance.weight, 0.0);
  EXPECT_DOUBLE_EQ(MethodFor(paper, g, "stack", "sail", 0.5).guidance.weight, 2.0);
}

TEST(Protocol, SailsTwoSpeedsReachOnlyTheMethodsWithAdaptiveSpeed) {
  const std::string path = Written(
      "speeds",
      "name: mine\ntasks:\n  lift: {speed: 0.2, sail_slow_speed: 0.2, sail_fast_speed: 0.1}\n");
  const EvalProtocol p = LoadProtocol(path);
  std::remove(path.c_str());
  const GuidanceOverride none;
  for (const char* adaptive : {"sail", "sail_no_c", "sail_gripper"}) {
    const client::MethodSpec m = MethodFor(p, none, "lift", adaptive, 0.5);
    EXPECT_DOUBLE_EQ(m.speed.c_slow, 0.2) << adaptive;
    EXPECT_DOUBLE_EQ(m.speed.c_fast, 0.1) << adaptive;
  }
  // Fixed-speed methods keep the task's one c.
  for (const char* fixed : {"dp_fast", "bid_fast", "sail_no_as"}) {
    const client::MethodSpec m = MethodFor(p, none, "lift", fixed, 0.5);
    EXPECT_DOUBLE_EQ(m.speed.c_fast, 0.2) << fixed;
    EXPECT_DOUBLE_EQ(m.speed.c_slow, 0.2) << fixed;
  }
  EXPECT_DOUBLE_EQ(MethodFor(p, none, "lift", "dp", 0.5).speed.c_fast, 1.0);
  // A c_fast from the evaluation's --speed is checked against c_slow too.
  const std::string slow_only =
      Written("slow_only", "name: mine\ntasks:\n  lift: {sail_slow_speed: 0.3}\n");
  const EvalProtocol q = LoadProtocol(slow_only);
  std::remove(slow_only.c_str());
  EXPECT_DOUBLE_EQ(MethodFor(q, none, "lift", "sail", 0.3).speed.c_slow, 0.3);
  EXPECT_THROW(MethodFor(q, none, "lift", "sail", 0.5), Error);
  EXPECT_DOUBLE_EQ(MethodFor(q, none, "lift", "dp_fast", 0.5).speed.c_fast, 0.5);
  // They go to remote workers and back.
  GuidanceOverride back;
  EXPECT_EQ(ToJson(ProtocolFromJson(ToJson(p, none), &back), back), ToJson(p, none));
  // Critical actions never run faster than the others.
  const std::string inverted =
      LoadError("name: mine\ntasks:\n  lift: {sail_slow_speed: 0.1, sail_fast_speed: 0.2}\n");
  EXPECT_NE(inverted.find("exceeds its c_slow 0.1"), std::string::npos) << inverted;
  const std::string via_speed =
      LoadError("name: mine\ntasks:\n  lift: {speed: 0.5, sail_slow_speed: 0.2}\n");
  EXPECT_NE(via_speed.find("c_fast 0.5 (sail_fast_speed, else speed)"), std::string::npos)
      << via_speed;
  EXPECT_NE(LoadError("name: mine\ntasks:\n  lift: {sail_fast_speed: 0}\n")
                .find("sail_fast_speed must be in (0, 1]"),
            std::string::npos);
}

TEST(Protocol, ABadProtocolFileIsRefusedNamingTheFieldAndLine) {
  const std::string ok = "name: mine\ndelay_actions: 2\ntasks:\n  lift: {speed: 0.4}\n";
  EXPECT_EQ(LoadError(ok), "");
  const std::string typo = LoadError("name: mine\ndelay_action: 2\n");
  EXPECT_NE(typo.find("delay_action"), std::string::npos) << typo;
  const std::string task = LoadError("name: mine\ntasks:\n  lfit: {speed: 0.4}\n");
  EXPECT_NE(task.find("unknown task 'lfit'"), std::string::npos) << task;
  EXPECT_NE(task.find("line 3"), std::string::npos) << task;
  const std::string speed = LoadError("name: mine\ntasks:\n  lift: {speed: 1.5}\n");
  EXPECT_NE(speed.find("speed must be in (0, 1]"), std::string::npos) << speed;
  const std::string gains = LoadError("name: mine\ntasks:\n  lift: {sail_gains: \"3000:-1\"}\n");
  EXPECT_NE(gains.find("sail_gains"), std::string::npos) << gains;
  EXPECT_NE(LoadError("name: mine\ndelay_actions: -1\n").find("delay_actions"), std::string::npos);
  EXPECT_NE(LoadError("name: mine\ntasks: [lift]\n").find("must map"), std::string::npos);
  EXPECT_NE(LoadError("name: mine\ntasks:\n  ? [lift]\n  : {speed: 0.4}\n")
                .find("a name in 'tasks' must be a plain word"),
            std::string::npos);
  EXPECT_NE(LoadError("name: mine\ntasks:\n  lift: {speed: 0.4}\n  lift: {speed: 0.5}\n")
                .find("task 'lift' is given twice"),
            std::string::npos);
  EXPECT_NE(LoadError("name: mine\ntasks:\n  lift: {speed: 0.4, cfg: 1}\n").find("cfg"),
            std::string::npos);
  try {
    LoadProtocol("papre");
    ADD_FAILURE() << "an unknown protocol name was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("known: fixed-delay, paper"), std::string::npos)
        << e.what();
  }
}

TEST(Protocol, GoesToRemoteWorkersAndBackUnchanged) {
  GuidanceOverride g;
  g.teb_pos_m = 0.03;
  const nlohmann::json j = ToJson(LoadProtocol("paper"), g);
  GuidanceOverride back;
  const EvalProtocol p = ProtocolFromJson(j, &back);
  EXPECT_EQ(ToJson(p, back), j);
  EXPECT_DOUBLE_EQ(back.teb_pos_m, 0.03);
  EXPECT_THROW(ProtocolFromJson(nlohmann::json::object(), &back), Error);
}

TEST(Protocol, ARerunWithAnotherProtocolIsRefused) {
  const nlohmann::json base{{"speed", 0.5},
                            {"delay_s", 0.1},
                            {"first_seed", 1000},
                            {"checkpoints", nlohmann::json::object()}};
  nlohmann::json fixed = base, paper = base;
  fixed["protocol"] = ToJson(FixedDelayProtocol(), {});
  paper["protocol"] = ToJson(LoadProtocol("paper"), {});
  EXPECT_NO_THROW(MergeResultSettings(fixed, fixed, "s.json"));
  EXPECT_THROW(MergeResultSettings(fixed, paper, "s.json"), Error);
  // A settings file from before protocols were recorded is a fixed-delay one.
  EXPECT_NO_THROW(MergeResultSettings(base, fixed, "s.json"));
  EXPECT_THROW(MergeResultSettings(base, paper, "s.json"), Error);
  GuidanceOverride g;
  g.weight = 0.5;
  nlohmann::json overridden = base;
  overridden["protocol"] = ToJson(FixedDelayProtocol(), g);
  EXPECT_THROW(MergeResultSettings(fixed, overridden, "s.json"), Error);
}

}  // namespace
}  // namespace sail::eval
