#include "sail/client/robot_episode.h"

#include <Eigen/Geometry>

#include "sail/policy/observation_keys.h"

namespace sail::client {

ObservationValues MakeObservationValues(const std::vector<ArmReading>& arms,
                                        const worlds::DemoObservation& scene,
                                        const ObservationValues* previous) {
  const std::vector<Eigen::Isometry3d>& object_poses = scene.object_poses;
  const std::vector<double>& joint_positions = scene.joint_positions;
  const std::vector<Eigen::Vector3d>& cloth_points = scene.cloth_points;
  ObservationValues out;
  std::vector<dataset::RowMatrix> eef;  // per arm, for object_rel_pos
  for (size_t i = 0; i < arms.size(); ++i) {
    const ArmReading& a = arms[i];
    const std::string p = policy::ArmKeyPrefix(i);
    Eigen::Quaterniond q(a.ee_pose.linear());
    // Keep the quaternion's sign continuous with the previous sample.
    if (previous != nullptr && previous->count(p + "eef_quat")) {
      const Eigen::VectorXd& prev = previous->at(p + "eef_quat");
      if (q.x() * prev[0] + q.y() * prev[1] + q.z() * prev[2] + q.w() * prev[3] < 0)
        q.coeffs() = -q.coeffs();
    }
    out[p + "eef_pos"] = a.ee_pose.translation();
    eef.push_back(a.ee_pose.translation().transpose());
    out[p + "eef_quat"] = Eigen::Vector4d(q.x(), q.y(), q.z(), q.w());
    out[p + "gripper_width"] = Eigen::VectorXd::Constant(1, a.gripper_width_m);
    out[p + "joint_pos"] = a.q_rad;
    out[p + "joint_vel"] = a.qd_rad_s;
  }
  Eigen::VectorXd objects(7 * static_cast<Eigen::Index>(object_poses.size()));
  for (size_t k = 0; k < object_poses.size(); ++k) {
    const Eigen::Quaterniond q(object_poses[k].linear());
    const Eigen::Index at = 7 * static_cast<Eigen::Index>(k);
    objects.segment<3>(at) = object_poses[k].translation();
    objects.segment<4>(at + 3) = Eigen::Vector4d(q.x(), q.y(), q.z(), q.w());
  }
  out[policy::kObjectKey] = objects;
  out[policy::kObjectPosKey] = policy::ObjectPositions(objects.transpose()).transpose();
  out[policy::kObjectRelPosKey] =
      policy::ObjectRelativePositions(objects.transpose(), eef).transpose();
  if (!joint_positions.empty())
    out[policy::kArticulationKey] = Eigen::Map<const Eigen::VectorXd>(
        joint_positions.data(), static_cast<Eigen::Index>(joint_positions.size()));
  if (!cloth_points.empty()) {
    Eigen::VectorXd corners(3 * static_cast<Eigen::Index>(cloth_points.size()));
    for (size_t k = 0; k < cloth_points.size(); ++k)
      corners.segment<3>(3 * static_cast<Eigen::Index>(k)) = cloth_points[k];
    out[policy::kClothCornersKey] = corners;
  }
  if (!scene.marks.empty()) {
    Eigen::VectorXd marks(policy::kMarkValues * static_cast<Eigen::Index>(scene.marks.size()));
    for (size_t k = 0; k < scene.marks.size(); ++k) {
      const worlds::MarkObservation& m = scene.marks[k];
      marks.segment<policy::kMarkValues>(policy::kMarkValues * static_cast<Eigen::Index>(k))
          << m.start_m.x(),
          m.start_m.y(), m.end_m.x(), m.end_m.y(), m.remaining;
    }
    out[policy::kMarksKey] = marks;
  }
  return out;
}

}  // namespace sail::client
