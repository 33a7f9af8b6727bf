// ServedWorld, the server's tick, driven through fake topics (no DDS): a
// lockstep tick publishes sensors, waits for the command of its tick and
// steps; injected latency delays states and commands by what was drawn,
// never shows a robot state older than one already shown, and follows the
// episode seed; a robot whose commands stop is held by the watchdog; an
// episode reset while a command is awaited is not stepped; rendered frames
// carry their depth and camera info.
#include "sail/server/served_world.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <thread>
#include <tuple>
#include <utility>

#include "sail/common/check.h"
#include "sail/robots/robot_description.h"
#include "sail/robots/robot_model.h"
#include "thread_count.h"

namespace sail::server {
namespace {

using protocol::EpisodeAction;
using protocol::EpisodeState;

const std::string kData = SAIL_TEST_DATA_DIR;

worlds::WorldSpec Lift() { return worlds::LoadWorldSpec(kData + "/worlds/lift.yaml"); }

// The topics of one world, in memory. With `answer`, a client that answers
// every robot state with a zero-torque command for its tick.
class FakeTopics final : public WorldTopics {
 public:
  std::vector<protocol::RobotStateMsg> states;
  std::vector<protocol::EpisodeStatusMsg> statuses;
  std::vector<protocol::WorldDescriptionMsg> descriptions;
  int objects = 0, clocks = 0;
  std::deque<protocol::EpisodeControlMsg> control;
  std::vector<ReceivedCommand> commands;
  bool answer = false;
  uint64_t writer = 1;  // the writer the answers come from
  int dof = 7;
  // Applied to each answer before it is sent (a client's bad field), and
  // further answers sent with it (a second answer for the same tick).
  std::function<void(protocol::JointCommandMsg*)> mutate;
  std::vector<std::function<void(protocol::JointCommandMsg*)>> extra_answers;
  std::function<void()> on_wait;  // called while the world waits for input

  void Request(EpisodeAction action, uint64_t seed = 0) {
    protocol::EpisodeControlMsg c;
    c.request_id = ++requests_;
    c.action = action;
    c.seed = seed;
    control.push_back(c);
  }

  void PublishDescription(const protocol::WorldDescriptionMsg& m) override {
    descriptions.push_back(m);
  }
  void PublishClock(const protocol::ClockMsg&) override { ++clocks; }
  void PublishObjects(const protocol::ObjectStatesMsg& m) override {
    ++objects;
    last_objects = m;
  }
  protocol::ObjectStatesMsg last_objects;
  void PublishStatus(const protocol::EpisodeStatusMsg& m) override { statuses.push_back(m); }
  void PublishRobotState(int robot, const protocol::RobotStateMsg& m) override {
    EXPECT_EQ(robot, 0);
    states.push_back(m);
    if (!answer) return;
    protocol::JointCommandMsg c;
    c.robot = m.robot;
    c.tick = m.tick;
    c.seq = ++seq_;
    c.stamp_s = m.stamp_s;
    c.tau_nm.assign(static_cast<size_t>(dof), 0.0);
    c.gripper_width_m = 0.08;
    if (mutate) mutate(&c);
    commands.push_back({c, writer});
    for (const auto& extra : extra_answers) {
      protocol::JointCommandMsg e = c;
      e.seq = ++seq_;
      extra(&e);
      commands.push_back({e, writer});
    }
  }
  // Frames published (image, depth when given), in order.
  struct Frame {
    int camera = 0;
    protocol::ImageMsg image;
    bool has_depth = false;
    protocol::ImageMsg depth;
    protocol::CameraInfoMsg info;
  };
  std::vector<Frame> frames;
  void PublishFrame(int camera, const protocol::ImageMsg& image, const protocol::ImageMsg* depth,
                    const protocol::CameraInfoMsg& info) override {
    frames.push_back(
        {camera, image, depth != nullptr, depth ? *depth : protocol::ImageMsg{}, info});
  }
  void TakeControl(std::vector<protocol::EpisodeControlMsg>* out) override {
    out->insert(out->end(), control.begin(), control.end());
    control.clear();
  }
  void TakeCommands(int robot, std::vector<ReceivedCommand>* out) override {
    EXPECT_EQ(robot, 0);
    out->insert(out->end(), commands.begin(), commands.end());
    commands.clear();
  }
  void WaitForInput(double) override {
    if (on_wait) on_wait();
  }
  void WaitForControl(double) override {}

  // The states published while an episode ran (after the last reset).
  std::vector<protocol::RobotStateMsg> EpisodeStates() const {
    std::vector<protocol::RobotStateMsg> out;
    for (const auto& s : states)
      if (s.episode == states.back().episode) out.push_back(s);
    return out;
  }

