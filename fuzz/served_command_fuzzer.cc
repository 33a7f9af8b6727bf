// The server's whole command path: a JointCommand_ sample as the bytes a
// remote writer puts on the wire, decoded as a DataReader does, then taken by
// a served Franka world (lockstep, topics in memory) in a fresh episode:
// checked field by field as every command is (ServedWorld's validation),
// kept for its tick or applied, and stepped for two control periods. A
// second client (another writer) answers every control tick with a valid
// command, so the world never waits for its watchdog and each input runs the
// same way every time. The rule held: every control tick is answered once
// (accepted or rejected), a rejection holds the robot and says why, the
// robot stays finite and the server never throws.
// (joint_command_fuzzer.cc fuzzes the decoder and the robot's own check
// alone, much faster.)
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "fuzz_support.h"
#include "sail/common/check.h"
#include "sail/common/data_paths.h"
#include "sail/protocol/dds.h"
#include "sail/server/served_world.h"
#include "sail/server/world_topics.h"
#include "sail/worlds/world_spec.h"

namespace {

namespace protocol = sail::protocol;
namespace server = sail::server;
using protocol::EpisodeAction;

constexpr uint64_t kFuzzedWriter = 1, kOtherWriter = 2;

// The world's topics in memory. The fuzzed command arrives with the first
// commands the world takes after the episode's reset (which voids what came
// before); the other client answers each state with a command for its tick;
// statuses are kept as they are published.
class Topics final : public server::WorldTopics {
 public:
  std::deque<protocol::EpisodeControlMsg> control;
  std::vector<server::ReceivedCommand> commands;
  std::optional<server::ReceivedCommand> arriving;
  int takes_before_arrival = 0;
  bool answer = false;                                   // the other client answers states
  protocol::EpisodeStatusMsg status;                     // the last published
  std::optional<protocol::RobotHealthMsg> at_rejection;  // the first status counting one

  void PublishDescription(const protocol::WorldDescriptionMsg&) override {}
  void PublishClock(const protocol::ClockMsg&) override {}
  void PublishObjects(const protocol::ObjectStatesMsg&) override {}
  void PublishStatus(const protocol::EpisodeStatusMsg& m) override {
    status = m;
    if (!at_rejection && !m.robots.empty() && m.robots[0].commands_rejected > 0)
      at_rejection = m.robots[0];
  }
  void PublishRobotState(int, const protocol::RobotStateMsg& m) override {
    if (!answer) return;
    protocol::JointCommandMsg c;
    c.robot = m.robot;
    c.tick = m.tick;
    c.seq = static_cast<uint64_t>(m.tick) + 1;
    c.stamp_s = m.stamp_s;
    c.tau_nm.assign(7, 0.0);
    c.gripper_width_m = 0.04;
    commands.push_back({c, kOtherWriter});
  }
  void PublishFrame(int, const protocol::ImageMsg&, const protocol::ImageMsg*,
                    const protocol::CameraInfoMsg&) override {}
  void TakeControl(std::vector<protocol::EpisodeControlMsg>* out) override {
    out->insert(out->end(), control.begin(), control.end());
    control.clear();
  }
  void TakeCommands(int, std::vector<server::ReceivedCommand>* out) override {
    if (arriving && takes_before_arrival-- == 0) {
      out->push_back(*arriving);  // before the other client's for the same tick
      arriving.reset();
    }
    out->insert(out->end(), commands.begin(), commands.end());
    commands.clear();
  }
  void WaitForInput(double) override {}
  void WaitForControl(double) override {}

  void Request(EpisodeAction action) {
    protocol::EpisodeControlMsg c;
    c.request_id = ++requests_;
    c.action = action;
    c.seed = 1;
    control.push_back(c);
  }

 private:
  uint64_t requests_ = 0;
};

struct Bench {
  Bench() {
    server::RunnerConfig config;
    config.command_timeout_s = 0.001;  // never reached while the other client answers
    world = std::make_unique<server::ServedWorld>(
        sail::worlds::LoadWorldSpec(sail::DataPath("worlds/franka_table.yaml")), config, &topics,
        &stats, &round_trips);
    world->Begin();
  }
  Topics topics;
  server::RunnerStats stats;
  server::RoundTripLog round_trips;
  std::unique_ptr<server::ServedWorld> world;
  const std::atomic<bool> stop{false};
};

Bench& TheBench() {
  static Bench bench;
  return bench;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  protocol::JointCommandMsg msg;
  try {
    msg = protocol::DeserializeSample<protocol::JointCommandMsg>(data, size);
  } catch (const sail::Error& e) {
    sail::fuzz::ExpectNamesInput(e.what(), "JointCommand_");
    return 0;
  }
  Bench& b = TheBench();
  Topics& t = b.topics;
  // A fresh episode (tick 0): the reset takes (and voids) commands once,
  // then the world takes the fuzzed one with tick 0's.
  t.Request(EpisodeAction::kReset);
  t.Request(EpisodeAction::kStart);
  t.arriving = server::ReceivedCommand{msg, kFuzzedWriter};
  t.takes_before_arrival = 1;
  t.answer = true;
  t.at_rejection.reset();
  b.world->Tick(b.stop);  // the reset and the start, and tick 0
  for (int k = 0; k < 8 && b.world->world().tick() < 4; ++k) b.world->Tick(b.stop);
  SAIL_FUZZ_ASSERT(b.world->world().tick() == 4, "the world did not step two control periods");
  SAIL_FUZZ_ASSERT(!t.arriving, "the fuzzed command never arrived");
  const server::RobotState s = b.world->world().robot(0).State();
  SAIL_FUZZ_ASSERT(s.q_rad.allFinite() && s.qd_rad_s.allFinite() && s.tau_nm.allFinite(),
                   "a command made the robot non-finite");
  if (t.at_rejection) {
    const std::string prefix = "rejected command: ";
    SAIL_FUZZ_ASSERT(t.at_rejection->reason.rfind(prefix, 0) == 0 &&
                         t.at_rejection->reason.size() > prefix.size(),
                     "a rejection without its reason: '" + t.at_rejection->reason + "'");
    SAIL_FUZZ_ASSERT(t.at_rejection->safe_stop, "a rejected command left the robot free");
  }
  // The episode's counters as a client reads them (published on the stop):
  // ticks 0 and 2 answered once each, by the fuzzed command or the other
  // client's.
  t.answer = false;
  t.Request(EpisodeAction::kStop);
  b.world->Tick(b.stop);
  SAIL_FUZZ_ASSERT(t.status.robots.size() == 1, "the status names no robot");
  const protocol::RobotHealthMsg& h = t.status.robots[0];
  SAIL_FUZZ_ASSERT(h.commands_accepted + h.commands_rejected == 2,
                   "two control ticks counted " + std::to_string(h.commands_accepted) +
                       " accepted and " + std::to_string(h.commands_rejected) + " rejected");
  SAIL_FUZZ_ASSERT(h.commands_rejected <= 1, "the other client's commands were rejected");
  SAIL_FUZZ_ASSERT((h.commands_rejected == 1) == t.at_rejection.has_value(),
                   "a rejection the status never showed");
  if (h.commands_rejected == 0 && msg.tick == 0)
    SAIL_FUZZ_ASSERT(msg.tau_nm.size() == 7, "a command with " + std::to_string(msg.tau_nm.size()) +
                                                 " torques for 7 joints was accepted");
  return 0;
}
