#include "sail/rollout/local_episode.h"

#include "sail/common/check.h"
#include "sail/rollout/demos.h"

namespace sail::rollout {

LocalEpisode::LocalEpisode(worlds::WorldSpec spec, const controller::OscGains& gains)
    : world_(std::make_unique<server::SimWorld>(std::move(spec))), gains_(gains) {
  BuildControllers();
}

// A reset rebuilds the robots (and their models), so the controllers follow.
void LocalEpisode::BuildControllers() {
  osc_.clear();
  for (int i = 0; i < world_->num_robots(); ++i) {
    const server::SimRobot& r = world_->robot(i);
    osc_.push_back(std::make_unique<controller::OperationalSpaceController>(
        r.model(), gains_, controller::OscLimits{}, r.State().q_rad));
  }
  max_error_m_.assign(static_cast<size_t>(world_->num_robots()), 0.0);
}

LocalEpisode::~LocalEpisode() = default;

void LocalEpisode::Reset(uint64_t seed) {
  world_->Reset(seed);
  BuildControllers();
}

void LocalEpisode::set_gains(const controller::OscGains& gains) {
  gains_ = gains;
  for (auto& c : osc_) c->set_gains(gains);
}

double LocalEpisode::control_dt_s() const {
  return world_->dt_s() * world_->spec().physics.control_period_ticks;
}

void LocalEpisode::Step(const std::vector<client::ControlTarget>& targets) {
  SAIL_THROW_UNLESS(
      static_cast<int>(targets.size()) == num_arms(),
      "local episode: " << targets.size() << " targets for " << num_arms() << " arm(s)");
  const double dt = control_dt_s();
  for (int i = 0; i < num_arms(); ++i) {
    server::SimRobot& robot = world_->robot(i);
    const server::RobotState s = robot.State();
    const Eigen::Isometry3d& base = world_->spec().robots[static_cast<size_t>(i)].base_pose;
    const client::ControlTarget& t = targets[static_cast<size_t>(i)];
    const client::ArmCommand a =
        client::ControlStep(*osc_[static_cast<size_t>(i)], base, s.q_rad, s.qd_rad_s, t,
                            robot.description().gripper, dt);
    server::RobotCommand c;
    c.tau_nm = a.tau_nm;
    c.gripper = {a.gripper.width_m, a.gripper.speed_m_s, a.gripper.force_n};
    const server::CommandCheck check = robot.SetCommand(c);
    SAIL_THROW_UNLESS(check.accepted, "local episode: arm "
                                          << robot.name()
                                          << " rejected a command: " << check.reason);
    double& worst = max_error_m_[static_cast<size_t>(i)];
    worst = std::max(worst, (t.pose.translation() - s.ee_pose.translation()).norm());
  }
  // Physics: the period's ticks, stopping at the tick that ends the episode
  // (success or time limit), where a served world stops and holds its robots,
  // so an episode lasts as long here as over DDS.
  for (int k = 0; k < world_->spec().physics.control_period_ticks; ++k) {
    world_->Step();
    if (!run_past_end_ && done()) break;
  }
}

client::ObservationValues LocalEpisode::ObserveValues(
    const client::ObservationValues* previous) const {
  return rollout::ObserveValues(*world_, previous);
}

double LocalEpisode::gripper_open_m(int arm) const {
  return world_->robot(arm).description().gripper.max_width_m;
}

worlds::DemoObservation LocalEpisode::Observe() const { return ObserveScene(*world_); }

}  // namespace sail::rollout
