// Serves one world over Cyclone DDS on its own thread: a ServedWorld
// (served_world.h: the tick and its phases) behind the DDS topics of the
// contract (docs/dds.md), ticked until Stop().
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "sail/protocol/dds.h"
#include "sail/server/served_world.h"

namespace sail::server {

class WorldRunner {
 public:
  WorldRunner(worlds::WorldSpec spec, const protocol::Participant& participant,
              const RunnerConfig& config);
  ~WorldRunner();  // stops the thread
  WorldRunner(const WorldRunner&) = delete;
  WorldRunner& operator=(const WorldRunner&) = delete;

  void Start();  // launches the thread
  void Stop();   // asks it to end and joins

  // Records round trips of the next `capacity` control ticks (call before Start).
  void RecordRoundTrips(size_t capacity);
  const RoundTripLog& round_trips() const { return round_trips_; }

  const std::string& name() const { return name_; }
  const RunnerStats& stats() const { return stats_; }

 private:
  std::string name_;
  RunnerStats stats_;
  RoundTripLog round_trips_;
  std::unique_ptr<WorldTopics> topics_;
  std::unique_ptr<ServedWorld> served_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace sail::server
