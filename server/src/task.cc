#include "sail/server/task.h"

#include <limits>

#include "sail/common/check.h"

namespace sail::server {
namespace {

using worlds::ConditionSpec;

int IndexOf(const worlds::WorldSpec& w, const std::string& object) {
  const int i = worlds::IndexOfName(w.objects, object);
  if (i >= 0) return i;
  SAIL_THROW("world '" << w.file << "': success predicate names unknown object '" << object << "'");
}

Eigen::Vector3d Position(const TaskView& v, int i) {
  return v.object_poses[static_cast<size_t>(i)].translation();
}
bool Still(const TaskView& v, int i, double max_m_s) {
  return v.object_velocities_m_s[static_cast<size_t>(i)].norm() < max_m_s;
}
bool Inside(const Eigen::Vector3d& p, const ConditionSpec& s) {
  return (p.array() >= s.region_min_m.array()).all() && (p.array() <= s.region_max_m.array()).all();
}

// objects[0] at least height_m above where it started.
class Lifted : public Condition {
 public:
  Lifted(int object, double height_m) : object_(object), height_m_(height_m) {}
  void Reset(const TaskView& initial) override { start_z_ = Position(initial, object_).z(); }
  bool Update(const TaskView& now, double) override {
    return Position(now, object_).z() - start_z_ >= height_m_;
  }

 private:
  int object_;
  double height_m_, start_z_ = 0.0;
};

// objects[0] rests on or in objects[1]: within tolerance_m horizontally,
// above its origin (by at most height_m when that is set), both still.
class Stacked : public Condition {
 public:
  Stacked(int top, int bottom, ConditionSpec spec) : top_(top), bottom_(bottom), s_(spec) {}
  bool Update(const TaskView& now, double) override {
    const Eigen::Vector3d top = Position(now, top_), bottom = Position(now, bottom_);
    const double rise = top.z() - bottom.z();
    return Still(now, top_, s_.still_m_s) && Still(now, bottom_, s_.still_m_s) &&
           (top - bottom).head<2>().norm() <= s_.tolerance_m && rise > 0 &&
           (s_.height_m <= 0 || rise <= s_.height_m);
  }

 private:
  int top_, bottom_;
  ConditionSpec s_;
};

// Every object's origin inside the axis-aligned region, and still. The
// region is in the world, or in a link's frame (frame >= 0: its position in
// TaskView::frame_poses), where it moves with the link; "still" is then
// relative to nothing but the world, so a drawer still sliding fails it.
class InRegion : public Condition {
 public:
  InRegion(std::vector<int> objects, ConditionSpec spec, int frame)
      : objects_(std::move(objects)), s_(spec), frame_(frame) {}
  bool Update(const TaskView& now, double) override {
    const Eigen::Isometry3d to_region =
        frame_ < 0 ? Eigen::Isometry3d::Identity()
                   : now.frame_poses.at(static_cast<size_t>(frame_)).inverse();
    for (int i : objects_)
      if (!Inside(to_region * Position(now, i), s_) || !Still(now, i, s_.still_m_s)) return false;
    return true;
  }

 private:
  std::vector<int> objects_;
  ConditionSpec s_;
  int frame_;
};

// An articulated joint (its position in TaskView::joint_positions) within
// [joint_min, joint_max]: a drawer closed, a door open.
class JointWithin : public Condition {
 public:
  JointWithin(int joint, ConditionSpec spec) : joint_(joint), s_(spec) {}
  bool Update(const TaskView& now, double) override {
    const double q = now.joint_positions.at(static_cast<size_t>(joint_));
    return q >= s_.joint_min && q <= s_.joint_max;
  }

 private:
  int joint_;
  ConditionSpec s_;
};

// Two bases resting where they rest (within 1 cm of their initial height),
// at most spacing_m apart; the top at least height_m above their mean height
// and within tolerance_m of their midpoint horizontally; all three still.
class Pyramid : public Condition {
 public:
  Pyramid(int a, int b, int top, ConditionSpec spec) : a_(a), b_(b), top_(top), s_(spec) {}
  void Reset(const TaskView& initial) override {
    rest_z_ = std::min(
        {Position(initial, a_).z(), Position(initial, b_).z(), Position(initial, top_).z()});
  }
  bool Update(const TaskView& now, double) override {
    const Eigen::Vector3d a = Position(now, a_), b = Position(now, b_), top = Position(now, top_);
    const bool bases_rest = std::abs(a.z() - rest_z_) < 0.01 && std::abs(b.z() - rest_z_) < 0.01;
    const bool close = (a - b).head<2>().norm() <= s_.spacing_m;
    const Eigen::Vector3d mid = (a + b) / 2;
    const double rise = top.z() - mid.z();
    const bool on_top = rise >= s_.height_m && (s_.max_height_m <= 0 || rise <= s_.max_height_m) &&
                        (top - mid).head<2>().norm() <= s_.tolerance_m;
    return bases_rest && close && on_top && Still(now, a_, s_.still_m_s) &&
           Still(now, b_, s_.still_m_s) && Still(now, top_, s_.still_m_s);
  }

