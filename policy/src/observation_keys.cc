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

dataset::RowMatrix ObjectRelativePositions(const dataset::RowMatrix& object_poses,
                                           const std::vector<dataset::RowMatrix>& eef_positions) {
  const dataset::RowMatrix objects = ObjectPositions(object_poses);
  const Eigen::Index n = objects.cols() / 3;
  dataset::RowMatrix out(objects.rows(), 3 * n * static_cast<Eigen::Index>(eef_positions.size()));
  for (size_t r = 0; r < eef_positions.size(); ++r) {
    const dataset::RowMatrix& eef = eef_positions[r];
    SAIL_THROW_UNLESS(eef.cols() == 3 && eef.rows() == objects.rows(),
                      "arm " << r << "'s tool positions are " << eef.rows() << "x" << eef.cols()
                             << ", expected " << objects.rows() << "x3 beside '" << kObjectKey
                             << "'");
    for (Eigen::Index k = 0; k < n; ++k)
      out.middleCols(3 * (static_cast<Eigen::Index>(r) * n + k), 3) =
          objects.middleCols(3 * k, 3) - eef;
  }
  return out;
}

void AddDerivedObservations(std::map<std::string, dataset::RowMatrix>* obs) {
  const auto poses = obs->find(kObjectKey);
  if (poses == obs->end()) return;
  if (obs->count(kObjectPosKey) == 0) (*obs)[kObjectPosKey] = ObjectPositions(poses->second);
  if (obs->count(kObjectRelPosKey) == 0) {
    std::vector<dataset::RowMatrix> eef;
    for (size_t r = 0;; ++r) {
      const auto it = obs->find(ArmKeyPrefix(r) + "eef_pos");
      if (it == obs->end()) break;
      eef.push_back(it->second);
    }
    if (!eef.empty()) (*obs)[kObjectRelPosKey] = ObjectRelativePositions(poses->second, eef);
  }
}

}  // namespace sail::policy