 private:
  uint64_t requests_ = 0, seq_ = 0;
};

// A world (lift unless given) served through fake topics, reset with `seed`
// and started.
struct Served {
  explicit Served(const RunnerConfig& config, uint64_t seed = 3, bool answer = true,
                  worlds::WorldSpec spec = Lift())
      : world(std::move(spec), config, &topics, &stats, &round_trips) {
    topics.answer = answer;
    world.Begin();
    topics.Request(EpisodeAction::kReset, seed);
    topics.Request(EpisodeAction::kStart);
  }
  // Ticks until the world reached `tick` (or gave up after twice as many tries).
  void TickTo(int64_t tick) {
    for (int64_t n = 0; world.world().tick() < tick && n < 2 * tick + 10; ++n) world.Tick(stop);
    ASSERT_EQ(world.world().tick(), tick);
  }
  FakeTopics topics;
  RunnerStats stats;
  RoundTripLog round_trips;
  std::atomic<bool> stop{false};
  ServedWorld world;
};

// The episode's state stamps minus the tick time they were published at, s.
std::vector<double> Ages(const std::vector<protocol::RobotStateMsg>& states, double dt_s) {
  std::vector<double> ages;
  for (const auto& s : states) ages.push_back(static_cast<double>(s.tick) * dt_s - s.stamp_s);
  return ages;
}

TEST(ServedWorld, BetweenEpisodesATickPublishesTheStatesAndDoesNotStep) {
  FakeTopics topics;
  RunnerStats stats;
  RoundTripLog round_trips;
  ServedWorld served(Lift(), RunnerConfig{}, &topics, &stats, &round_trips);
  served.Begin();
  const std::atomic<bool> stop{false};
  served.Tick(stop);
  served.Tick(stop);
  EXPECT_EQ(served.world().tick(), 0);
  EXPECT_EQ(served.state(), EpisodeState::kIdle);
  EXPECT_EQ(topics.states.size(), 3u);  // Begin and each idle tick
  EXPECT_GE(topics.statuses.size(), 3u);
  EXPECT_EQ(stats.ticks.load(), 0);
}

// A shipped world served through fake topics, begun and reset with `seed`
// (not started): three idle ticks published its states.
struct ServedReset {
  ServedReset(const std::string& world_name, uint64_t seed)
      : served(worlds::LoadWorldSpec(kData + "/worlds/" + world_name + ".yaml"), RunnerConfig{},
               &topics, &stats, &round_trips) {
    served.Begin();
    topics.Request(EpisodeAction::kReset, seed);
    const std::atomic<bool> stop{false};
    for (int k = 0; k < 3; ++k) served.Tick(stop);
  }
  FakeTopics topics;
  RunnerStats stats;
  RoundTripLog round_trips;
  ServedWorld served;
};

// Mug Cleanup's drawer: its slide is described and published with the
// object states, at the position the world has it.
TEST(ServedWorld, AnArticulationsJointsAreDescribedAndPublishedWithTheObjects) {
  ServedReset r("mug_cleanup", 9);
  const FakeTopics& topics = r.topics;
  const ServedWorld& served = r.served;
  ASSERT_EQ(topics.descriptions.size(), 1u);
  EXPECT_EQ(topics.descriptions[0].joints, std::vector<std::string>{"cabinet/drawer_slide"});
  ASSERT_GT(topics.objects, 0);
  ASSERT_EQ(topics.last_objects.joints.size(), 1u);
  const protocol::ArticulatedJointMsg& j = topics.last_objects.joints[0];
  EXPECT_EQ(j.name, "cabinet/drawer_slide");
  EXPECT_EQ(j.position, served.world().articulation_state(0).q[0]);
  EXPECT_GT(j.position, 0.0) << "seed 9 opens the drawer a little";
  EXPECT_EQ(topics.last_objects.objects.size(), 1u) << "the mug alone is an object";
}

// Folding Cloth: the cloth's four corners are described and published with
// the object states, where the world has them.
TEST(ServedWorld, AClothsCornersAreDescribedAndPublishedWithTheObjects) {
  ServedReset r("folding_cloth", 2);
  const FakeTopics& topics = r.topics;
  const ServedWorld& served = r.served;
  ASSERT_EQ(topics.descriptions.size(), 1u);
  EXPECT_EQ(topics.descriptions[0].cloth_points,
            (std::vector<std::string>{"cloth/c00", "cloth/c10", "cloth/c01", "cloth/c11"}));
  const auto corners = served.world().ClothCorners();
  ASSERT_EQ(topics.last_objects.cloth_points.size(), 4u);
  for (size_t k = 0; k < 4; ++k) {
    const protocol::ClothPointMsg& p = topics.last_objects.cloth_points[k];
    EXPECT_EQ(p.name, corners[k].name);
    for (int a = 0; a < 3; ++a)
      EXPECT_EQ(p.position_m[static_cast<size_t>(a)], corners[k].position_m[a]) << p.name;
  }
  // c00 and c11 are the diagonal's ends, 0.3 * sqrt(2) m apart.
  EXPECT_NEAR((corners[0].position_m - corners[3].position_m).norm(), 0.3 * std::sqrt(2.0), 0.01);
}

// Wiping Board: the line is described and published with the object
// states, where the seed laid it and whole.
TEST(ServedWorld, ABoardsMarksAreDescribedAndPublishedWithTheObjects) {
  ServedReset r("wiping_board", 4);
  const FakeTopics& topics = r.topics;
  ASSERT_EQ(topics.descriptions.size(), 1u);
  EXPECT_EQ(topics.descriptions[0].marks, std::vector<std::string>{"line"});
  ASSERT_EQ(topics.last_objects.marks.size(), 1u);
  const protocol::MarkMsg& m = topics.last_objects.marks[0];
  const MarkState& s = r.served.world().mark_state(0);
  EXPECT_EQ(m.name, "line");
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(m.start_m[static_cast<size_t>(a)], s.start_m[a]);
    EXPECT_EQ(m.end_m[static_cast<size_t>(a)], s.end_m[a]);
  }
  EXPECT_EQ(m.width_m, 0.012);
  EXPECT_EQ(m.remaining, 1.0);
}

TEST(ServedWorld, TheDescriptionIsPublishedOnceFirstWithTheModelALocalClientWouldLoad) {
  FakeTopics topics;
  RunnerStats stats;
  RoundTripLog round_trips;
  RunnerConfig config;
  config.clock = ClockMode::kRealTime;
  config.command_timeout_s = 0.05;
  worlds::WorldSpec spec = Lift();
  spec.physics.gravity_m_s2 = {0.1, -0.2, -9.7};
  ServedWorld served(spec, config, &topics, &stats, &round_trips);
  served.Begin();
  const std::atomic<bool> stop{false};
  served.Tick(stop);
  ASSERT_EQ(topics.descriptions.size(), 1u);
  const protocol::WorldDescriptionMsg& d = topics.descriptions.front();
  EXPECT_EQ(d.world, "lift");
  EXPECT_EQ(d.gravity_m_s2, (std::array<double, 3>{0.1, -0.2, -9.7}));
  EXPECT_EQ(d.physics_dt_s, spec.physics.dt_s);
  EXPECT_EQ(d.control_period_ticks, spec.physics.control_period_ticks);
  EXPECT_EQ(d.command_timeout_s, 0.05);
  EXPECT_FALSE(d.lockstep);
  // The robot as a client would load it from the same files.
  ASSERT_EQ(d.robots.size(), 1u);
  const protocol::RobotDescriptionMsg& r = d.robots.front();
  const robots::RobotDescription local = robots::LoadRobotDescription(spec.robots[0].robot);
  const robots::RobotModel model = robots::RobotModel::FromDescription(local);
  EXPECT_EQ(r.robot, spec.robots[0].name);
  EXPECT_EQ(r.model, "franka_panda");
  EXPECT_EQ(r.tool_link, local.ee_link);
  ASSERT_EQ(r.joints.size(), 7u);
  for (int j = 0; j < 7; ++j) {
    const auto& joint = r.joints[static_cast<size_t>(j)];
    EXPECT_EQ(joint.name, model.joint_names()[static_cast<size_t>(j)]);
    EXPECT_EQ(joint.lower_rad, model.limits().lower_rad[j]);
    EXPECT_EQ(joint.upper_rad, model.limits().upper_rad[j]);
    EXPECT_EQ(joint.velocity_rad_s, model.limits().velocity_rad_s[j]);
    EXPECT_EQ(joint.effort_nm, model.limits().effort_nm[j]);
  }
  EXPECT_EQ(r.joints[3].name, "panda_joint4");
  EXPECT_LT(r.joints[3].upper_rad, 0.0);  // the Panda's elbow never straightens
  const Eigen::Vector3d base = spec.robots[0].base_pose.translation();
  EXPECT_EQ(r.base_position_m, (std::array<double, 3>{base.x(), base.y(), base.z()}));
  EXPECT_EQ(r.gripper_max_width_m, local.gripper.max_width_m);
  EXPECT_GT(r.gripper_max_width_m, 0.07);
  EXPECT_EQ(r.gripper_max_force_n, local.gripper.max_force_n);
  EXPECT_EQ(r.gripper_max_speed_m_s, local.gripper.max_speed_m_s);
  EXPECT_GT(r.gripper_max_speed_m_s, 0.0);
  std::ifstream urdf(local.urdf_path);
  const std::string text((std::istreambuf_iterator<char>(urdf)), std::istreambuf_iterator<char>());
  EXPECT_EQ(r.urdf, text);
  EXPECT_NE(r.urdf.find("<robot"), std::string::npos);
  EXPECT_EQ(d.cameras.size(), spec.cameras.size());
  EXPECT_EQ(d.objects, (std::vector<std::string>{"cube"}));
}

TEST(ServedWorld, ALockstepTickPublishesSensorsTakesTheCommandOfItsTickAndSteps) {
  Served s(RunnerConfig{});
  const size_t idle_states = s.topics.states.size();
  s.world.Tick(s.stop);  // tick 0: a control tick (control period 2)
  EXPECT_EQ(s.world.state(), EpisodeState::kRunning);
  EXPECT_EQ(s.world.world().tick(), 1);
  ASSERT_EQ(s.topics.states.size(), idle_states + 1);
  EXPECT_EQ(s.topics.states.back().tick, 0);
  EXPECT_GE(s.topics.objects, 1);
  EXPECT_GE(s.topics.clocks, 1);
  s.world.Tick(s.stop);  // tick 1: the command of tick 0 holds; no state asked for
  EXPECT_EQ(s.world.world().tick(), 2);
  EXPECT_EQ(s.topics.states.size(), idle_states + 1);
  s.TickTo(100);
  EXPECT_EQ(s.stats.ticks.load(), 100);
  const protocol::RobotHealthMsg& health = s.topics.statuses.back().robots.at(0);
  EXPECT_EQ(health.commands_accepted, 50u);  // one per control tick
  EXPECT_EQ(health.reason, "");
  EXPECT_FALSE(health.safe_stop);
  // The status tells a client the clock: 1 ms ticks, a control period of 2.
  EXPECT_DOUBLE_EQ(s.topics.statuses.back().physics_dt_s, 0.001);
  EXPECT_EQ(s.topics.statuses.back().control_period_ticks, 2);
  EXPECT_DOUBLE_EQ(health.actuation_latency_max_s, 0.0);  // no latency: acts at once
}

TEST(ServedWorld, AStateLatencyPublishesTheMeasurementOfThatManyTicksBefore) {
  RunnerConfig config;
  config.state_latency = ParseLatencySpec("fixed_s=0.004", "state");
  Served s(config);
  s.TickTo(60);
  const double dt = s.world.world().dt_s();
  const std::vector<protocol::RobotStateMsg> states = s.topics.EpisodeStates();
  ASSERT_EQ(states.size(), 30u);
  for (const auto& m : states) {
    // Before the first sample arrives, the state measured at reset shows.
    const double expected_stamp_s = m.tick < 4 ? 0.0 : static_cast<double>(m.tick - 4) * dt;
    EXPECT_NEAR(m.stamp_s, expected_stamp_s, 1e-12) << "tick " << m.tick;
  }
}

TEST(ServedWorld, JitteredStatesNeverGoBackInTime) {
  RunnerConfig config;
  // 2 to 12 ms against a 2 ms control period: samples overtake each other.
  config.state_latency = ParseLatencySpec("fixed_s=0.002,uniform_s=0.010,drop=0.1", "state");
  Served s(config);
  s.TickTo(800);
  const std::vector<protocol::RobotStateMsg> states = s.topics.EpisodeStates();
  ASSERT_EQ(states.size(), 400u);
  for (size_t i = 1; i < states.size(); ++i)
    ASSERT_GE(states[i].stamp_s, states[i - 1].stamp_s)
        << "tick " << states[i].tick << " shows an older state than tick " << states[i - 1].tick;
  const std::vector<double> ages = Ages(states, s.world.world().dt_s());
  EXPECT_GT(*std::max_element(ages.begin(), ages.end()), 0.008) << "the jitter is there";
  EXPECT_GT(s.topics.statuses.back().robots.at(0).states_dropped, 10u);
}

TEST(ServedWorld, ACommandLatencyActsThatMuchLater) {
  RunnerConfig config;
  config.command_latency = ParseLatencySpec("fixed_s=0.010", "command");
  Served s(config);
  s.TickTo(200);
  const protocol::RobotHealthMsg& health = s.topics.statuses.back().robots.at(0);
  EXPECT_NEAR(health.actuation_latency_median_s, 0.010, 1e-9);
  EXPECT_NEAR(health.actuation_latency_max_s, 0.010, 1e-9);
  EXPECT_EQ(health.commands_accepted, 95u);  // the last five are still on their way
}

TEST(ServedWorld, TheEpisodeSeedDecidesTheDrawnDelays) {
  RunnerConfig config;
  config.state_latency = ParseLatencySpec("uniform_s=0.008,drop=0.2", "state");
  auto ages = [&](uint64_t seed) {
    Served s(config, seed);
    s.TickTo(200);
    return Ages(s.topics.EpisodeStates(), s.world.world().dt_s());
  };
  const std::vector<double> a = ages(5);
  EXPECT_EQ(a, ages(5));
  EXPECT_NE(a, ages(6));
}

TEST(ServedWorld, ARobotWhoseCommandsStopIsHeldByTheWatchdog) {
  RunnerConfig config;
  config.command_timeout_s = 0.05;
  Served s(config, 3, /*answer=*/false);
  const auto start = std::chrono::steady_clock::now();
  s.world.Tick(s.stop);  // waits out the timeout for the command of tick 0
  EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 0.05);
  EXPECT_EQ(s.world.world().tick(), 1);
  EXPECT_TRUE(s.world.world().robot(0).safe_stop());
  const protocol::RobotHealthMsg& health = s.topics.statuses.back().robots.at(0);
  EXPECT_NE(health.reason.find("no command for tick 0"), std::string::npos) << health.reason;
  EXPECT_NE(health.reason.find("client gone?"), std::string::npos) << health.reason;
  EXPECT_TRUE(health.safe_stop);
  // Held, the world no longer waits for that robot: it is paced to the wall
  // clock instead, at 1x from the hold on (the 50 ms it waited are not
  // caught up by running faster).
  const auto held = std::chrono::steady_clock::now();
  s.TickTo(20);
  EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - held).count(), 0.018)
      << "19 ticks of 1 ms took less than 19 ms of wall time";
  // A client that comes back rejoins: its commands act again.
  s.topics.answer = true;
  s.TickTo(40);
  EXPECT_FALSE(s.world.world().robot(0).safe_stop());
  EXPECT_EQ(s.topics.statuses.back().robots.at(0).reason, "");
}

