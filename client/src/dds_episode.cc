#include "sail/client/dds_episode.h"

#include <algorithm>
#include <chrono>
#include <sstream>
#include <thread>

#include <Eigen/Geometry>

#include "sail/common/check.h"
#include "sail/common/strings.h"
#include "sail/protocol/topics.h"
#include "sail/robots/robot_description.h"

namespace sail::client {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

bool Ended(const protocol::EpisodeStatusMsg& s) {
  return s.state == protocol::EpisodeState::kSucceeded ||
         s.state == protocol::EpisodeState::kTimedOut;
}

}  // namespace

// One served arm: its topics, model, controller and newest state.
struct DdsEpisode::Arm {
  Arm(const protocol::Participant& p, const worlds::WorldSpec& world, const worlds::RobotSpec& spec)
      : robot(p, world.name, spec.name),
        description(robots::LoadRobotDescription(spec.robot)),
        model(robots::RobotModel::FromDescription(description)),
        base(spec.base_pose) {
    model.SetGravity(worlds::GravityInBase(world, spec));
  }
  DdsRobot robot;
  robots::RobotDescription description;
  robots::RobotModel model;
  Eigen::Isometry3d base;
  std::unique_ptr<controller::OperationalSpaceController> osc;
  protocol::RobotStateMsg state;
  bool commanded = false;  // a state of this episode showed our commands acting
};

DdsEpisode::DdsEpisode(const protocol::Participant& p, worlds::WorldSpec spec,
                       const controller::OscGains& gains, DdsEpisodeConfig config)
    : spec_(std::move(spec)),
      domain_id_(p.domain_id()),
      gains_(gains),
      config_(config),
      episode_(p, spec_.name),
      objects_sub_(p, protocol::topics::ObjectStates(spec_.name), protocol::Qos::kSensor),
      description_sub_(p, protocol::topics::WorldDescription(spec_.name), protocol::Qos::kLatched),
      health_pub_(p, protocol::topics::ClientHealth(spec_.name), protocol::Qos::kLatchedPerWriter) {
  SAIL_THROW_UNLESS(!spec_.robots.empty(),
                    "dds episode: world '" << spec_.name << "' has no robot");
  if (config_.client_name.empty()) config_.client_name = DefaultClientName();
  for (const std::string& name : config_.robots)
    SAIL_THROW_UNLESS(worlds::FindRobot(spec_, name),
                      "dds episode: world '" << spec_.name << "' has no robot '" << name
                                             << "' (it has: " << worlds::RobotNames(spec_) << ")");
  for (const auto& r : spec_.robots) {
    if (!config_.robots.empty() &&
        std::find(config_.robots.begin(), config_.robots.end(), r.name) == config_.robots.end())
      continue;
    robots_.push_back(std::make_unique<Arm>(p, spec_, r));
    robots_.back()->robot.set_tick_period_s(spec_.physics.dt_s);
  }
  for (const std::string& c : config_.cameras) {
    const worlds::CameraSpec* camera = worlds::FindCamera(spec_, c);
    SAIL_THROW_UNLESS(camera, "dds episode: world '" << spec_.name << "' has no camera '" << c
                                                     << "' (it has: " << worlds::CameraNames(spec_)
                                                     << ")");
    cameras_.push_back(
        std::make_unique<DdsCamera>(p, spec_.name, c, camera->width_px, camera->height_px, 4));
  }
  max_error_m_.assign(robots_.size(), 0.0);
}

DdsEpisode::~DdsEpisode() = default;

// The server must be there: every arm's state arrives (once; between
// episodes the server repeats the last state, which is not a new one).
void DdsEpisode::Connect() {
  for (auto& a : robots_)
    SAIL_THROW_UNLESS(
        connected_ || a->robot.Connect(config_.connect_timeout_s, config_.server_alive),
        "dds episode: no state from robot '"
            << a->robot.robot() << "' of world '" << spec_.name << "' within "
            << config_.connect_timeout_s << " s (is the server running, on DDS domain "
            << domain_id_ << ", serving this world? discovery found " << a->robot.command_readers()
            << " reader(s) of our commands; " << (a->robot.heard() ? "an old state" : "no state")
            << " arrived)");
  // The description is latched and published before the first state: wait
  // for it on the first connection; later, check one that a restarted
  // server published, without waiting.
  CheckDescription(connected_ ? 0.0 : 0.5);
  connected_ = true;
}

