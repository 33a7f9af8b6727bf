#include "sail/policy/observation_keys.h"

#include "sail/common/check.h"

namespace sail::policy {

dataset::RowMatrix ObjectPositions(const dataset::RowMatrix& object_poses) {
  SAIL_THROW_UNLESS(object_poses.cols() % 7 == 0, "observation '" << kObjectKey << "' has "
                                                                  << object_poses.cols()
                                                                  << " columns, not 7 per object");
  const Eigen::Index objects = object_poses.cols() / 7;
  dataset::RowMatrix out(object_poses.rows(), 3 * objects);
  for (Eigen::Index k = 0; k < objects; ++k)
    out.middleCols(3 * k, 3) = object_poses.middleCols(7 * k, 3);
  return out;
}

void AddDerivedObservations(std::map<std::string, dataset::RowMatrix>* obs) {
  const auto poses = obs->find(kObjectKey);
  if (poses != obs->end() && obs->count(kObjectPosKey) == 0)
    (*obs)[kObjectPosKey] = ObjectPositions(poses->second);
}

}  // namespace sail::policy