// Real time: the watchdog also counts wall time, so a robot whose commands
// stopped is held after the timeout even when the server fell behind the
// wall clock (sim time barely moved); a command that did arrive in time is
// never held for a slow tick.
TEST(ServedWorld, InRealTimeTheWatchdogAlsoCountsWallTime) {
  RunnerConfig config;
  config.clock = ClockMode::kRealTime;
  config.command_timeout_s = 0.05;
  Served s(config);
  s.TickTo(20);
  ASSERT_FALSE(s.world.world().robot(0).safe_stop());
  // A slow tick (80 ms of wall time) while the client goes on answering.
  std::this_thread::sleep_for(std::chrono::milliseconds(80));
  s.TickTo(22);
  EXPECT_FALSE(s.world.world().robot(0).safe_stop()) << "held although its command came";
  // The client stops; 80 ms of wall time pass within 4 ms of sim time (the
  // watchdog looks on control ticks, every second tick).
  s.topics.answer = false;
  s.world.Tick(s.stop);
  std::this_thread::sleep_for(std::chrono::milliseconds(80));
  s.world.Tick(s.stop);
  s.world.Tick(s.stop);
  EXPECT_LT(s.world.world().time_s(), 0.03);
  EXPECT_TRUE(s.world.world().robot(0).safe_stop());
  EXPECT_NE(s.topics.statuses.back().robots.at(0).reason.find("no valid command for 0.05 s"),
            std::string::npos)
      << s.topics.statuses.back().robots.at(0).reason;
}