 private:
  int a_, b_, top_;
  ConditionSpec s_;
  double rest_z_ = 0.0;
};

// Both objects inside the region, the first having entered it (its latest
// entry) before the second's latest entry, both still.
class EnteredInOrder : public Condition {
 public:
  EnteredInOrder(int first, int second, ConditionSpec spec)
      : first_(first), second_(second), s_(spec) {}
  void Reset(const TaskView& initial) override {
    for (int k = 0; k < 2; ++k) {
      inside_[k] = Inside(Position(initial, k == 0 ? first_ : second_), s_);
      entered_s_[k] = inside_[k] ? 0.0 : kNever;
    }
  }
  bool Update(const TaskView& now, double since_reset_s) override {
    for (int k = 0; k < 2; ++k) {
      const bool in = Inside(Position(now, k == 0 ? first_ : second_), s_);
      if (in && !inside_[k]) entered_s_[k] = since_reset_s;
      inside_[k] = in;
    }
    return inside_[0] && inside_[1] && entered_s_[0] < entered_s_[1] &&
           Still(now, first_, s_.still_m_s) && Still(now, second_, s_.still_m_s);
  }

 private:
  static constexpr double kNever = std::numeric_limits<double>::infinity();
  int first_, second_;
  ConditionSpec s_;
  bool inside_[2] = {false, false};
  double entered_s_[2] = {kNever, kNever};
};

// No robot link touches any of the objects: they were let go (robosuite's
// Stack likewise does not count a cube still grasped).
class Released : public Condition {
 public:
  explicit Released(std::vector<int> objects) : objects_(std::move(objects)) {}
  bool Update(const TaskView& now, double) override {
    SAIL_THROW_UNLESS(now.touched_by_robot.size() == now.object_poses.size(),
                      "released: the task view carries no contacts");
    for (int i : objects_)
      if (now.touched_by_robot[static_cast<size_t>(i)]) return false;
    return true;
  }
  bool needs_contacts() const override { return true; }

 private:
  std::vector<int> objects_;
};

// All conditions hold together for hold_s (none: never).
class AllFor : public SuccessPredicate {
 public:
  AllFor(std::vector<std::unique_ptr<Condition>> conditions, double hold_s, TaskReads reads)
      : conditions_(std::move(conditions)), hold_s_(hold_s), reads_(std::move(reads)) {}
  void Reset(const TaskView& initial) override {
    for (auto& c : conditions_) c->Reset(initial);
    since_reset_s_ = held_s_ = 0.0;
  }
  bool Update(const TaskView& now, double tick_s) override {
    since_reset_s_ += tick_s;
    bool all = !conditions_.empty();
    for (auto& c : conditions_) all = c->Update(now, since_reset_s_) && all;  // every one updates
    held_s_ = all ? held_s_ + tick_s : 0.0;
    return all && held_s_ + 1e-12 >= hold_s_;
  }
  bool needs_contacts() const override {
    for (const auto& c : conditions_)
      if (c->needs_contacts()) return true;
    return false;
  }
  const TaskReads& reads() const override { return reads_; }

 private:
  std::vector<std::unique_ptr<Condition>> conditions_;
  double hold_s_, since_reset_s_ = 0.0, held_s_ = 0.0;
  TaskReads reads_;
};

// Each pair of cloth corners (their positions in TaskView::corner_positions)
// within max_distance_m of each other, every corner still and its cloth let
// go: a cloth folded onto itself and left there, not one held folded.
class Folded : public Condition {
 public:
  Folded(std::vector<std::pair<int, int>> pairs, double max_distance_m, double still_m_s)
      : pairs_(std::move(pairs)), max_distance_m_(max_distance_m), still_m_s_(still_m_s) {}
  bool Update(const TaskView& now, double) override {
    SAIL_THROW_UNLESS(now.corner_velocities_m_s.size() == now.corner_positions.size() &&
                          now.corner_cloth_held.size() == now.corner_positions.size(),
                      "folded: the task view carries no corner velocities or grasps");
    for (const auto& [a, b] : pairs_)
      for (int k : {a, b}) {
        const auto i = static_cast<size_t>(k);
        if (now.corner_cloth_held.at(i) || now.corner_velocities_m_s.at(i).norm() >= still_m_s_)
          return false;
      }
    for (const auto& [a, b] : pairs_)
      if ((now.corner_positions.at(static_cast<size_t>(a)) -
           now.corner_positions.at(static_cast<size_t>(b)))
              .norm() > max_distance_m_)
        return false;
    return true;
  }

