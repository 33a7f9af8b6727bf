#include "sail/rollout/demos.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>

#include "sail/client/control_loop.h"
#include "sail/client/policy_runtime.h"
#include "sail/common/check.h"
#include "sail/server/renderer.h"

namespace sail::rollout {
namespace {

using dataset::RowMatrix;

// Row `row` of an (N, d) observation, creating the matrix on first use.
double* Row(std::map<std::string, RowMatrix>* obs, const std::string& key, int rows, int cols,
            int row) {
  RowMatrix& m = (*obs)[key];
  if (m.rows() == 0) m = RowMatrix::Zero(rows, cols);
  return m.row(row).data();
}

// Appends one 20 Hz observation of every key as row `row`.
void RecordObservation(const LocalEpisode& ep, int rows, int row,
                       client::ObservationValues* previous, dataset::Demo* d) {
  client::ObservationValues now = ObserveValues(ep.world(), row > 0 ? previous : nullptr);
  for (const auto& [key, v] : now) {
    double* out = Row(&d->obs, key, rows, static_cast<int>(v.size()), row);
    std::copy(v.data(), v.data() + v.size(), out);
  }
  *previous = std::move(now);
}

// Keeps the first `rows` rows of every array.
void Truncate(int rows, dataset::Demo* d) {
  for (auto& [key, m] : d->obs) m.conservativeResize(rows, m.cols());
  d->actions.conservativeResize(rows, d->actions.cols());
  d->actions_reached.conservativeResize(rows, d->actions_reached.cols());
  d->timestamps_s.resize(static_cast<size_t>(rows));
}

class RendererFrames : public FrameSource {
 public:
  explicit RendererFrames(const server::SimWorld& world) : renderer_(world) {}
  void Render(const server::SimWorld& world, const std::string& camera,
              dataset::ImageStack* out) override {
    renderer_.Render(world, renderer_.CameraIndex(camera), &image_);
    out->height_px = image_.height_px;
    out->width_px = image_.width_px;
    out->rgb.insert(out->rgb.end(), image_.rgb.begin(), image_.rgb.end());
  }