// Every field of a command is checked on receipt: a bad one is rejected with
// the field named, counted, the robot held for that tick, and the world does
// not wait for it; the next good command releases the robot.
TEST(ServedWorld, ACommandWithABadFieldIsRejectedNamingItAndTheWorldGoesOn) {
  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  const double kInf = std::numeric_limits<double>::infinity();
  using Msg = protocol::JointCommandMsg;
  const std::vector<std::tuple<std::string, std::function<void(Msg*)>>> cases = {
      {"addressed to robot 'other'", [](Msg* c) { c->robot = "other"; }},
      {"tick 1 is not a control tick", [](Msg* c) { c->tick += 1; }},
      {"tick -2 is not a control tick", [](Msg* c) { c->tick = -2; }},
      {"tick 1002 is more than 1 s ahead of the world (now tick 0)",
       [](Msg* c) { c->tick += 1002; }},
      {"stamp_s is not finite", [&](Msg* c) { c->stamp_s = kNaN; }},
      {"tau_nm has 6 values", [](Msg* c) { c->tau_nm.pop_back(); }},
      {"tau_nm[3] is not finite", [&](Msg* c) { c->tau_nm[3] = kInf; }},
      {"gripper_width_m is not finite", [&](Msg* c) { c->gripper_width_m = kNaN; }},
      {"gripper_speed_m_s must be finite", [&](Msg* c) { c->gripper_speed_m_s = kInf; }},
      {"gripper_speed_m_s must be finite and >= 0", [](Msg* c) { c->gripper_speed_m_s = -0.1; }},
      {"gripper_force_n must be finite", [&](Msg* c) { c->gripper_force_n = kNaN; }},
      {"gripper_force_n must be finite and >= 0", [](Msg* c) { c->gripper_force_n = -1.0; }},
      // Out of range: beyond what the world description publishes.
      {"stamp_s -1 is outside [0, 0] s", [](Msg* c) { c->stamp_s = -1.0; }},
      {"stamp_s 5 is outside [0, 0] s", [](Msg* c) { c->stamp_s = 5.0; }},
      {"tau_nm[3] is -90 N m, beyond the effort limit of joint 'panda_joint4', 87 N m",
       [](Msg* c) { c->tau_nm[3] = -90.0; }},
      {"gripper_width_m -0.001 is outside [0, 0.08] m",
       [](Msg* c) { c->gripper_width_m = -0.001; }},
      {"gripper_width_m 0.081 is outside [0, 0.08] m", [](Msg* c) { c->gripper_width_m = 0.081; }},
      {"gripper_speed_m_s 0.21 is above the gripper's 0.2 m/s",
       [](Msg* c) { c->gripper_speed_m_s = 0.21; }},
      {"gripper_force_n 71 is above the gripper's 70 N", [](Msg* c) { c->gripper_force_n = 71.0; }},
  };
  for (const auto& [why, mutate] : cases) {
    SCOPED_TRACE(why);
    RunnerConfig config;
    config.command_timeout_s = 5.0;  // waiting for the robot would show
    Served s(config);
    s.topics.mutate = mutate;
    const auto start = std::chrono::steady_clock::now();
    s.world.Tick(s.stop);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0)
        << "the world waited for a robot whose command was rejected";
    EXPECT_EQ(s.world.world().tick(), 1);
    EXPECT_TRUE(s.world.world().robot(0).safe_stop());
    const protocol::EpisodeStatusMsg& status = s.topics.statuses.back();
    const protocol::RobotHealthMsg& health = status.robots.at(0);
    EXPECT_EQ(health.commands_rejected, 1u);
    EXPECT_EQ(health.commands_accepted, 0u);
    EXPECT_NE(health.reason.find("rejected command: " + why), std::string::npos) << health.reason;
    EXPECT_NE(status.message.find("command for tick"), std::string::npos) << status.message;
    // Good commands again: the robot is released.
    s.topics.mutate = nullptr;
    s.TickTo(10);
    EXPECT_FALSE(s.world.world().robot(0).safe_stop());
    EXPECT_EQ(s.topics.statuses.back().robots.at(0).reason, "");
  }
}

