#include "sail/client/dds_robot.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <thread>

#include "sail/common/check.h"
#include "sail/protocol/topics.h"

namespace sail::client {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

}  // namespace

Eigen::VectorXd ToVector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

Eigen::Isometry3d ToolPose(const protocol::RobotStateMsg& s) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = Eigen::Vector3d(s.ee_position_m[0], s.ee_position_m[1], s.ee_position_m[2]);
  p.linear() = Eigen::Quaterniond(s.ee_orientation_xyzw[3], s.ee_orientation_xyzw[0],
                                  s.ee_orientation_xyzw[1], s.ee_orientation_xyzw[2])
                   .toRotationMatrix();
  return p;
}

protocol::JointCommandMsg ToJointCommand(const ArmCommand& command, int64_t tick, double stamp_s) {
  protocol::JointCommandMsg c;
  c.tick = tick;
  c.stamp_s = stamp_s;
  c.tau_nm.assign(command.tau_nm.data(), command.tau_nm.data() + command.tau_nm.size());
  c.gripper_width_m = command.gripper.width_m;
  c.gripper_speed_m_s = command.gripper.speed_m_s;
  c.gripper_force_n = command.gripper.force_n;
  return c;
}

DdsRobot::DdsRobot(const protocol::Participant& p, const std::string& world,
                   const std::string& robot)
    : robot_(robot),
      state_sub_(p, protocol::topics::RobotState(world, robot), protocol::Qos::kSensor),
      command_pub_(p, protocol::topics::JointCommand(world, robot), protocol::Qos::kReliable) {}

bool DdsRobot::Connect(double timeout_s) {
  const auto start = Clock::now();
  protocol::RobotStateMsg s;
  while (Since(start) < timeout_s) {
    // Any state counts, also one heard before the server's command reader
    // was discovered: an idle server repeats its last state (the same
    // tick), which read() does not return twice.
    read(&s, 0.05);
    if (have_state_ && command_pub_.matched() > 0) {
      last_read_tick_ = -1;  // the first read after connecting returns this state
      return true;
    }
  }
  return false;
}

bool DdsRobot::Connect(double timeout_s, const std::function<bool()>& alive) {
  if (!alive) return Connect(timeout_s);
  // Short waits while the server lives, up to the timeout.
  constexpr double kSlice_s = 0.25;
  for (double waited_s = 0.0; waited_s < timeout_s; waited_s += kSlice_s) {
    if (Connect(std::min(kSlice_s, timeout_s - waited_s))) return true;
    if (!alive()) return false;
  }
  return false;
}

bool DdsRobot::read(protocol::RobotStateMsg* state, double timeout_s) {
  const auto start = Clock::now();
  do {
    inbox_.clear();
    state_sub_.Take(&inbox_);
    for (auto& s : inbox_) {
      if (s.episode < min_episode_) continue;  // from before the last reset
      Observe(s);
      latest_ = std::move(s);
      have_state_ = true;
    }
    if (have_state_ && latest_.tick != last_read_tick_) {
      last_read_tick_ = latest_.tick;
      *state = latest_;
      return true;
    }
    if (Since(start) >= timeout_s) break;
    state_sub_.Wait(std::max(0.0, timeout_s - Since(start)));
  } while (true);
  if (have_state_) *state = latest_;
  return false;
}

void DdsRobot::write(protocol::JointCommandMsg command) {
  command.robot = robot_;
  command.seq = ++seq_;
  command_pub_.Publish(command);
  last_command_ = std::move(command);
}

bool DdsRobot::Peek(protocol::RobotStateMsg* state, double timeout_s) {
  const int64_t last = last_read_tick_;
  const bool got = read(state, timeout_s);
  last_read_tick_ = last;
  return got || have_state_;
}

void DdsRobot::Observe(const protocol::RobotStateMsg& s) {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  if (s.tick <= seen_tick_) return;  // a re-sent or idle repeat
  const auto now = Clock::now();
  if (seen_tick_ >= 0) {
    inter_arrival_.Add(std::chrono::duration<double>(now - last_arrival_).count());
    // The control period is the smallest step seen; longer steps skipped ticks.
    const int64_t step = s.tick - seen_tick_;
    if (period_ticks_ == 0 || step < period_ticks_) period_ticks_ = step;
    if (step > period_ticks_) missed_ += static_cast<uint64_t>(step / period_ticks_ - 1);
    if (s.stamp_s == seen_stamp_s_) ++stale_;
  }
  if (tick_period_s_ > 0) age_.Add(static_cast<double>(s.tick) * tick_period_s_ - s.stamp_s);
  ++states_;
  seen_tick_ = s.tick;
  seen_stamp_s_ = s.stamp_s;
  last_arrival_ = now;
}

