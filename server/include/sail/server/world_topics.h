// The server's side of one world's topic contract (docs/dds.md) as an
// interface: what a served world publishes and what it takes. WorldRunner
// speaks it over Cyclone DDS; tests and in-process bridges implement it
// without DDS. Robots and cameras are numbered as in the world's spec.
#pragma once

#include <cstdint>
#include <vector>

#include "sail/protocol/messages.h"

namespace sail::server {

// A command as it arrived, with the writer that sent it: two clients number
// their commands (`seq`) each on its own, so a resend is told apart from
// another client's command by (writer, seq).
struct ReceivedCommand {
  protocol::JointCommandMsg command;
  uint64_t writer = 0;  // the sending DDS writer's instance handle; any fixed id off DDS
};

class WorldTopics {
 public:
  virtual ~WorldTopics() = default;

  // Once, before anything else (latched: late joiners get it too).
  virtual void PublishDescription(const protocol::WorldDescriptionMsg& msg) = 0;
  virtual void PublishClock(const protocol::ClockMsg& msg) = 0;
  virtual void PublishObjects(const protocol::ObjectStatesMsg& msg) = 0;
  virtual void PublishStatus(const protocol::EpisodeStatusMsg& msg) = 0;
  virtual void PublishRobotState(int robot, const protocol::RobotStateMsg& msg) = 0;
  // `depth` is null when the world publishes no depth stream.
  virtual void PublishFrame(int camera, const protocol::ImageMsg& image,
                            const protocol::ImageMsg* depth,
                            const protocol::CameraInfoMsg& info) = 0;

  // Append what arrived since the last call (oldest first).
  virtual void TakeControl(std::vector<protocol::EpisodeControlMsg>* out) = 0;
  virtual void TakeCommands(int robot, std::vector<ReceivedCommand>* out) = 0;

  // Block until a command or a control request may have arrived, or
  // timeout_s (>= 0) passed. Returning early is allowed: the caller looks.
  virtual void WaitForInput(double timeout_s) = 0;
  // The same for control requests only (between episodes).
  virtual void WaitForControl(double timeout_s) = 0;
};

}  // namespace sail::server
