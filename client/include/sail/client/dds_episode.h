// A served world driven over the topic contract (docs/dds.md): the episode
// is reset and started through EpisodeControl, every control period each
// arm's state is read, the operational-space controller runs here in the
// client, and the torques go back as JointCommands; object poses come from
// the ObjectStates topic and success from EpisodeStatus, judged by the
// server. Against a lockstep server a rollout is as deterministic as one in
// process (with --object-rate-hz at the control rate, the policy sees the
// same object poses); against a real-time server or a hardware bridge the
// same code runs in real time.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "sail/client/dds_camera.h"
#include "sail/client/dds_robot.h"
#include "sail/client/robot_episode.h"
#include "sail/controller/osc.h"
#include "sail/protocol/dds.h"
#include "sail/robots/robot_model.h"
#include "sail/worlds/world_spec.h"

namespace sail::client {

struct DdsEpisodeConfig {
  double connect_timeout_s = 10.0;  // for the server to appear
  // When set, waiting for the server stops early once this answers false
  // (e.g. a server process this client started has exited): a caller that
  // owns the server can give a slow start a long timeout without waiting
  // it out for a server that died.
  std::function<bool()> server_alive;
  double state_timeout_s = 10.0;  // no new state for this long: the server is gone
  // How long to wait for the object poses of a state's tick (they are sent
  // first, best effort); afterwards the newest ones are used and counted.
  double object_wait_s = 0.05;
  // Who reports on the ClientHealth topic (default: host/pid), and how often
  // in sim time (also once when the episode ends).
  std::string client_name;
  double health_period_s = 0.5;
  // The robots of the world this client drives, by name (empty: every
  // robot). The server's watchdog holds the others.
  std::vector<std::string> robots;
  // The controllers' limits (torque rate and the like).
  controller::OscLimits limits;
  // Cameras whose frames this client receives; their age on arrival and
  // drops go into the health report (ClientHealth).
  std::vector<std::string> cameras;
};

class DdsEpisode : public RobotEpisode {
 public:
  // `spec` is the served world's file (robots, bases, objects, timing): the
  // client needs the robot models and base poses for its controllers.
  // Throws sail::Error when the world's robots cannot be loaded.
  DdsEpisode(const protocol::Participant& participant, worlds::WorldSpec spec,
             const controller::OscGains& gains, DdsEpisodeConfig config = {});
  ~DdsEpisode() override;

  // Resets (with the seed) and starts the served episode; waits for every
  // arm's first state. Throws sail::Error when the server does not answer.
  void Reset(uint64_t seed) override;
  // Joins the episode the server is running, without a reset: waits for
  // every arm's next state. Throws sail::Error when no server answers or no
  // episode is running.
  void Join();
  void set_gains(const controller::OscGains& gains) override;
  // Answers the current state of every arm, then waits for the next one.
  void Step(const std::vector<ControlTarget>& targets) override;

  worlds::DemoObservation Observe() const override;
  ObservationValues ObserveValues(const ObservationValues* previous) const override;

  std::string world_name() const override { return spec_.name; }
  int num_arms() const override { return static_cast<int>(robots_.size()); }
  double control_dt_s() const override;
  double time_s() const override;
  double gripper_open_m(int arm) const override;
  bool done() const override { return done_; }
  bool success() const override { return status_.success; }
  void RecordInference(double wall_s) override { inference_.Add(wall_s); }
  // Whether the server was ever heard from (a state of every arm arrived).
  bool connected() const { return connected_; }
  // What this client experienced, as it publishes it on ClientHealth:
  // every arm's state stream and the policy's inference time.
  protocol::ClientHealthMsg health() const;
  // The server's view of this episode's streams (EpisodeStatus.streams).
  const std::vector<protocol::StreamHealthMsg>& server_streams() const { return status_.streams; }
  const std::vector<double>& max_tracking_error_m() const override { return max_error_m_; }

  // States answered, and states whose object poses arrived late or never.
  long long steps() const { return steps_; }
  long long late_object_states() const { return late_objects_; }
  // Stops the served episode (safe stop of the robots).
  void Stop();
  // Publishes the health report now (Step does every health_period_s and
  // when the episode ends).
  void ReportHealth() { PublishHealth(); }

  // Arm i's robot name, model and state stream as this client saw it.
  const std::string& robot_name(int arm) const;
  const robots::RobotModel& model(int arm) const;
  StateStreamStats stream_stats(int arm) const;
  // Camera k of DdsEpisodeConfig::cameras.
  const DdsCamera& camera(size_t k) const { return *cameras_.at(k); }
  // The newest EpisodeStatus the server published, waiting up to timeout_s.
  bool LatestStatus(protocol::EpisodeStatusMsg* status, double timeout_s);

 private:
  struct Arm;
  void Connect();
  void CheckDescription(double wait_s);  // waits up to wait_s for one
  void ForgetOtherEpisodes();
  void BeginEpisode();
  bool ReadStates();
  void ReadObjects(int64_t tick);
  void CheckStatus();
  void PublishHealth();

  worlds::WorldSpec spec_;
  int domain_id_;
  controller::OscGains gains_;
  DdsEpisodeConfig config_;
  client::EpisodeClient episode_;
  std::vector<std::unique_ptr<Arm>> robots_;
  std::vector<std::unique_ptr<DdsCamera>> cameras_;
  protocol::Subscriber<protocol::ObjectStatesMsg> objects_sub_;
  protocol::Subscriber<protocol::WorldDescriptionMsg> description_sub_;
  std::vector<protocol::ObjectStatesMsg> objects_inbox_;
  protocol::ObjectStatesMsg objects_;
  protocol::EpisodeStatusMsg status_;
  protocol::Publisher<protocol::ClientHealthMsg> health_pub_;
  LatencyStats inference_;
  double last_health_s_ = -1e9;
  double served_timeout_s_ = -1.0;  // the server's watchdog, from its description
  bool connected_ = false, done_ = false;
  long long steps_ = 0, late_objects_ = 0;
  std::vector<double> max_error_m_;
};

}  // namespace sail::client
