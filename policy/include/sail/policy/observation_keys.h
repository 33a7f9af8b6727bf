// Observation keys derived from the recorded ones, computed the same way when
// a dataset is read for training and when a robot is observed at run time.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "sail/dataset/dataset.h"

namespace sail::policy {

// Per object: position (3, m, world) then quaternion x y z w (4).
inline constexpr const char* kObjectKey = "object";
// Per object: position only (3, m, world). For objects whose orientation is
// meaningless or symmetric (a sphere, a bowl, a cup about its axis): a policy
// observing their quaternions sees a yaw no demo had whenever a grasp turns
// them, a value far outside the normaliser's range.
inline constexpr const char* kObjectPosKey = "object_pos";

// Per arm, per object (arm-major): the object's position minus the arm's
// tool position (3, m, world frame). What a grasp needs is this offset; a
// network given only absolute positions has to learn the subtraction, and
// does so only to about a centimetre (robomimic's object observations carry
// such offsets for the same reason).
inline constexpr const char* kObjectRelPosKey = "object_rel_pos";

// The positions of the world's articulated joints (m or rad), in world-file
// order (a drawer's slide, a door's hinge); recorded only in worlds with
// articulations.
inline constexpr const char* kArticulationKey = "articulation_q";

// Every cloth's corners (x y z, m, world), cloth by cloth, each c00, c10,
// c01, c11; recorded only in worlds with cloth.
inline constexpr const char* kClothCornersKey = "cloth_corners";

// Every strip of marks on a board (worlds::MarkSpec), strip by strip: its
// start x y, end x y (m, world) and the fraction still marked; recorded
// only in worlds with marks.
inline constexpr const char* kMarksKey = "marks";
inline constexpr int kMarkValues = 5;

// The prefix of arm `arm`'s keys ("robot<arm>_": robot0_eef_pos, ...).
inline std::string ArmKeyPrefix(size_t arm) { return "robot" + std::to_string(arm) + "_"; }

// "object_pos" rows from "object" rows (columns 7k .. 7k + 2 of each row).
// Precondition (thrown otherwise): a multiple of 7 columns.
dataset::RowMatrix ObjectPositions(const dataset::RowMatrix& object_poses);

// "object_rel_pos" rows from "object" rows and each arm's "robot<i>_eef_pos"
// rows. Preconditions (thrown otherwise): a multiple of 7 object columns,
// 3 columns and as many rows per arm.
dataset::RowMatrix ObjectRelativePositions(const dataset::RowMatrix& object_poses,
                                           const std::vector<dataset::RowMatrix>& eef_positions);

// Adds to `obs` each derived key it lacks and can derive (object_pos from
// object; object_rel_pos from object and robot0_eef_pos, robot1_eef_pos, ...
// as far as they go); keeps the keys it has.
void AddDerivedObservations(std::map<std::string, dataset::RowMatrix>* obs);

}  // namespace sail::policy