// The served world must be the one this client models: same clock, same
// gravity, and each of our robots with the same joints, effort limits,
// gripper limits and base (the server rejects a command beyond its limits,
// and this client keeps to its own). A server (or bridge) that publishes no
// description is taken at its word. Each description is checked once: the
// reader takes it.
void DdsEpisode::CheckDescription(double wait_s) {
  std::vector<protocol::WorldDescriptionMsg> got;
  const auto start = Clock::now();
  description_sub_.Take(&got);
  while (got.empty() && Since(start) < wait_s) {
    description_sub_.Wait(wait_s - Since(start));
    description_sub_.Take(&got);
  }
  if (got.empty()) return;
  const protocol::WorldDescriptionMsg& d = got.back();
  served_timeout_s_ = d.command_timeout_s;
  const std::string here = spec_.file.empty() ? "the built-in '" + spec_.name + "'" : spec_.file;
  auto differs = [&](const std::string& what, const auto& served, const auto& ours) {
    std::ostringstream m;
    m << "dds episode: the served world '" << spec_.name << "' differs from this client's (" << here
      << "): " << what << " is " << served << " there, " << ours
      << " here; give the client the world file the server loaded";
    return m.str();
  };
  SAIL_THROW_UNLESS(d.physics_dt_s == spec_.physics.dt_s,
                    differs("physics_dt_s", d.physics_dt_s, spec_.physics.dt_s));
  SAIL_THROW_UNLESS(
      d.control_period_ticks == spec_.physics.control_period_ticks,
      differs("control_period_ticks", d.control_period_ticks, spec_.physics.control_period_ticks));
  const Eigen::Vector3d g(d.gravity_m_s2[0], d.gravity_m_s2[1], d.gravity_m_s2[2]);
  SAIL_THROW_UNLESS((g - spec_.physics.gravity_m_s2).norm() < 1e-9,
                    differs("gravity_m_s2", g.transpose(), spec_.physics.gravity_m_s2.transpose()));
  for (const auto& a : robots_) {
    const std::string& name = a->robot.robot();
    const auto r =
        std::find_if(d.robots.begin(), d.robots.end(),
                     [&](const protocol::RobotDescriptionMsg& m) { return m.robot == name; });
    SAIL_THROW_UNLESS(r != d.robots.end(), differs("robot '" + name + "'", "absent", "present"));
    std::vector<std::string> joints;
    for (const auto& j : r->joints) joints.push_back(j.name);
    SAIL_THROW_UNLESS(joints == a->model.joint_names(),
                      differs("the joints of robot '" + name + "'", sail::Join(joints),
                              sail::Join(a->model.joint_names())));
    const Eigen::VectorXd& effort_nm = a->model.limits().effort_nm;
    for (size_t j = 0; j < r->joints.size(); ++j)
      SAIL_THROW_UNLESS(r->joints[j].effort_nm == effort_nm[static_cast<Eigen::Index>(j)],
                        differs("the effort limit of joint '" + r->joints[j].name + "'",
                                r->joints[j].effort_nm, effort_nm[static_cast<Eigen::Index>(j)]));
    const robots::GripperDescription& hand = a->description.gripper;
    SAIL_THROW_UNLESS(r->gripper_max_width_m == hand.max_width_m,
                      differs("the gripper's max width of robot '" + name + "'",
                              r->gripper_max_width_m, hand.max_width_m));
    SAIL_THROW_UNLESS(r->gripper_max_force_n == hand.max_force_n,
                      differs("the gripper's max force of robot '" + name + "'",
                              r->gripper_max_force_n, hand.max_force_n));
    SAIL_THROW_UNLESS(r->gripper_max_speed_m_s == hand.max_speed_m_s,
                      differs("the gripper's max speed of robot '" + name + "'",
                              r->gripper_max_speed_m_s, hand.max_speed_m_s));
    const Eigen::Vector3d base(r->base_position_m[0], r->base_position_m[1], r->base_position_m[2]);
    SAIL_THROW_UNLESS((base - a->base.translation()).norm() < 1e-9,
                      differs("the base position of robot '" + name + "'", base.transpose(),
                              a->base.translation().transpose()));
  }
}

// From now on only states, frames and object poses of status_.episode count.
void DdsEpisode::ForgetOtherEpisodes() {
  for (auto& a : robots_) {
    a->robot.SetEpisode(status_.episode);
    a->commanded = false;
  }
  for (auto& c : cameras_) c->SetEpisode(status_.episode);
  objects_inbox_.clear();
  objects_sub_.Take(&objects_inbox_);
  objects_ = protocol::ObjectStatesMsg{};
  objects_.tick = -1;
}

void DdsEpisode::Reset(uint64_t seed) {
  Connect();
  status_ = episode_.Reset(seed);
  ForgetOtherEpisodes();
  status_ = episode_.Start();
  SAIL_THROW_UNLESS(status_.state == protocol::EpisodeState::kRunning,
                    "dds episode: world '" << spec_.name << "' did not start: " << status_.message);
  BeginEpisode();
}