// A command's stamp is that of the state it answers, at most its tick's
// time, at any tick: 1 ms later is refused, also well into the episode.
TEST(ServedWorld, AStampLaterThanItsCommandsTickIsRejectedAtAnyTick) {
  Served s(RunnerConfig{});
  s.TickTo(20);
  EXPECT_EQ(s.topics.statuses.back().robots.at(0).commands_rejected, 0u);
  EXPECT_FALSE(s.world.world().robot(0).safe_stop());
  s.topics.mutate = [](protocol::JointCommandMsg* c) { c->stamp_s += 0.001; };
  s.world.Tick(s.stop);
  const protocol::RobotHealthMsg& after = s.topics.statuses.back().robots.at(0);
  EXPECT_EQ(after.commands_rejected, 1u);
  EXPECT_GE(after.commands_accepted, 10u);  // one a control tick before
  EXPECT_NE(after.reason.find("stamp_s 0.021 is outside [0, 0.02] s"), std::string::npos)
      << after.reason;
}

// A command at its limits acts: every torque at its joint's effort limit,
// the gripper fully open at its maximum force, and a zero gripper speed,
// which means the gripper's maximum.
TEST(ServedWorld, ACommandAtTheLimitsActs) {
  Served s(RunnerConfig{});
  const robots::RobotDescription panda = robots::LoadRobotDescription("franka_panda");
  const Eigen::VectorXd effort_nm = robots::RobotModel::FromDescription(panda).limits().effort_nm;
  s.topics.mutate = [&](protocol::JointCommandMsg* c) {
    for (size_t i = 0; i < c->tau_nm.size(); ++i)
      c->tau_nm[i] = (i % 2 ? -1 : 1) * effort_nm[static_cast<Eigen::Index>(i)];
    c->gripper_width_m = panda.gripper.max_width_m;
    c->gripper_speed_m_s = 0.0;
    c->gripper_force_n = panda.gripper.max_force_n;
  };
  s.TickTo(4);
  const GripperCommand& g = s.world.world().robot(0).gripper_command();
  EXPECT_DOUBLE_EQ(g.width_m, 0.08);  // the Panda gripper's stroke
  EXPECT_DOUBLE_EQ(g.speed_m_s, panda.gripper.max_speed_m_s);
  EXPECT_DOUBLE_EQ(g.force_n, panda.gripper.max_force_n);
  const protocol::RobotHealthMsg& health = s.topics.statuses.back().robots.at(0);
  EXPECT_EQ(health.commands_rejected, 0u);
  EXPECT_GT(health.commands_accepted, 0u);
  EXPECT_EQ(health.torques_clamped, 0u);  // at the limit is within it
  EXPECT_FALSE(s.world.world().robot(0).safe_stop());
}