 private:
  server::Renderer renderer_;
  server::CameraImage image_;
};

}  // namespace

worlds::DemoObservation ObserveScene(const server::SimWorld& w) {
  worlds::DemoObservation o;
  o.t_s = w.time_s();
  for (int i = 0; i < w.num_robots(); ++i) {
    const server::RobotState s = w.robot(i).State();
    o.arms.push_back({s.ee_pose, s.gripper_width_m});
  }
  for (int i = 0; i < w.num_objects(); ++i) {
    const server::ObjectState s = w.object_state(i);
    o.object_names.push_back(s.name);
    o.object_poses.push_back(s.pose);
  }
  for (const server::ArticulatedJoint& j : w.ArticulatedJoints()) {
    o.joint_names.push_back(j.name);
    o.joint_positions.push_back(j.position);
  }
  for (const server::ClothCorner& c : w.ClothCorners()) {
    o.cloth_point_names.push_back(c.name);
    o.cloth_points.push_back(c.position_m);
  }
  for (const server::MarkReading& m : w.MarkReadings())
    o.marks.push_back({m.name, m.start_m, m.end_m, m.width_m, m.remaining});
  return o;
}

client::ObservationValues ObserveValues(const server::SimWorld& w,
                                        const client::ObservationValues* previous) {
  std::vector<client::ArmReading> arms;
  for (int i = 0; i < w.num_robots(); ++i) {
    const server::RobotState s = w.robot(i).State();
    arms.push_back({s.ee_pose, s.gripper_width_m, s.q_rad, s.qd_rad_s});
  }
  return client::MakeObservationValues(arms, ObserveScene(w), previous);
}

std::unique_ptr<FrameSource> MakeFrameSource(const server::SimWorld& world) {
  return std::make_unique<RendererFrames>(world);
}

std::string EnvArgsJson(const server::SimWorld& w, const std::string& task,
                        const CollectOptions& options) {
  nlohmann::json j;
  j["env_name"] = task;
  j["type"] = "sail_sim";
  nlohmann::json k;
  k["world"] = w.name();
  k["world_file"] = std::filesystem::absolute(w.spec().file).lexically_normal().string();
  k["control_freq_hz"] = 1.0 / kDemoPeriodS;
  k["physics_dt_s"] = w.dt_s();
  k["control_period_ticks"] = w.spec().physics.control_period_ticks;
  k["t_max_s"] = w.spec().t_max_s;
  k["controller"] = "osc_teleop";
  std::vector<std::string> robots, objects;
  for (int i = 0; i < w.num_robots(); ++i) robots.push_back(w.robot(i).name());
  for (int i = 0; i < w.num_objects(); ++i) objects.push_back(w.object_state(i).name);
  std::vector<std::string> joints;
  for (const server::ArticulatedJoint& joint : w.ArticulatedJoints()) joints.push_back(joint.name);
  k["robots"] = robots;
  k["objects"] = objects;
  k["articulated_joints"] = joints;
  std::vector<std::string> cloth_points;
  for (const server::ClothCorner& c : w.ClothCorners()) cloth_points.push_back(c.name);
  k["cloth_points"] = cloth_points;
  std::vector<std::string> marks;
  for (const server::MarkReading& m : w.MarkReadings()) marks.push_back(m.name);
  k["marks"] = marks;
  k["cameras"] = options.cameras;
  k["record_after_success_s"] = options.record_after_success_s;
  k["action_layout"] =
      "per arm: x y z (m, world), rotation matrix columns 0 and 1 (6-D), gripper width (m)";
  k["action_dims_per_arm"] = kActionDimsPerArm;
  k["actions_reached"] = "tool pose reached at the next sample (t + 50 ms), commanded gripper";
  k["object_layout"] = "per object: x y z qx qy qz qw (world)";
  j["env_kwargs"] = k;
  return j.dump();
}

dataset::Demo CollectDemo(LocalEpisode* ep, const std::string& task, uint64_t seed,
                          const CollectOptions& options, FrameSource* frames) {
  SAIL_THROW_UNLESS(options.cameras.empty() || frames != nullptr,
                    "collect: cameras requested without a renderer");
  const worlds::WorldSpec& spec = ep->world().spec();
  auto demo = worlds::MakeDemonstrator(task, spec);
  // Recording past success keeps stepping whole periods after the episode
  // ended; the episode's own setting comes back when this demo is done.
  struct RunPastEnd {
    LocalEpisode* ep;
    bool before;
    ~RunPastEnd() { ep->set_run_past_end(before); }
  } run_past_end{ep, ep->run_past_end()};
  ep->set_run_past_end(options.record_after_success_s > 0);
  ep->Reset(seed);
  ep->set_gains(controller::TeleopGains());
  demo->Reset(seed, ep->Observe());

  const int steps_per_sample =
      std::max(1, static_cast<int>(std::lround(kDemoPeriodS / ep->control_dt_s())));
  const int arms = ep->num_arms();
  const int capacity = static_cast<int>(spec.t_max_s / kDemoPeriodS) + 2;
  dataset::Demo d;
  d.seed = seed;
  d.operator_speed = demo->style().speed_scale;
  d.actions = RowMatrix::Zero(capacity, kActionDimsPerArm * arms);
  d.actions_reached = d.actions;
  d.timestamps_s.resize(static_cast<size_t>(capacity));
  double script_end_s = -1.0, success_s = -1.0;
  client::ObservationValues previous_obs;
  int rows = 0;
  while (rows < capacity) {
    const worlds::DemoObservation obs = ep->Observe();
    // The previous sample's reached pose is where the robot is now.
    if (rows > 0)
      for (int i = 0; i < arms; ++i)
        PackAction(obs.arms[static_cast<size_t>(i)].tcp_pose,
                   d.actions(rows - 1, kActionDimsPerArm * i + 9),
                   d.actions_reached.row(rows - 1).data() + kActionDimsPerArm * i);
    const server::EpisodeStatus status = ep->world().status();
    if (status.done()) {
      d.success = status.success;
      if (!status.success) break;
      // After success: as long as asked, while the script goes on.
      if (success_s < 0) success_s = obs.t_s;
      if (obs.t_s - success_s >= options.record_after_success_s - 1e-9 || demo->finished()) break;
    }
    if (demo->finished()) {
      if (script_end_s < 0) script_end_s = obs.t_s;
      if (obs.t_s - script_end_s > options.settle_after_script_s) break;
    }
    // Record this sample, then hold the operator's command for 50 ms.
    const std::vector<worlds::ArmCommand> commands = demo->Act(obs);
    RecordObservation(*ep, capacity, rows, &previous_obs, &d);
    for (const std::string& camera : options.cameras)
      frames->Render(ep->world(), camera, &d.images[camera]);
    d.timestamps_s[static_cast<size_t>(rows)] = obs.t_s;
    std::vector<client::ControlTarget> targets(static_cast<size_t>(arms));
    for (int i = 0; i < arms; ++i) {
      const worlds::ArmCommand& c = commands[static_cast<size_t>(i)];
      PackAction(c.pose, c.gripper_width_m, d.actions.row(rows).data() + kActionDimsPerArm * i);
      targets[static_cast<size_t>(i)].pose = c.pose;
      targets[static_cast<size_t>(i)].gripper = {c.gripper_width_m, c.gripper_speed_m_s,
                                                 c.gripper_force_n};
    }
    ++rows;
    // The world steps on after success while the demo records past it.
    for (int k = 0; k < steps_per_sample && !ep->world().status().timed_out &&
                    (options.record_after_success_s > 0 || !ep->world().status().success);
         ++k)
      ep->Step(targets);
  }
  // A demo cut off by the capacity still gets its last reached pose.
  if (rows == capacity) {
    const worlds::DemoObservation obs = ep->Observe();
    for (int i = 0; i < arms; ++i)
      PackAction(obs.arms[static_cast<size_t>(i)].tcp_pose,
                 d.actions(rows - 1, kActionDimsPerArm * i + 9),
                 d.actions_reached.row(rows - 1).data() + kActionDimsPerArm * i);
  }
  Truncate(rows, &d);
  return d;
}

ReplayResult ReplayDemo(LocalEpisode* ep, const dataset::Demo& demo, ReplayTarget target,
                        double speed, const controller::OscGains& gains) {
  demo.Validate();
  SAIL_THROW_UNLESS(speed > 0, "replay speed factor must be positive, got " << speed);
  const int arms = ep->num_arms();
  SAIL_THROW_UNLESS(demo.actions.cols() == kActionDimsPerArm * arms,
                    "replay: the demo has " << demo.actions.cols() << " action columns, world '"
                                            << ep->world().name() << "' with " << arms
                                            << " arm(s) needs " << kActionDimsPerArm * arms);
  const dataset::RowMatrix& a =
      target == ReplayTarget::kCommanded ? demo.actions : demo.actions_reached;
  // A reached pose is where the robot was one sample later.
  const double shift_s = target == ReplayTarget::kReached ? kDemoPeriodS : 0.0;
  std::vector<std::unique_ptr<client::TrajectoryTarget>> refs;
  ep->Reset(demo.seed);
  for (int i = 0; i < arms; ++i) {
    std::vector<controller::TimedPose> poses;
    std::vector<double> widths, width_times_s;
    for (int r = 0; r < demo.num_samples(); ++r) {
      const double* row = a.row(r).data() + kActionDimsPerArm * i;
      const double t_s = demo.timestamps_s[static_cast<size_t>(r)];
      poses.push_back({t_s + shift_s, UnpackPose(row)});
      // The gripper command keeps the time the demo sent it, whichever pose
      // it was recorded beside.
      widths.push_back(demo.actions(r, kActionDimsPerArm * i + 9));
      width_times_s.push_back(t_s);
    }
    // The trajectory starts at the robot's initial pose (time 0).
    const Eigen::Isometry3d start = ep->world().robot(i).State().ee_pose;
    if (poses.front().t_s > 1e-9) {
      poses.insert(poses.begin(), {0.0, start});
      widths.insert(widths.begin(), widths.front());
      width_times_s.insert(width_times_s.begin(), 0.0);
    }
    refs.push_back(
        std::make_unique<client::TrajectoryTarget>(poses, widths, speed, true, width_times_s));
  }
  ep->Reset(demo.seed);
  ep->set_gains(gains);
  ReplayResult result;
  double sum_sq = 0.0;
  long long samples = 0;
  const double end_s = refs.front()->duration_s() + 2.0;
  std::vector<client::ControlTarget> targets(static_cast<size_t>(arms));
  std::vector<double> last_width_m;
  while (!ep->world().status().done() && ep->time_s() < end_s) {
    for (int i = 0; i < arms; ++i) {
      targets[static_cast<size_t>(i)] = refs[static_cast<size_t>(i)]->At(ep->time_s());
      targets[static_cast<size_t>(i)].gripper.speed_m_s = 0.15;
      const double width_m = targets[static_cast<size_t>(i)].gripper.width_m;
      if (last_width_m.size() < static_cast<size_t>(arms)) last_width_m.push_back(width_m);
      if (result.first_gripper_change_s < 0 && width_m != last_width_m[static_cast<size_t>(i)])
        result.first_gripper_change_s = ep->time_s();
      last_width_m[static_cast<size_t>(i)] = width_m;
      const double e = (targets[static_cast<size_t>(i)].pose.translation() -
                        ep->world().robot(i).State().ee_pose.translation())
                           .norm();
      sum_sq += e * e;
      ++samples;
    }
    ep->Step(targets);
  }
  result.success = ep->world().status().success;
  result.time_s = ep->time_s();
  result.rms_tracking_m = samples ? std::sqrt(sum_sq / samples) : 0.0;
  return result;
}

policy::PolicyLayout WorldLayout(const server::SimWorld& world, const policy::PolicyConfig& config,
                                 const std::string& task) {
  return client::LayoutFromValues(ObserveValues(world, nullptr), world.name(), world.num_robots(),
                                  config, task);
}

}  // namespace sail::rollout
