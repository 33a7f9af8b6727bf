// Observation keys derived from the recorded ones, computed the same way when
// a dataset is read for training and when a robot is observed at run time.
#pragma once

#include <map>
#include <string>

#include "sail/dataset/dataset.h"

namespace sail::policy {

// Per object: position (3, m, world) then quaternion x y z w (4).
inline constexpr const char* kObjectKey = "object";
// Per object: position only (3, m, world). For objects whose orientation is
// meaningless or symmetric (a sphere, a bowl, a cup about its axis): a policy
// observing their quaternions sees a yaw no demo had whenever a grasp turns
// them, a value far outside the normaliser's range.
inline constexpr const char* kObjectPosKey = "object_pos";

// "object_pos" rows from "object" rows (columns 7k .. 7k + 2 of each row).
// Precondition (thrown otherwise): a multiple of 7 columns.
dataset::RowMatrix ObjectPositions(const dataset::RowMatrix& object_poses);

// Adds to `obs` each derived key it lacks and can derive (object_pos from
// object); keeps the keys it has.
void AddDerivedObservations(std::map<std::string, dataset::RowMatrix>* obs);

}  // namespace sail::policy
