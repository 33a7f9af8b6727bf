// The server's command path: a JointCommand_ sample as the bytes a remote
// writer puts on the wire, decoded as a DataReader does, then taken by a
// served Franka world (lockstep, topics in memory) in a fresh episode:
// checked field by field as every command is (ServedWorld's validation),
// kept for its tick, applied and stepped for two control periods. The rule
// held: a command is accepted (and the robot stays finite) or rejected with
// a reason and the robot held; the server never throws.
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

using sail::protocol::EpisodeAction;
namespace protocol = sail::protocol;
namespace server = sail::server;

// The world's topics in memory: the command arrives when the world first
// waits for one (after the episode's reset, which voids what came before);
// the statuses are kept as they are published.
class Topics final : public server::WorldTopics {
 public:
  std::deque<protocol::EpisodeControlMsg> control;
  std::vector<server::ReceivedCommand> commands;
  std::optional<server::ReceivedCommand> arriving;
  protocol::EpisodeStatusMsg status;            // the last published
  std::optional<std::string> rejection_reason;  // of the first status that counts a rejection

  void PublishDescription(const protocol::WorldDescriptionMsg&) override {}
  void PublishClock(const protocol::ClockMsg&) override {}
  void PublishObjects(const protocol::ObjectStatesMsg&) override {}
  void PublishStatus(const protocol::EpisodeStatusMsg& m) override {
    status = m;
    if (!rejection_reason && !m.robots.empty() && m.robots[0].commands_rejected > 0)
      rejection_reason = m.robots[0].reason;
  }
  void PublishRobotState(int, const protocol::RobotStateMsg&) override {}
  void PublishFrame(int, const protocol::ImageMsg&, const protocol::ImageMsg*,
                    const protocol::CameraInfoMsg&) override {}
  void TakeControl(std::vector<protocol::EpisodeControlMsg>* out) override {
    out->insert(out->end(), control.begin(), control.end());
    control.clear();
  }
  void TakeCommands(int, std::vector<server::ReceivedCommand>* out) override {
    out->insert(out->end(), commands.begin(), commands.end());
    commands.clear();
  }
  void WaitForInput(double) override {
    if (arriving) commands.push_back(*arriving);
    arriving.reset();
  }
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
    // A tick whose command never comes (one for a later tick, or none) is
    // given up on after 1 ms of waiting, so each input costs milliseconds.
    config.command_timeout_s = 0.001;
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
  using namespace sail;
  protocol::JointCommandMsg msg;
  try {
    msg = protocol::DeserializeSample<protocol::JointCommandMsg>(data, size);
  } catch (const Error& e) {
    fuzz::ExpectNamesInput(e.what(), "JointCommand_");
    return 0;
  }
  Bench& b = TheBench();
  // A fresh episode (tick 0); the command arrives from one writer while
  // the world waits for tick 0's.
  b.topics.Request(EpisodeAction::kReset);
  b.topics.Request(EpisodeAction::kStart);
  b.topics.arriving = server::ReceivedCommand{msg, 1};
  b.topics.rejection_reason.reset();
  for (int k = 0; k < 16 && b.world->world().tick() < 4; ++k) b.world->Tick(b.stop);
  SAIL_FUZZ_ASSERT(b.world->world().tick() >= 4, "the world stopped stepping");
  const server::RobotState s = b.world->world().robot(0).State();
  SAIL_FUZZ_ASSERT(s.q_rad.allFinite() && s.qd_rad_s.allFinite() && s.tau_nm.allFinite(),
                   "a command made the robot non-finite");
  // The health a client reads: one command is accepted or rejected at
  // most, a rejection says why (and holds the robot), a held robot says why.
  SAIL_FUZZ_ASSERT(b.topics.status.robots.size() == 1, "the status names no robot");
  const protocol::RobotHealthMsg& h = b.topics.status.robots[0];
  SAIL_FUZZ_ASSERT(h.commands_accepted + h.commands_rejected <= 1,
                   "one command counted " + std::to_string(h.commands_accepted) + " accepted, " +
                       std::to_string(h.commands_rejected) + " rejected");
  if (h.commands_rejected > 0) {
    const std::string prefix = "rejected command: ";
    SAIL_FUZZ_ASSERT(
        b.topics.rejection_reason && b.topics.rejection_reason->rfind(prefix, 0) == 0 &&
            b.topics.rejection_reason->size() > prefix.size(),
        "a rejection without its reason: '" + b.topics.rejection_reason.value_or("") + "'");
    SAIL_FUZZ_ASSERT(h.safe_stop, "a rejected command left the robot free");
  }
  if (h.safe_stop) SAIL_FUZZ_ASSERT(!h.reason.empty(), "a held robot without a reason");
  if (h.commands_accepted > 0)
    SAIL_FUZZ_ASSERT(msg.tau_nm.size() == 7, "a command with " + std::to_string(msg.tau_nm.size()) +
                                                 " torques for 7 joints was accepted");
  return 0;
}
