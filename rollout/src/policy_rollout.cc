#include "sail/rollout/policy_rollout.h"

#include <chrono>
#include <deque>

#include "sail/common/check.h"
#include "sail/rollout/demos.h"

namespace sail::rollout {
namespace {

// The policy's observation row: its keys, concatenated in layout order.
Eigen::VectorXd ObservationRow(const ObservationKeys& keys, const policy::PolicyLayout& l) {
  Eigen::VectorXd row(l.obs_dim);
  Eigen::Index at = 0;
  for (size_t k = 0; k < l.obs_keys.size(); ++k) {
    const auto it = keys.find(l.obs_keys[k]);
    SAIL_THROW_UNLESS(it != keys.end(),
                      "policy observes '" << l.obs_keys[k] << "', which this world does not offer");
    row.segment(at, it->second.size()) = it->second;
    at += it->second.size();
  }
  return row;
}

}  // namespace

policy::PolicyLayout WorldLayout(const server::SimWorld& world, const policy::PolicyConfig& config,
                                 const std::string& task) {
  policy::PolicyLayout l;
  l.task = task;
  l.world = world.name();
  l.obs_keys = config.obs_keys;
  const ObservationKeys keys = ObserveKeys(world, nullptr);
  for (const auto& k : config.obs_keys) {
    const auto it = keys.find(k);
    SAIL_THROW_UNLESS(it != keys.end(),
                      "world '" << world.name() << "' has no observation '" << k << "'");
    l.obs_key_dims.push_back(static_cast<int>(it->second.size()));
    l.obs_dim += static_cast<int>(it->second.size());
  }
  l.action_dim = kActionDimsPerArm * world.num_robots();
  l.cameras = config.cameras;
  l.action_source = config.action_source;
  return l;
}

PolicyRolloutResult RunPolicyEpisode(LocalEpisode* ep, policy::Policy* pi, uint64_t seed,
                                     const PolicyRolloutOptions& o) {
  SAIL_THROW_UNLESS(o.speed > 0 && o.action_steps >= 1,
                    "policy rollout: bad speed or action steps");
  SAIL_THROW_UNLESS(pi->layout().cameras.empty(),
                    "policy rollout in-process runs low-dimensional policies (cameras need the "
                    "renderer; use the DDS runtime)");
  ep->Reset(seed);
  ep->set_gains(o.gains);
  policy::CheckLayoutMatches(pi->layout(),
                             WorldLayout(ep->world(), pi->config(), pi->layout().task));
  const policy::PolicyLayout& l = pi->layout();
  const int to = pi->config().obs_horizon;
  const int arms = ep->num_arms();
  const double interval = o.speed * kDemoPeriodS;
  const int steps = std::min(o.action_steps, pi->config().pred_horizon);

  PolicyRolloutResult result;
  std::deque<Eigen::VectorXd> history;  // the last T_o observation rows, one per action interval
  ObservationKeys previous;
  double inference_s = 0.0, t_start = 0.0;
  uint64_t call = 0;
  int executed = steps;  // actions of the current chunk already executed
  std::vector<std::unique_ptr<client::TrajectoryTarget>> refs;
  std::vector<client::ControlTarget> targets(static_cast<size_t>(arms));
  while (!ep->world().status().done()) {
    // One observation row per action interval, as the demos were sampled.
    ObservationKeys keys = ObserveKeys(ep->world(), previous.empty() ? nullptr : &previous);
    history.push_back(ObservationRow(keys, l));
    previous = std::move(keys);
    while (static_cast<int>(history.size()) > to) history.pop_front();
    if (executed >= steps) {
      // Predict a chunk from the last T_o rows (the first repeated at the start).
      policy::PolicyInput in;
      in.obs.resize(to, l.obs_dim);
      const int have = static_cast<int>(history.size());
      for (int k = 0; k < to; ++k)
        in.obs.row(k) = history[static_cast<size_t>(std::max(0, have - to + k))];
      const auto t0 = std::chrono::steady_clock::now();
      const policy::PolicyOutput out = pi->Predict(in, nullptr, 0.0, seed * 1000003 + call++);
      inference_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ++result.inferences;
      if (o.on_chunk) o.on_chunk(ep->time_s(), in, out);
      // Its first `steps` actions as waypoints k * interval from now.
      t_start = ep->time_s();
      refs.clear();
      for (int i = 0; i < arms; ++i) {
        std::vector<controller::TimedPose> poses;
        std::vector<double> widths;
        for (int k = 0; k <= steps && k < out.actions.rows(); ++k) {
          // PolicyOutput is column-major: copy the arm's action out first.
          const Eigen::VectorXd row =
              out.actions.row(k).segment(kActionDimsPerArm * i, kActionDimsPerArm);
          const double* a = row.data();
          poses.push_back({k * interval, UnpackPose(a)});
          const double open = ep->world().robot(i).description().gripper.max_width_m;
          widths.push_back(o.discrete_gripper ? (a[9] > open / 2 ? open : 0.0) : a[9]);
        }
        refs.push_back(
            std::make_unique<client::TrajectoryTarget>(poses, widths, 1.0, o.feed_forward));
      }
      executed = 0;
    }
    // Track the chunk for one interval.
    const double until = t_start + (executed + 1) * interval;
    while (!ep->world().status().done() && ep->time_s() < until - 1e-9) {
      for (int i = 0; i < arms; ++i) {
        targets[static_cast<size_t>(i)] = refs[static_cast<size_t>(i)]->At(ep->time_s() - t_start);
        targets[static_cast<size_t>(i)].gripper.speed_m_s = 0.15;
      }
      ep->Step(targets);
    }
    ++executed;
  }
  result.success = ep->world().status().success;
  result.time_s = ep->time_s();
  result.mean_inference_s = result.inferences ? inference_s / result.inferences : 0.0;
  return result;
}

}  // namespace sail::rollout