// In lockstep the first command for a tick is the one that acts; a second
// one for the same tick (another seq) is ignored, before and after the step.
TEST(ServedWorld, InLockstepTheFirstCommandForATickActs) {
  Served s(RunnerConfig{});
  s.topics.mutate = [](protocol::JointCommandMsg* c) { c->gripper_width_m = 0.02; };
  s.topics.extra_answers = {[](protocol::JointCommandMsg* c) { c->gripper_width_m = 0.07; }};
  s.TickTo(100);
  EXPECT_DOUBLE_EQ(s.world.world().robot(0).gripper_command().width_m, 0.02);
  const protocol::RobotHealthMsg& health = s.topics.statuses.back().robots.at(0);
  EXPECT_EQ(health.commands_accepted, 50u);  // one per control tick
  EXPECT_EQ(health.commands_rejected, 0u);
  EXPECT_FALSE(s.world.world().robot(0).safe_stop());
}

// A second command for a tick that was already answered and stepped (a
// client's late resend) is ignored like one before the step: it does not
// act, and it is no rejection.
TEST(ServedWorld, InLockstepALateSecondCommandForASteppedTickIsIgnored) {
  Served s(RunnerConfig{});
  s.topics.mutate = [](protocol::JointCommandMsg* c) { c->gripper_width_m = 0.02; };
  s.TickTo(100);
  protocol::JointCommandMsg late;
  late.robot = s.topics.states.back().robot;
  late.tick = 98;
  late.seq = 1000;
  late.stamp_s = 0.098;
  late.tau_nm.assign(7, 0.0);
  late.gripper_width_m = 0.07;
  s.topics.commands.insert(s.topics.commands.begin(), {late, s.topics.writer});
  s.TickTo(101);
  EXPECT_DOUBLE_EQ(s.world.world().robot(0).gripper_command().width_m, 0.02);
  s.TickTo(200);  // the status of tick 200
  const protocol::RobotHealthMsg& health = s.topics.statuses.back().robots.at(0);
  EXPECT_EQ(health.commands_accepted, 100u);
  EXPECT_EQ(health.commands_rejected, 0u);
  EXPECT_EQ(health.reason, "");
}

