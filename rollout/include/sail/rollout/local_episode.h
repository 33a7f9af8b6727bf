// Episodes run inside one process: a SimWorld stepped in lockstep with one
// operational-space controller per arm, no DDS in between. This is how
// demonstrations are collected and replayed quickly and deterministically;
// the same controller and target types as the DDS client are used, so the
// robot behaves as it does over the topic contract with zero latency.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "sail/client/control_target.h"
#include "sail/client/robot_episode.h"
#include "sail/controller/osc.h"
#include "sail/server/sim_world.h"
#include "sail/worlds/demonstrator.h"

namespace sail::rollout {

class LocalEpisode : public client::RobotEpisode {
 public:
  // Every arm gets an OSC with `gains`, its posture at the robot's initial
  // configuration. Throws sail::Error for worlds that cannot be built.
  LocalEpisode(worlds::WorldSpec spec, const controller::OscGains& gains);
  ~LocalEpisode() override;

  // Resets the world from `seed` and the controllers.
  void Reset(uint64_t seed) override;
  // One control period (physics.control_period_ticks ticks): arm i tracks
  // targets[i] (world frame). A period in which the episode ends stops at
  // that tick, as a served world does, unless run_past_end. Precondition:
  // one target per arm.
  void Step(const std::vector<client::ControlTarget>& targets) override;

  // What an operator sees now (tool poses, gripper widths, object poses).
  worlds::DemoObservation Observe() const override;
  client::ObservationValues ObserveValues(const client::ObservationValues* previous) const override;

  void set_gains(const controller::OscGains& gains) override;
  // Whole control periods after the episode has ended (a demo recorded past
  // its success keeps the 20 Hz sample clock) instead of stopping at the tick
  // that ended it. Off by default.
  void set_run_past_end(bool on) { run_past_end_ = on; }
  bool run_past_end() const { return run_past_end_; }
  server::SimWorld& world() { return *world_; }
  const server::SimWorld& world() const { return *world_; }
  std::string world_name() const override { return world_->name(); }
  int num_arms() const override { return world_->num_robots(); }
  double control_dt_s() const override;
  double time_s() const override { return world_->time_s(); }
  double gripper_open_m(int arm) const override;
  bool done() const override { return world_->status().done(); }
  bool success() const override { return world_->status().success; }
  // Largest tracking error (position, m) seen since the reset, per arm.
  const std::vector<double>& max_tracking_error_m() const override { return max_error_m_; }
  bool in_process() const override { return true; }

 private:
  void BuildControllers();
  std::unique_ptr<server::SimWorld> world_;
  controller::OscGains gains_;
  std::vector<std::unique_ptr<controller::OperationalSpaceController>> osc_;
  std::vector<double> max_error_m_;
  bool run_past_end_ = false;
};

}  // namespace sail::rollout
