// Task success: small condition components (lifted, stacked, in_region,
// pyramid, entered_in_order, released, joint, folded, wiped) updated once
// per tick from the world's object, articulation, cloth and mark states,
// combined by "all hold together for hold_s". Format: docs/worlds.md.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sail/worlds/world_spec.h"

namespace sail::server {

// The object states a predicate needs, indexed like spec.objects.
struct TaskView {
  std::vector<Eigen::Isometry3d> object_poses;
  std::vector<Eigen::Vector3d> object_velocities_m_s;
  // Whether a robot link (a finger, say) touches the object. Filled only when
  // the predicate asks for it (SuccessPredicate::needs_contacts); empty: none.
  std::vector<bool> touched_by_robot;
  // The articulated joints and link frames the predicate reads
  // (SuccessPredicate::reads()), in that order: m or rad, and world poses.
  std::vector<double> joint_positions;
  std::vector<Eigen::Isometry3d> frame_poses;
  // The cloth corners it reads (world positions and velocities, and whether
  // a gripper pins their cloth), in TaskReads::corners' order.
  std::vector<Eigen::Vector3d> corner_positions;
  std::vector<Eigen::Vector3d> corner_velocities_m_s;
  std::vector<bool> corner_cloth_held;
  // The fraction of each strip of marks it reads still marked, in
  // TaskReads::marks' order.
  std::vector<double> mark_remaining;
};

// Which articulated joints ("<articulation>/<joint>"), link frames
// ("<articulation>/<link>"), cloth corners ("<cloth>/<corner>") and strips
// of marks a predicate reads, in TaskView's order.
struct TaskReads {
  std::vector<std::string> joints, frames, corners, marks;
};

// One condition of a task. Update is called after every tick, in order.
class Condition {
 public:
  virtual ~Condition() = default;
  // Called after reset with the initial object states.
  virtual void Reset(const TaskView& initial) { (void)initial; }
  // Whether the condition holds in `now`, `since_reset_s` after the reset
  // (the sim time of the view, not a step).
  virtual bool Update(const TaskView& now, double since_reset_s) = 0;
  // Whether Update reads TaskView::touched_by_robot.
  virtual bool needs_contacts() const { return false; }
};

class SuccessPredicate {
 public:
  virtual ~SuccessPredicate() = default;
  // Called after reset with the initial object states.
  virtual void Reset(const TaskView& initial) = 0;
  // Called after every tick of `tick_s` seconds that led to `now`; returns
  // true once the task is achieved.
  virtual bool Update(const TaskView& now, double tick_s) = 0;
  // Whether the views passed to Update must carry touched_by_robot.
  virtual bool needs_contacts() const { return false; }
  // The joints and frames the views must carry.
  virtual const TaskReads& reads() const = 0;
};

// Throws sail::Error for an unknown kind or a bad object list. The joints
// and frames the condition reads are appended to `reads`; it finds them in
// a TaskView at the positions they were appended at.
std::unique_ptr<Condition> MakeCondition(const worlds::ConditionSpec& spec,
                                         const worlds::WorldSpec& world, TaskReads* reads);
std::unique_ptr<SuccessPredicate> MakeSuccessPredicate(const worlds::WorldSpec& world);

}  // namespace sail::server