void DdsEpisode::Join() {
  Connect();
  protocol::EpisodeStatusMsg s;
  SAIL_THROW_UNLESS(episode_.Latest(&s, config_.connect_timeout_s),
                    "dds episode: world '" << spec_.name << "' published no episode status within "
                                           << config_.connect_timeout_s << " s");
  SAIL_THROW_UNLESS(s.state == protocol::EpisodeState::kRunning,
                    "dds episode: no running episode of world '"
                        << spec_.name << "' to join (episode " << s.episode << " is "
                        << protocol::ToString(s.state) << "); reset and start one instead");
  status_ = s;
  ForgetOtherEpisodes();
  BeginEpisode();
}

// The first states of a running episode, and controllers that start from
// its first posture, as in process.
void DdsEpisode::BeginEpisode() {
  inference_.Clear();
  last_health_s_ = -1e9;
  done_ = false;
  steps_ = late_objects_ = 0;
  max_error_m_.assign(robots_.size(), 0.0);
  SAIL_THROW_UNLESS(ReadStates(),
                    "dds episode: world '" << spec_.name << "' ended before its first state");
  for (auto& a : robots_)
    a->osc = std::make_unique<controller::OperationalSpaceController>(
        a->model, gains_, config_.limits, ToVector(a->state.q_rad));
}

void DdsEpisode::set_gains(const controller::OscGains& gains) {
  gains_ = gains;
  for (auto& a : robots_)
    if (a->osc) a->osc->set_gains(gains);
}

double DdsEpisode::control_dt_s() const {
  return spec_.physics.dt_s * spec_.physics.control_period_ticks;
}

double DdsEpisode::time_s() const {
  return done_ ? status_.time_s : robots_.front()->state.stamp_s;
}

double DdsEpisode::gripper_open_m(int arm) const {
  return robots_.at(static_cast<size_t>(arm))->description.gripper.max_width_m;
}

void DdsEpisode::CheckStatus() {
  protocol::EpisodeStatusMsg s;
  if (episode_.Latest(&s, 0.0) && s.episode == status_.episode) status_ = s;
  if (Ended(status_)) done_ = true;
}

// The next state of every arm (lockstep: the one for the next control
// tick), then that tick's object poses. False when the episode ended.
bool DdsEpisode::ReadStates() {
  for (auto& a : robots_) {
    const auto start = Clock::now();
    while (!a->robot.read(&a->state, 0.2)) {
      CheckStatus();
      if (done_) return false;
      SAIL_THROW_UNLESS(Since(start) < config_.state_timeout_s,
                        "dds episode: no new state from robot '" << a->robot.robot() << "' for "
                                                                 << config_.state_timeout_s
                                                                 << " s (has the server gone?)");
      a->robot.RepeatLast();  // our command (or its state) may have been lost
    }
    // A robot the server holds is not executing this client's commands,
    // unless the episode just ended (its status follows the states). Before
    // our first command acts it is held too: in real time that may take a
    // few states, so only a hold after commands acted, or one that lasts
    // 0.5 s from the start, is an error.
    if (!a->state.safe_stop) a->commanded = true;
    const bool never_released = !a->commanded && steps_ * control_dt_s() > 0.5;
    if (a->state.safe_stop && steps_ > 0 && (a->commanded || never_released)) {
      const auto held = Clock::now();
      for (CheckStatus(); !done_ && Since(held) < 1.0; CheckStatus())
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      if (done_) return false;
      std::string reason = "commands too late for its watchdog, or refused";
      for (const auto& h : status_.robots)
        if (h.robot == a->robot.robot() && !h.reason.empty()) reason = h.reason;
      std::ostringstream served_timeout;
      if (served_timeout_s_ > 0) served_timeout << served_timeout_s_ << " s, ";
      SAIL_THROW("dds episode: the server holds robot '"
                 << a->robot.robot() << "' in a safe stop at t = " << a->state.stamp_s << " s ("
                 << reason << "; the server holds a robot whose valid commands stop for "
                 << served_timeout.str() << "its --command-timeout-s, docs/dds.md)");
    }
  }
  ReadObjects(robots_.front()->state.tick);
  // Frames are aged against the newest state's tick time.
  for (auto& c : cameras_)
    c->Poll(static_cast<double>(robots_.front()->state.tick) * spec_.physics.dt_s);
  CheckStatus();
  return !done_;
}

// Object poses are published just before the robots' states of a tick;
// wait briefly for that tick's, else keep the newest and count it.
void DdsEpisode::ReadObjects(int64_t tick) {
  // A world without objects, articulations or cloth publishes no object states.
  if (spec_.objects.empty() && spec_.articulations.empty() && spec_.cloths.empty()) return;
  const auto start = Clock::now();
  while (true) {
    objects_inbox_.clear();
    objects_sub_.Take(&objects_inbox_);
    for (auto& o : objects_inbox_)
      if (o.tick <= tick && o.tick >= objects_.tick) objects_ = std::move(o);
    if (objects_.tick == tick) return;  // Reset leaves tick -1 until a sample arrives
    const double left = config_.object_wait_s - Since(start);
    if (left <= 0) break;
    objects_sub_.Wait(left);
  }
  ++late_objects_;
}