// Real time takes every valid command as it comes, but a command sent again
// with its seq (the client's answer to a re-published state) only once.
TEST(ServedWorld, InRealTimeACommandResentWithItsSeqIsTakenOnce) {
  RunnerConfig config;
  config.clock = ClockMode::kRealTime;
  config.command_timeout_s = 0.5;
  Served s(config);
  s.topics.extra_answers = {[](protocol::JointCommandMsg* c) { --c->seq; }};  // the same seq
  s.TickTo(101);  // past the status of tick 100
  const protocol::RobotHealthMsg& health = s.topics.statuses.back().robots.at(0);
  const size_t states = s.topics.EpisodeStates().size();
  EXPECT_GE(health.commands_accepted, 45u);
  EXPECT_LE(health.commands_accepted, states) << "a resend was taken as a command of its own";
  EXPECT_EQ(health.commands_rejected, 0u);
}

// Each client numbers its commands on its own: a command of a second client
// (writer) with the seq of the first one's last is no resend of it. Real
// time takes it; lockstep steps on it without waiting for the watchdog.
TEST(ServedWorld, ACommandOfAnotherWriterWithTheSameSeqIsNoResend) {
  for (const bool realtime : {true, false}) {
    SCOPED_TRACE(realtime ? "real time" : "lockstep");
    RunnerConfig config;
    config.command_timeout_s = 0.5;
    if (realtime) config.clock = ClockMode::kRealTime;
    Served s(config, 3, /*answer=*/false);
    auto command = [&](double width_m) {
      protocol::JointCommandMsg c;
      c.robot = s.topics.states.back().robot;
      c.tick = s.world.world().tick();
      c.seq = 7;
      c.stamp_s = s.topics.states.back().stamp_s;
      c.tau_nm.assign(7, 0.0);
      c.gripper_width_m = width_m;
      return c;
    };
    // One control period: the control tick, which takes the commands, and
    // the physics tick after it.
    auto period = [&] {
      s.world.Tick(s.stop);
      s.world.Tick(s.stop);
    };
    // The first tick handles the reset and the start (commands from before
    // them are void): real time steps its first period uncommanded,
    // lockstep waits for the first command.
    if (realtime) {
      period();
      s.topics.commands.push_back({command(0.05), 1});
    } else {
      s.topics.on_wait = [&] {
        s.topics.on_wait = nullptr;
        s.topics.commands.push_back({command(0.05), 1});
      };
    }
    period();
    ASSERT_DOUBLE_EQ(s.world.world().robot(0).gripper_command().width_m, 0.05);
    // The first writer's resend is taken once: it does not act again. Real
    // time takes every command in order, lockstep the first for a tick, so
    // the resend comes last in real time and first in lockstep: taken, it
    // would act either way.
    if (realtime) {
      s.topics.commands.push_back({command(0.03), 2});
      s.topics.commands.push_back({command(0.06), 1});
    } else {
      s.topics.commands.push_back({command(0.06), 1});
      s.topics.commands.push_back({command(0.03), 2});
    }
    const int64_t tick = s.world.world().tick();
    const auto wall0 = std::chrono::steady_clock::now();
    period();
    const double waited_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    EXPECT_DOUBLE_EQ(s.world.world().robot(0).gripper_command().width_m, 0.03)
        << "the second writer's command did not act";
    EXPECT_FALSE(s.world.world().robot(0).safe_stop());
    EXPECT_LT(waited_s, 0.3) << "the world waited for the watchdog";
    EXPECT_EQ(s.world.world().tick(), tick + 2);
  }
}

// A robot described without a gripper (tests/data/robots): the world
// describes no gripper, a command's gripper fields need only be finite (there
// is no stroke to be outside of), and a non-finite one is still rejected.
TEST(ServedWorld, ARobotWithoutAGripperTakesAnyFiniteGripperFieldAndRefusesNaN) {
  for (const double width_m : {0.5, std::numeric_limits<double>::quiet_NaN()}) {
    SCOPED_TRACE(width_m);
    worlds::WorldSpec spec = Lift();
    spec.robots.at(0).robot = kData + "/tests/data/robots/panda_without_hand_control/robot.yaml";
    Served s(RunnerConfig{}, 3, /*answer=*/true, spec);
    s.topics.mutate = [width_m](protocol::JointCommandMsg* c) {
      c->gripper_width_m = width_m;
      c->gripper_speed_m_s = 5.0;  // above any gripper's speed
    };
    ASSERT_EQ(s.topics.descriptions.size(), 1u);
    const protocol::RobotDescriptionMsg& d = s.topics.descriptions[0].robots.at(0);
    EXPECT_EQ(d.gripper_max_width_m, 0.0);
    EXPECT_EQ(d.joints.size(), 7u) << "the finger joints are not the robot's to command";
    s.TickTo(100);
    const protocol::RobotHealthMsg& health = s.topics.statuses.back().robots.at(0);
    if (std::isfinite(width_m)) {
      EXPECT_EQ(health.commands_rejected, 0u) << health.reason;
      EXPECT_GE(health.commands_accepted, 50u);
      EXPECT_FALSE(s.world.world().robot(0).safe_stop());
      const RobotState st = s.world.world().robot(0).State();
      EXPECT_TRUE(st.q_rad.allFinite() && st.qd_rad_s.allFinite());
    } else {
      EXPECT_GT(health.commands_rejected, 0u);
      EXPECT_EQ(health.commands_accepted, 0u);
      EXPECT_NE(health.reason.find("gripper_width_m is not finite"), std::string::npos)
          << health.reason;
    }
  }
}

