// The policy runtime as a DDS client of a lockstep server: SAIL with a
// stand-in policy runs the same episode over the topic contract as in
// process (same success, duration, inferences, guidance and tool path), and
// a client without a server fails with a message saying so.
#include <gtest/gtest.h>

#include <chrono>

#include <cstdio>
#include <optional>

#include "../rollout/demo_oracle.h"
#include "sail/client/dds_episode.h"
#include "sail/client/policy_runtime.h"
#include "sail/common/check.h"
#include "sail/policy/observation_keys.h"
#include "sail/rollout/demos.h"
#include "server_fixture.h"

namespace sail {
namespace {

using client::PolicyRolloutResult;
using rollout::DemoOracle;

// Lift, and a demo of seed 4 in process for the stand-in policy.
class PolicyOverDds : public testing::ServerProcessTest {
 protected:
  PolicyOverDds() {
    config_.obs_keys = {"robot0_eef_pos", "object"};
    config_.action_source = policy::ActionSource::kReached;
  }
  // Collected on first use (not every test needs it).
  const dataset::Demo& demo() {
    if (!demo_) demo_ = rollout::CollectDemo(&local_, "lift", 4, {});
    return *demo_;
  }
  const worlds::WorldSpec spec_ =
      worlds::LoadWorldSpec(std::string(SAIL_TEST_DATA_DIR) + "/worlds/lift.yaml");
  rollout::LocalEpisode local_{spec_, controller::TeleopGains()};
  std::optional<dataset::Demo> demo_;
  policy::PolicyConfig config_;
};

TEST_F(PolicyOverDds, SailRunsTheSameEpisodeAsInProcess) {
  // Object poses at the control rate (500 Hz), as the in-process runtime sees them.
  StartServer({"--world", "lift", "--clock", "lockstep", "--object-rate-hz", "500"});
  const dataset::Demo& demo = this->demo();
  ASSERT_TRUE(demo.success);
  const policy::PolicyLayout layout = rollout::WorldLayout(local_.world(), config_, "lift");
  client::PolicyRolloutOptions o;
  o.method = client::MethodByName("sail", 0.5);
  o.inference_delay_s = 0.1;
  o.record = true;

  DemoOracle in_process(demo, layout, config_);
  const PolicyRolloutResult a = client::RunPolicyEpisode(&local_, &in_process, 4, o);
  ASSERT_TRUE(a.success);

  client::DdsEpisode remote(*participant_, spec_, controller::TeleopGains());
  DemoOracle over_dds(demo, layout, config_);
  const PolicyRolloutResult b = client::RunPolicyEpisode(&remote, &over_dds, 4, o);
  EXPECT_TRUE(b.success);
  // The server judges success after the tick that achieves it, the
  // in-process loop after the control period: at most one period apart.
  EXPECT_NEAR(b.time_s, a.time_s, remote.control_dt_s() + 1e-9);
  EXPECT_EQ(b.inferences, a.inferences);
  EXPECT_EQ(b.guided_inferences, a.guided_inferences);
  EXPECT_EQ(b.schedule.exhaustions, a.schedule.exhaustions);
  EXPECT_EQ(remote.late_object_states(), 0);
  const size_t n = std::min(a.tool_positions_m.size(), b.tool_positions_m.size());
  ASSERT_GT(n, 100u);
  double worst_m = 0.0;
  for (size_t k = 0; k < n; ++k)
    worst_m = std::max(worst_m, (a.tool_positions_m[k] - b.tool_positions_m[k]).norm());
  EXPECT_LT(worst_m, 1e-6) << "tool paths in process and over DDS differ";
  EXPECT_GE(remote.steps(), static_cast<long long>(n) - 1);  // every state was answered here

  // A second episode on the same client and server (reset, start, run)
  // repeats the first.
  DemoOracle again(demo, layout, config_);
  const PolicyRolloutResult c = client::RunPolicyEpisode(&remote, &again, 4, o);
  EXPECT_EQ(c.success, b.success);
  EXPECT_EQ(c.time_s, b.time_s);
  EXPECT_EQ(c.inferences, b.inferences);
  ASSERT_EQ(c.tool_positions_m.size(), b.tool_positions_m.size());
  EXPECT_EQ(c.tool_positions_m.back(), b.tool_positions_m.back());
  std::printf(
      "in process %.3f s, over DDS %.3f s, %d inferences (%d guided), %lld DDS steps, "
      "largest path difference %.2e m\n",
      a.time_s, b.time_s, a.inferences, a.guided_inferences, remote.steps(), worst_m);
}

// A served Mug Cleanup: the client observes the drawer's slide
// (articulation_q, from ObjectStates_.joints) where the world in process has
// it for the same seed, and the operator sees it by name.
TEST_F(PolicyOverDds, AnArticulatedJointIsObservedOverDdsAsInProcess) {
  StartServer({"--world", "mug_cleanup", "--clock", "lockstep"});
  const worlds::WorldSpec spec =
      worlds::LoadWorldSpec(std::string(SAIL_TEST_DATA_DIR) + "/worlds/mug_cleanup.yaml");
  rollout::LocalEpisode local(spec, controller::TeleopGains());
  client::DdsEpisode remote(*participant_, spec, controller::TeleopGains());
  for (const uint64_t seed : {5u, 6u}) {
    local.Reset(seed);
    remote.Reset(seed);
    const client::ObservationValues a = local.ObserveValues(nullptr);
    const client::ObservationValues b = remote.ObserveValues(nullptr);
    ASSERT_TRUE(a.count(policy::kArticulationKey) && b.count(policy::kArticulationKey));
    EXPECT_EQ(b.at(policy::kArticulationKey), a.at(policy::kArticulationKey)) << seed;
    EXPECT_GT(a.at(policy::kArticulationKey)[0], 0.0) << "the seed opens the drawer a little";
    EXPECT_EQ(remote.Observe().Joint("cabinet/drawer_slide"), a.at(policy::kArticulationKey)[0]);
  }
}

// A served Folding Cloth: the client observes the cloth's corners
// (cloth_corners, from ObjectStates_.cloth_points) where the world in
// process has them for the same seed.
TEST_F(PolicyOverDds, AClothsCornersAreObservedOverDdsAsInProcess) {
  StartServer({"--world", "folding_cloth", "--clock", "lockstep"});
  const worlds::WorldSpec spec =
      worlds::LoadWorldSpec(std::string(SAIL_TEST_DATA_DIR) + "/worlds/folding_cloth.yaml");
  rollout::LocalEpisode local(spec, controller::TeleopGains());
  client::DdsEpisode remote(*participant_, spec, controller::TeleopGains());
  local.Reset(8);
  remote.Reset(8);
  const client::ObservationValues a = local.ObserveValues(nullptr);
  const client::ObservationValues b = remote.ObserveValues(nullptr);
  ASSERT_TRUE(a.count(policy::kClothCornersKey)) << "in process";
  ASSERT_TRUE(b.count(policy::kClothCornersKey)) << "over DDS";
  ASSERT_EQ(a.at(policy::kClothCornersKey).size(), 12);
  EXPECT_EQ(b.at(policy::kClothCornersKey), a.at(policy::kClothCornersKey));
  EXPECT_EQ(remote.Observe().ClothPoint("cloth/c11"), local.Observe().ClothPoint("cloth/c11"));
}

// A served Wiping Board: the client observes the line (marks, from
// ObjectStates_.marks) where the world in process lays it for the same seed.
TEST_F(PolicyOverDds, ABoardsMarksAreObservedOverDdsAsInProcess) {
  StartServer({"--world", "wiping_board", "--clock", "lockstep"});
  const worlds::WorldSpec spec =
      worlds::LoadWorldSpec(std::string(SAIL_TEST_DATA_DIR) + "/worlds/wiping_board.yaml");
  rollout::LocalEpisode local(spec, controller::TeleopGains());
  client::DdsEpisode remote(*participant_, spec, controller::TeleopGains());
  local.Reset(6);
  remote.Reset(6);
  const client::ObservationValues a = local.ObserveValues(nullptr);
  const client::ObservationValues b = remote.ObserveValues(nullptr);
  ASSERT_TRUE(a.count(policy::kMarksKey)) << "in process";
  ASSERT_TRUE(b.count(policy::kMarksKey)) << "over DDS";
  ASSERT_EQ(a.at(policy::kMarksKey).size(), policy::kMarkValues);
  EXPECT_EQ(b.at(policy::kMarksKey), a.at(policy::kMarksKey));
  EXPECT_EQ(remote.Observe().Mark("line").end_m, local.Observe().Mark("line").end_m);
}

// Hardware-in-the-loop rehearsal: a real-time server, inference on its own
// thread. Each prediction takes 0.35 s of wall time, longer than the
// server's 0.3 s watchdog: a runtime that blocked its control loop on
// inference would have its robot held; this one keeps tracking.
TEST_F(PolicyOverDds, RealTimeInferenceRunsBesideTheControlLoop) {
  StartServer({"--world", "lift", "--clock", "realtime", "--object-rate-hz", "500"}, 0.3);
  ASSERT_TRUE(demo().success);
  DemoOracle slow(demo(), rollout::WorldLayout(local_.world(), config_, "lift"), config_);
  slow.sleep_s = 0.35;
  client::PolicyRolloutOptions o;
  o.method = client::MethodByName("sail", 0.5);
  o.async_inference = true;
  o.record = true;
  EXPECT_THROW(client::RunPolicyEpisode(&local_, &slow, 4, o), Error)
      << "in process the world waits; asynchronous inference is refused";
  client::DdsEpisodeConfig dc;
  dc.object_wait_s = 0.002;
  client::DdsEpisode remote(*participant_, spec_, controller::TeleopGains(), dc);
  const PolicyRolloutResult r = client::RunPolicyEpisode(&remote, &slow, 4, o);
  EXPECT_TRUE(r.success);
  EXPECT_GE(r.inferences, 5);
  ASSERT_EQ(static_cast<int>(r.chunks.size()), r.inferences);
  // Chunks arrive when the inference is done, 0.35 s of wall time later:
  // as much sim time on an idle machine, less on a loaded one, where the
  // real-time server falls behind the wall clock rather than catch up.
  for (const auto& c : r.chunks) EXPECT_GE(c.t_arrive_s - c.t_obs_s, 0.1) << c.t_obs_s;
  // The client reports it: every inference's wall time, and the state stream.
  const protocol::ClientHealthMsg h = remote.health();
  const protocol::StreamHealthMsg* inference = protocol::FindStream(h.streams, "inference");
  ASSERT_NE(inference, nullptr);
  EXPECT_EQ(inference->samples, static_cast<uint64_t>(r.inferences));
  EXPECT_GE(inference->latency_median_s, 0.35);
  ASSERT_NE(protocol::FindStream(h.streams, "panda/state"), nullptr);
  // The robot kept moving meanwhile: once the schedule knew what inference
  // costs, the plan did not run out (the first chunk was planned blind).
  EXPECT_LE(r.schedule.exhaustions, 2);
  std::printf("real time: %.2f s, %d inferences, %d exhaustions, mean inference %.0f ms\n",
              r.time_s, r.inferences, r.schedule.exhaustions, 1e3 * r.mean_inference_s);
}

TEST_F(PolicyOverDds, WithoutAServerTheClientSaysSo) {
  participant_ = std::make_unique<protocol::Participant>(domain_);
  client::DdsEpisodeConfig c;
  c.connect_timeout_s = 0.5;
  client::DdsEpisode remote(*participant_, spec_, controller::TeleopGains(), c);
  try {
    remote.Reset(1);
    FAIL() << "an episode started without a server";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is the server running"), std::string::npos) << e.what();
  }
}

// A client that started its server waits long for a slow start, but not
// once the server has gone.
TEST_F(PolicyOverDds, AClientStopsWaitingOnceItsServerHasGone) {
  participant_ = std::make_unique<protocol::Participant>(domain_);
  client::DdsEpisodeConfig c;
  c.connect_timeout_s = 60.0;
  int asked = 0;
  c.server_alive = [&asked] { return ++asked < 3; };
  client::DdsEpisode remote(*participant_, spec_, controller::TeleopGains(), c);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_THROW(remote.Reset(1), Error);
  EXPECT_EQ(asked, 3);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0);
}

}  // namespace
}  // namespace sail
