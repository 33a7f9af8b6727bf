// The machinery behind the scripted demonstrators: one ArmScript per arm, a
// queue of steps (moves, gripper actions, pauses, waits, signals) run at
// 20 Hz. A move's target is computed when the move starts, from what the
// operator sees then, and the commanded pose follows a minimum-jerk segment
// from the previous command to it.
#pragma once

#include <deque>
#include <functional>
#include <random>
#include <set>
#include <string>

#include "sail/worlds/demonstrator.h"

namespace sail::worlds::detail {

// How fast a move is, before the operator's speed scale.
enum class Pace { kTransport, kApproach, kFine };

// Uniform doubles from a seeded 64-bit Mersenne twister, mapped by this code
// (not std::uniform_real_distribution) so sequences match across libraries.
class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}
  double Uniform(double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(engine_() >> 11) * 0x1.0p-53;
  }
  bool Chance(double p) { return Uniform(0, 1) < p; }

 private:
  std::mt19937_64 engine_;
};

// Flags arms raise and wait for (bimanual hand-offs).
using Flags = std::set<std::string>;

class ArmScript {
 public:
  using PoseFn = std::function<Eigen::Isometry3d(const DemoObservation&)>;
  using Action = std::function<void(const DemoObservation&)>;

  // `speed_scale` multiplies the style's speed for this arm (two arms of a
  // bimanual task move at their own speeds).
  ArmScript(int arm, const OperatorStyle* style, Rng* rng, Flags* flags, double speed_scale = 1.0)
      : arm_(arm), style_(style), rng_(rng), flags_(flags), arm_speed_(speed_scale) {}

  // Steps, run in the order added.
  void Move(PoseFn target, Pace pace);
  // A fine approach to `target` from hover_m above it. At the hover point the
  // operator may first miss by style.correction_m, pause, and correct (what
  // a person does when lining up a grasp or a placement).
  void Approach(PoseFn target, double hover_m);
  void Grip(double width_m, double force_n);
  void Pause(double duration_s);
  // A pause of random length with probability style.pause_probability.
  void MaybePause();
  // Waits until the reached tool position is within tol_m of the command
  // (or max_s has passed): the operator watches the robot catch up.
  void Settle(double tol_m, double max_s);
  void Signal(const std::string& flag);
  void WaitFor(const std::string& flag);
  void Do(Action action);

  // The command at obs.t_s; runs instantaneous steps and starts the next.
  ArmCommand Act(const DemoObservation& obs);
  bool finished() const { return steps_.empty() && !active_; }
  const ArmCommand& command() const { return command_; }

 private:
  struct Step {
    enum class Kind { kMove, kGrip, kPause, kMaybePause, kSettle, kSignal, kWait, kDo };
    Kind kind = Kind::kPause;
    PoseFn target;
    Pace pace = Pace::kTransport;
    double a = 0.0, b = 0.0;  // grip: width, force; pause: duration; settle: tol, max
    std::string flag;
    Action action;
  };
  // Starts `step` at obs.t_s; false when it completed instantly.
  bool Begin(const Step& step, const DemoObservation& obs);
  static Step Make(Step::Kind kind) {
    Step s;
    s.kind = kind;
    return s;
  }
  // Whether the active step is done at obs.t_s.
  bool Done(const DemoObservation& obs) const;
  double Duration(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to, Pace pace);

  int arm_;
  const OperatorStyle* style_;
  Rng* rng_;
  Flags* flags_;
  double arm_speed_;
  std::deque<Step> steps_;
  bool active_ = false, started_ = false;
  Step current_;
  double t0_s_ = 0.0, duration_s_ = 0.0;
  Eigen::Isometry3d from_ = Eigen::Isometry3d::Identity(), to_ = Eigen::Isometry3d::Identity();
  double width_from_m_ = 0.0;
  ArmCommand command_;
};

// `pose(o)` raised by dz_m (world z).
ArmScript::PoseFn Above(ArmScript::PoseFn pose, double dz_m);

// A demonstrator made of one ArmScript per arm, built by a task's script.
class ScriptedDemonstrator : public Demonstrator {
 public:
  // `build` adds the steps for every arm given the first observation.
  using Builder =
      std::function<void(const DemoObservation& first, std::vector<ArmScript>* arms, Rng* rng)>;
  ScriptedDemonstrator(int num_arms, Builder build) : num_arms_(num_arms), build_(build) {}
  void Reset(uint64_t seed, const DemoObservation& first) override;
  std::vector<ArmCommand> Act(const DemoObservation& obs) override;
  bool finished() const override;
  const OperatorStyle& style() const override { return style_; }

 private:
  int num_arms_;
  Builder build_;
  OperatorStyle style_;
  std::unique_ptr<Rng> rng_;
  Flags flags_;
  std::vector<ArmScript> arms_;
};

}  // namespace sail::worlds::detail