TEST(ServedWorld, AnEpisodeResetWhileACommandIsAwaitedIsNotStepped) {
  Served s(RunnerConfig{}, 3, /*answer=*/false);
  s.topics.on_wait = [&] {
    s.topics.on_wait = nullptr;
    s.topics.Request(EpisodeAction::kReset, 9);
  };
  s.world.Tick(s.stop);
  EXPECT_EQ(s.world.world().tick(), 0);
  EXPECT_EQ(s.world.state(), EpisodeState::kIdle);
  EXPECT_EQ(s.topics.statuses.back().seed, 9u);
  EXPECT_EQ(s.stats.ticks.load(), 0);
}

// Rendering through the tick: every camera's first frame at tick 0, the
// depth frame with the image's header, in metres, and the camera info.
TEST(ServedWorld, ARenderedFrameComesWithItsDepthAndCameraInfo) {
  RunnerConfig config;
  config.render = true;
  config.publish_depth = true;
  Served s(config);
  s.world.Tick(s.stop);
  const worlds::WorldSpec spec = Lift();
  ASSERT_EQ(s.topics.frames.size(), spec.cameras.size());
  for (const FakeTopics::Frame& f : s.topics.frames) {
    const worlds::CameraSpec& cam = spec.cameras.at(static_cast<size_t>(f.camera));
    const size_t pixels = static_cast<size_t>(cam.width_px) * static_cast<size_t>(cam.height_px);
    EXPECT_EQ(f.image.camera, cam.name);
    EXPECT_EQ(f.image.tick, 0);
    EXPECT_EQ(f.image.seq, 1u);
    EXPECT_EQ(f.image.encoding, "rgb8");
    EXPECT_EQ(f.image.data.size(), 3 * pixels);
    ASSERT_TRUE(f.has_depth);
    EXPECT_EQ(std::make_tuple(f.depth.camera, f.depth.episode, f.depth.tick, f.depth.stamp_s,
                              f.depth.seq, f.depth.width, f.depth.height),
              std::make_tuple(f.image.camera, f.image.episode, f.image.tick, f.image.stamp_s,
                              f.image.seq, f.image.width, f.image.height));
    EXPECT_EQ(f.depth.encoding, "32FC1");
    ASSERT_EQ(f.depth.data.size(), 4 * pixels);
    float centre_m = 0;
    std::memcpy(&centre_m, f.depth.data.data() + 4 * (pixels / 2 + cam.width_px / 2), 4);
    EXPECT_GT(centre_m, cam.near_m);
    EXPECT_LE(centre_m, cam.far_m);
    EXPECT_EQ(f.info.camera, cam.name);
    EXPECT_EQ(f.info.width, static_cast<uint32_t>(cam.width_px));
  }
}

TEST(ServedWorld, ABadConfigIsRefusedWithTheSettingNamed) {
  FakeTopics topics;
  RunnerStats stats;
  RoundTripLog round_trips;
  auto error = [&](const RunnerConfig& c) -> std::string {
    try {
      ServedWorld served(Lift(), c, &topics, &stats, &round_trips);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  RunnerConfig c;
  c.command_timeout_s = 0;
  EXPECT_NE(error(c).find("command_timeout_s must be positive"), std::string::npos);
  c.command_timeout_s = std::numeric_limits<double>::infinity();
  EXPECT_NE(error(c).find("command_timeout_s must be positive and finite"), std::string::npos);
  // In real time the last torques act until the watchdog holds the robot.
  c.clock = ClockMode::kRealTime;
  c.command_timeout_s = 6.0;
  EXPECT_NE(error(c).find("command_timeout_s 6 s in real time"), std::string::npos);
  c.command_timeout_s = kMaxRealTimeCommandTimeout_s;
  EXPECT_EQ(error(c), "");
  c = RunnerConfig{};
  c.command_timeout_s = 60.0;  // lockstep waits; nothing acts meanwhile
  EXPECT_EQ(error(c), "");
  c = RunnerConfig{};
  c.camera_latency["nope"] = ParseLatencySpec("fixed_s=0.01", "camera");
  EXPECT_NE(error(c).find("camera latency for 'nope'"), std::string::npos);
  EXPECT_THROW((ServedWorld{Lift(), RunnerConfig{}, nullptr, &stats, &round_trips}), Error);
}

// A served world renders on its tick thread, where its GL context stays
// current: End, on that thread, lets it go, so once the world is destroyed
// no driver thread is left (a context left current on an ended thread kept
// the display and Mesa's threads alive into the exit handlers).
TEST(ServedWorld, EndOnTheTickThreadLeavesNoDriverThreadBehind) {
  const int before = ThreadCount();
  RunnerConfig config;
  config.render = true;
  std::unique_ptr<Served> s;
  std::thread([&] {
    s = std::make_unique<Served>(config);
    s->world.Tick(s->stop);
    s->world.End();
  }).join();
  EXPECT_FALSE(s->topics.frames.empty()) << "nothing was rendered";
  s.reset();
  EXPECT_EQ(ThreadCount(), before);
}

}  // namespace
}  // namespace sail::server
