#include "operator_script.h"

#include <algorithm>
#include <cmath>

#include "sail/common/check.h"
#include "sail/common/strings.h"

namespace sail::worlds {

double MinimumJerk(double tau) {
  const double t = std::clamp(tau, 0.0, 1.0);
  return t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
}

Eigen::Isometry3d TopDownPose(const Eigen::Vector3d& position_m, double yaw_rad) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = position_m;
  p.linear() = (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return p;
}

const Eigen::Isometry3d& DemoObservation::Object(const std::string& name) const {
  for (size_t i = 0; i < object_names.size(); ++i)
    if (object_names[i] == name) return object_poses[i];
  SAIL_THROW("demonstrator: no object '"
             << name << "' in the scene (objects: " << Join(object_names) << ")");
}

double DemoObservation::Joint(const std::string& name) const {
  for (size_t i = 0; i < joint_names.size() && i < joint_positions.size(); ++i)
    if (joint_names[i] == name) return joint_positions[i];
  SAIL_THROW("demonstrator: no articulated joint '"
             << name << "' in the scene (joints: "
             << (joint_names.empty() ? std::string("none") : Join(joint_names)) << ")");
}

const Eigen::Vector3d& DemoObservation::ClothPoint(const std::string& name) const {
  for (size_t i = 0; i < cloth_point_names.size() && i < cloth_points.size(); ++i)
    if (cloth_point_names[i] == name) return cloth_points[i];
  SAIL_THROW("demonstrator: no cloth point '"
             << name << "' in the scene (cloth points: "
             << (cloth_point_names.empty() ? std::string("none") : Join(cloth_point_names)) << ")");
}

const MarkObservation& DemoObservation::Mark(const std::string& name) const {
  std::vector<std::string> names;
  for (const MarkObservation& m : marks) {
    if (m.name == name) return m;
    names.push_back(m.name);
  }
  SAIL_THROW("demonstrator: no marks '" << name << "' in the scene (marks: "
                                        << (names.empty() ? std::string("none") : Join(names))
                                        << ")");
}

namespace detail {
namespace {

// Segment speeds before the operator's scale: m/s and rad/s.
struct PaceSpeeds {
  double linear_m_s, angular_rad_s;
};
PaceSpeeds SpeedsOf(Pace pace) {
  switch (pace) {
    case Pace::kTransport:
      return {0.25, 1.2};
    case Pace::kApproach:
      return {0.12, 0.8};
    case Pace::kFine:
      return {0.04, 0.4};
  }
  return {0.1, 0.5};
}

}  // namespace

// ------------------------------------------------------------ building

void ArmScript::Move(PoseFn target, Pace pace) {
  Step s = Make(Step::Kind::kMove);
  s.target = std::move(target);
  s.pace = pace;
  steps_.push_back(std::move(s));
}

ArmScript::PoseFn Above(ArmScript::PoseFn pose, double dz_m) {
  return [pose = std::move(pose), dz_m](const DemoObservation& o) {
    Eigen::Isometry3d p = pose(o);
    p.translation().z() += dz_m;
    return p;
  };
}

void ArmScript::Approach(PoseFn target, double hover_m) {
  const PoseFn above = Above(target, hover_m);
  if (rng_->Chance(style_->correction_probability)) {
    // Aim a little off first, notice, then correct.
    const double angle = rng_->Uniform(-M_PI, M_PI);
    const Eigen::Vector3d miss = style_->correction_m * rng_->Uniform(0.6, 1.2) *
                                 Eigen::Vector3d(std::cos(angle), std::sin(angle), 0.0);
    Move(
        [above, miss](const DemoObservation& o) {
          Eigen::Isometry3d t = above(o);
          t.translation() += miss;
          return t;
        },
        Pace::kApproach);
    Pause(rng_->Uniform(0.15, 0.35));
    Move(above, Pace::kFine);
  } else {
    Move(above, Pace::kApproach);
  }
  Move(std::move(target), Pace::kFine);
}

void ArmScript::Grip(double width_m, double force_n) {
  Step s = Make(Step::Kind::kGrip);
  s.a = width_m;
  s.b = force_n;
  steps_.push_back(std::move(s));
}

void ArmScript::Pause(double duration_s) {
  Step s = Make(Step::Kind::kPause);
  s.a = duration_s;
  steps_.push_back(std::move(s));
}

void ArmScript::MaybePause() { steps_.push_back(Make(Step::Kind::kMaybePause)); }

void ArmScript::Settle(double tol_m, double max_s) {
  Step s = Make(Step::Kind::kSettle);
  s.a = tol_m;
  s.b = max_s;
  steps_.push_back(std::move(s));
}

void ArmScript::Signal(const std::string& flag) {
  Step s = Make(Step::Kind::kSignal);
  s.flag = flag;
  steps_.push_back(std::move(s));
}

void ArmScript::WaitFor(const std::string& flag) {
  Step s = Make(Step::Kind::kWait);
  s.flag = flag;
  steps_.push_back(std::move(s));
}

void ArmScript::Do(Action action) {
  Step s = Make(Step::Kind::kDo);
  s.action = std::move(action);
  steps_.push_back(std::move(s));
}

// ------------------------------------------------------------ running

double ArmScript::Duration(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to, Pace pace) {
  const PaceSpeeds v = SpeedsOf(pace);
  const double d = (to.translation() - from.translation()).norm();
  const double angle = Eigen::AngleAxisd(to.linear() * from.linear().transpose()).angle();
  const double nominal = std::max({0.3, d / v.linear_m_s, angle / v.angular_rad_s});
  return nominal * rng_->Uniform(0.85, 1.15) / (style_->speed_scale * arm_speed_);
}

bool ArmScript::Begin(const Step& step, const DemoObservation& obs) {
  t0_s_ = obs.t_s;
  switch (step.kind) {
    case Step::Kind::kMove:
      from_ = command_.pose;
      to_ = step.target(obs);
      duration_s_ = Duration(from_, to_, step.pace);
      return true;
    case Step::Kind::kGrip:
      width_from_m_ = obs.arms[static_cast<size_t>(arm_)].gripper_width_m;
      command_.gripper_width_m = step.a;
      command_.gripper_force_n = step.b;
      duration_s_ = std::abs(step.a - width_from_m_) / command_.gripper_speed_m_s + 0.35;
      return true;
    case Step::Kind::kPause:
      duration_s_ = step.a;
      return true;
    case Step::Kind::kMaybePause:
      if (!rng_->Chance(style_->pause_probability)) return false;
      duration_s_ = rng_->Uniform(0.1, 0.5);
      return true;
    case Step::Kind::kSettle:
      duration_s_ = step.b;
      return true;
    case Step::Kind::kSignal:
      flags_->insert(step.flag);
      return false;
    case Step::Kind::kWait:
      duration_s_ = 1e9;
      return true;
    case Step::Kind::kDo:
      step.action(obs);
      return false;
  }
  return false;
}

bool ArmScript::Done(const DemoObservation& obs) const {
  const double elapsed = obs.t_s - t0_s_;
  switch (current_.kind) {
    case Step::Kind::kSettle: {
      const double error =
          (obs.arms[static_cast<size_t>(arm_)].tcp_pose.translation() - command_.pose.translation())
              .norm();
      return error < current_.a || elapsed >= duration_s_ - 1e-9;
    }
    case Step::Kind::kWait:
      return flags_->count(current_.flag) > 0;
    default:
      return elapsed >= duration_s_ - 1e-9;
  }
}

ArmCommand ArmScript::Act(const DemoObservation& obs) {
  SAIL_THROW_UNLESS(
      static_cast<size_t>(arm_) < obs.arms.size(),
      "demonstrator: observation has " << obs.arms.size() << " arm(s), script for arm " << arm_);
  if (!started_) {
    command_.pose = obs.arms[static_cast<size_t>(arm_)].tcp_pose;
    command_.gripper_width_m = obs.arms[static_cast<size_t>(arm_)].gripper_width_m;
    started_ = true;
  }
  // Finish the active step when it is done, then start steps until one lasts.
  while (true) {
    if (active_ && !Done(obs)) break;
    if (active_ && current_.kind == Step::Kind::kMove) command_.pose = to_;
    active_ = false;
    if (steps_.empty()) break;
    Step next = std::move(steps_.front());
    steps_.pop_front();
    if (Begin(next, obs)) {
      current_ = std::move(next);
      active_ = true;
    }
  }
  // A move in progress: the minimum-jerk point between its ends.
  if (active_ && current_.kind == Step::Kind::kMove) {
    const double s = MinimumJerk((obs.t_s - t0_s_) / duration_s_);
    command_.pose.translation() =
        from_.translation() + s * (to_.translation() - from_.translation());
    command_.pose.linear() = Eigen::Quaterniond(from_.linear())
                                 .slerp(s, Eigen::Quaterniond(to_.linear()))
                                 .toRotationMatrix();
  }
  return command_;
}

// ------------------------------------------------------------ demonstrator

void ScriptedDemonstrator::Reset(uint64_t seed, const DemoObservation& first) {
  rng_ = std::make_unique<Rng>(seed * 0x9E3779B97F4A7C15ull + 0x5A11);
  style_.speed_scale = rng_->Uniform(0.75, 1.3);
  style_.pause_probability = rng_->Uniform(0.1, 0.35);
  style_.correction_probability = rng_->Uniform(0.3, 0.7);
  style_.correction_m = rng_->Uniform(0.003, 0.008);
  flags_.clear();
  arms_.clear();
  for (int i = 0; i < num_arms_; ++i) {
    const double own_speed = num_arms_ > 1 ? rng_->Uniform(0.85, 1.15) : 1.0;
    arms_.emplace_back(i, &style_, rng_.get(), &flags_, own_speed);
  }
  build_(first, &arms_, rng_.get());
}

std::vector<ArmCommand> ScriptedDemonstrator::Act(const DemoObservation& obs) {
  SAIL_THROW_UNLESS(!arms_.empty(), "demonstrator: Act before Reset");
  std::vector<ArmCommand> out;
  for (auto& arm : arms_) out.push_back(arm.Act(obs));
  return out;
}

bool ScriptedDemonstrator::finished() const {
  for (const auto& arm : arms_)
    if (!arm.finished()) return false;
  return !arms_.empty();
}

}  // namespace detail
}  // namespace sail::worlds