 private:
  std::vector<std::pair<int, int>> pairs_;
  double max_distance_m_, still_m_s_;
};

// A strip of marks (its remaining fraction in TaskView::mark_remaining)
// wiped down to at most max_remaining.
class Wiped : public Condition {
 public:
  Wiped(int slot, double max_remaining) : slot_(slot), max_remaining_(max_remaining) {}
  bool Update(const TaskView& now, double) override {
    SAIL_THROW_UNLESS(static_cast<size_t>(slot_) < now.mark_remaining.size(),
                      "wiped: the task view carries no marks");
    return now.mark_remaining[static_cast<size_t>(slot_)] <= max_remaining_;
  }

 private:
  int slot_;
  double max_remaining_;
};

// The position of `name` in `list`, appended when absent.
int Slot(std::vector<std::string>* list, const std::string& name) {
  for (size_t i = 0; i < list->size(); ++i)
    if ((*list)[i] == name) return static_cast<int>(i);
  list->push_back(name);
  return static_cast<int>(list->size()) - 1;
}

}  // namespace

std::unique_ptr<Condition> MakeCondition(const ConditionSpec& s, const worlds::WorldSpec& w,
                                         TaskReads* reads) {
  SAIL_THROW_UNLESS(reads != nullptr, "MakeCondition needs a TaskReads to fill");
  std::vector<int> ids;
  for (const auto& o : s.objects) ids.push_back(IndexOf(w, o));
  auto need = [&](size_t n) {
    SAIL_THROW_UNLESS(ids.size() == n, "world '" << w.file << "': success kind '"
                                                 << EnumName(s.kind) << "' needs " << n
                                                 << " object(s), got " << ids.size());
  };
  using worlds::ConditionKind;
  switch (s.kind) {
    case ConditionKind::kLifted:
      need(1);
      return std::make_unique<Lifted>(ids[0], s.height_m);
    case ConditionKind::kStacked:
      need(2);
      return std::make_unique<Stacked>(ids[0], ids[1], s);
    case ConditionKind::kInRegion:
      SAIL_THROW_UNLESS(!ids.empty(), "world '" << w.file << "': in_region needs objects");
      return std::make_unique<InRegion>(ids, s,
                                        s.frame.empty() ? -1 : Slot(&reads->frames, s.frame));
    case ConditionKind::kPyramid:
      need(3);
      return std::make_unique<Pyramid>(ids[0], ids[1], ids[2], s);
    case ConditionKind::kEnteredInOrder:
      need(2);
      return std::make_unique<EnteredInOrder>(ids[0], ids[1], s);
    case ConditionKind::kReleased:
      SAIL_THROW_UNLESS(!ids.empty(), "world '" << w.file << "': released needs objects");
      return std::make_unique<Released>(ids);
    case ConditionKind::kJoint:
      SAIL_THROW_UNLESS(!s.joint.empty(), "world '" << w.file << "': joint needs a joint");
      return std::make_unique<JointWithin>(Slot(&reads->joints, s.joint), s);
    case ConditionKind::kFolded: {
      SAIL_THROW_UNLESS(!s.corner_pairs.empty(), "world '" << w.file << "': folded needs pairs");
      std::vector<std::pair<int, int>> pairs;
      for (const auto& [a, b] : s.corner_pairs) {
        const int first = Slot(&reads->corners, a);  // in order: the reads' order is the view's
        const int second = Slot(&reads->corners, b);
        pairs.emplace_back(first, second);
      }
      return std::make_unique<Folded>(std::move(pairs), s.max_distance_m, s.still_m_s);
    }
    case ConditionKind::kWiped:
      SAIL_THROW_UNLESS(!s.mark.empty(), "world '" << w.file << "': wiped needs a mark");
      return std::make_unique<Wiped>(Slot(&reads->marks, s.mark), s.max_remaining);
  }
  SAIL_THROW("world '" << w.file << "': internal: success kind " << static_cast<int>(s.kind)
                       << " has no condition");
}

std::unique_ptr<SuccessPredicate> MakeSuccessPredicate(const worlds::WorldSpec& w) {
  std::vector<std::unique_ptr<Condition>> conditions;
  TaskReads reads;
  for (const auto& c : w.success.all) conditions.push_back(MakeCondition(c, w, &reads));
  return std::make_unique<AllFor>(std::move(conditions), w.success.hold_s, std::move(reads));
}

}  // namespace sail::server