StateStreamStats DdsRobot::stream_stats() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  StateStreamStats st;
  st.inter_arrival = inter_arrival_.Summary();
  st.age = age_.Summary();
  st.states = states_;
  st.ticks_missed = missed_;
  st.stale = stale_;
  return st;
}

int64_t DdsRobot::newest_tick() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  return seen_tick_;
}

std::vector<protocol::StreamHealthMsg> DdsRobot::stream_health() const {
  const StateStreamStats st = stream_stats();
  protocol::StreamHealthMsg age = protocol::ToStreamHealth(robot_ + "/state", st.age);
  age.samples = st.states;
  age.dropped = st.ticks_missed + st.stale;
  protocol::StreamHealthMsg gaps =
      protocol::ToStreamHealth(robot_ + "/state_interarrival", st.inter_arrival);
  gaps.dropped = st.ticks_missed;
  return {age, gaps};
}

void DdsRobot::SetEpisode(uint32_t episode) {
  if (episode == min_episode_) return;
  std::lock_guard<std::mutex> lock(stats_mutex_);
  inter_arrival_.Clear();
  age_.Clear();
  seen_tick_ = -1;
  period_ticks_ = 0;
  seen_stamp_s_ = -1.0;
  states_ = missed_ = stale_ = 0;
  min_episode_ = episode;
  if (have_state_ && latest_.episode < episode) have_state_ = false;
  last_read_tick_ = -1;
}

void DdsRobot::RepeatLast() {
  if (seq_ > 0) command_pub_.Publish(last_command_);
}

std::string DefaultClientName() {
  char host[256] = {0};
  if (::gethostname(host, sizeof(host) - 1) != 0) std::snprintf(host, sizeof(host), "unknown");
  return std::string(host) + "/" + std::to_string(::getpid());
}

EpisodeClient::EpisodeClient(const protocol::Participant& p, const std::string& world)
    : world_(world),
      control_pub_(p, protocol::topics::EpisodeControl(world), protocol::Qos::kReliable),
      status_sub_(p, protocol::topics::EpisodeStatus(world), protocol::Qos::kLatched) {
  // Request ids start at a random point so two clients of one world (or a
  // restarted client) are not confused with each other's answers.
  next_request_ = std::random_device{}() * 1000ull;
}

bool EpisodeClient::Latest(protocol::EpisodeStatusMsg* status, double timeout_s) {
  const auto start = Clock::now();
  do {
    inbox_.clear();
    if (status_sub_.Take(&inbox_) > 0) {
      latest_ = inbox_.back();
      have_status_ = true;
    }
    if (have_status_ || Since(start) >= timeout_s) break;
    status_sub_.Wait(std::max(0.0, timeout_s - Since(start)));
  } while (true);
  if (have_status_) *status = latest_;
  return have_status_;
}

protocol::EpisodeStatusMsg EpisodeClient::Request(protocol::EpisodeAction action, uint64_t seed,
                                                  double timeout_s) {
  const auto start = Clock::now();
  // Wait for the server to be discovered, so the request is not lost.
  while (control_pub_.matched() == 0) {
    SAIL_THROW_UNLESS(Since(start) < timeout_s,
                      "world '" << world_ << "': no server answers on the episode topics");
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  protocol::EpisodeControlMsg c;
  c.request_id = ++next_request_;
  c.action = action;
  c.seed = seed;
  control_pub_.Publish(c);
  while (Since(start) < timeout_s) {
    inbox_.clear();
    status_sub_.Take(&inbox_);
    for (const auto& s : inbox_) {
      latest_ = s;
      have_status_ = true;
      if (s.last_request_id == c.request_id) return s;
    }
    status_sub_.Wait(0.05);
  }
  SAIL_THROW("world '" << world_ << "': the server did not answer episode request " << c.request_id
                       << " within " << timeout_s << " s");
}

protocol::EpisodeStatusMsg EpisodeClient::Reset(uint64_t seed, double timeout_s) {
  return Request(protocol::EpisodeAction::kReset, seed, timeout_s);
}
protocol::EpisodeStatusMsg EpisodeClient::Start(double timeout_s) {
  return Request(protocol::EpisodeAction::kStart, 0, timeout_s);
}
protocol::EpisodeStatusMsg EpisodeClient::Stop(double timeout_s) {
  return Request(protocol::EpisodeAction::kStop, 0, timeout_s);
}

}  // namespace sail::client