void DdsEpisode::Step(const std::vector<ControlTarget>& targets) {
  SAIL_THROW_UNLESS(
      targets.size() == robots_.size(),
      "dds episode: " << targets.size() << " targets for " << robots_.size() << " arm(s)");
  if (done_) return;
  const double dt = control_dt_s();
  for (size_t i = 0; i < robots_.size(); ++i) {
    Arm& a = *robots_[i];
    const ControlTarget& t = targets[i];
    a.robot.write(
        ToJointCommand(ControlStep(*a.osc, a.base, ToVector(a.state.q_rad),
                                   ToVector(a.state.qd_rad_s), t, a.description.gripper, dt),
                       a.state.tick, a.state.stamp_s));
    const Eigen::Vector3d reached(a.state.ee_position_m[0], a.state.ee_position_m[1],
                                  a.state.ee_position_m[2]);
    max_error_m_[i] = std::max(max_error_m_[i], (t.pose.translation() - reached).norm());
  }
  ++steps_;
  ReadStates();
  // What this client experienced, now and then and once at the end.
  if (done_ || time_s() - last_health_s_ >= config_.health_period_s) PublishHealth();
}

protocol::ClientHealthMsg DdsEpisode::health() const {
  protocol::ClientHealthMsg h;
  h.world = spec_.name;
  h.client = config_.client_name;
  h.episode = status_.episode;
  h.time_s = time_s();
  for (const auto& a : robots_)
    for (auto& s : a->robot.stream_health()) h.streams.push_back(std::move(s));
  for (const auto& c : cameras_) h.streams.push_back(c->health());
  // A client that runs a policy reports its inference time.
  const LatencySummary inference = inference_.Summary();
  if (inference.samples > 0) h.streams.push_back(protocol::ToStreamHealth("inference", inference));
  return h;
}

void DdsEpisode::PublishHealth() {
  last_health_s_ = time_s();
  health_pub_.Publish(health());
}

worlds::DemoObservation DdsEpisode::Observe() const {
  worlds::DemoObservation o;
  o.t_s = robots_.front()->state.stamp_s;
  for (const auto& a : robots_) o.arms.push_back({ToolPose(a->state), a->state.gripper_width_m});
  for (const auto& s : objects_.objects) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.translation() = Eigen::Vector3d(s.position_m[0], s.position_m[1], s.position_m[2]);
    p.linear() = Eigen::Quaterniond(s.orientation_xyzw[3], s.orientation_xyzw[0],
                                    s.orientation_xyzw[1], s.orientation_xyzw[2])
                     .toRotationMatrix();
    o.object_names.push_back(s.name);
    o.object_poses.push_back(p);
  }
  for (const auto& j : objects_.joints) {
    o.joint_names.push_back(j.name);
    o.joint_positions.push_back(j.position);
  }
  for (const auto& p : objects_.cloth_points) {
    o.cloth_point_names.push_back(p.name);
    o.cloth_points.emplace_back(p.position_m[0], p.position_m[1], p.position_m[2]);
  }
  for (const auto& m : objects_.marks)
    o.marks.push_back({m.name, Eigen::Vector3d(m.start_m[0], m.start_m[1], m.start_m[2]),
                       Eigen::Vector3d(m.end_m[0], m.end_m[1], m.end_m[2]), m.width_m,
                       m.remaining});
  return o;
}

ObservationValues DdsEpisode::ObserveValues(const ObservationValues* previous) const {
  const worlds::DemoObservation o = Observe();
  std::vector<ArmReading> arms;
  for (size_t i = 0; i < robots_.size(); ++i)
    arms.push_back({o.arms[i].tcp_pose, o.arms[i].gripper_width_m,
                    ToVector(robots_[i]->state.q_rad), ToVector(robots_[i]->state.qd_rad_s)});
  return MakeObservationValues(arms, o, previous);
}

const std::string& DdsEpisode::robot_name(int arm) const {
  return robots_.at(static_cast<size_t>(arm))->robot.robot();
}

const robots::RobotModel& DdsEpisode::model(int arm) const {
  return robots_.at(static_cast<size_t>(arm))->model;
}

StateStreamStats DdsEpisode::stream_stats(int arm) const {
  return robots_.at(static_cast<size_t>(arm))->robot.stream_stats();
}

bool DdsEpisode::LatestStatus(protocol::EpisodeStatusMsg* status, double timeout_s) {
  return episode_.Latest(status, timeout_s);
}

void DdsEpisode::Stop() {
  if (!done_) status_ = episode_.Stop();
}

}  // namespace sail::client
