// Camera frames over DDS from a server process: the configured rate in sim
// time, monotonically increasing stamps and sequence numbers, the right size,
// camera info that matches, and a slow subscriber that does not stall the
// server.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <functional>
#include <thread>

#include "sail/client/dds_camera.h"
#include "sail/protocol/topics.h"
#include "sail/robots/robot_model.h"
#include "server_fixture.h"

namespace sail {
namespace {

class CameraStreamTest : public testing::ServerProcessTest {
 protected:
  // Starts an episode (seed 2) and holds the Panda against gravity in
  // lockstep until sim time t_end_s, calling on_state with every state read
  // (the frames of its time have been sent by then).
  void HoldPanda(double t_end_s,
                 const std::function<void(const protocol::RobotStateMsg&)>& on_state) {
    client::EpisodeClient episode(*participant_, "franka_table");
    client::DdsRobot robot(*participant_, "franka_table", "panda");
    robot.SetEpisode(episode.Reset(2).episode);
    ASSERT_TRUE(robot.Connect(10.0));
    episode.Start();
    const auto model = robots::RobotModel::FromDescription(robots::LoadRobotDescription(
        std::string(SAIL_TEST_DATA_DIR) + "/robots/franka_panda/robot.yaml"));
    protocol::RobotStateMsg s;
    while (true) {
      ASSERT_TRUE(robot.read(&s, 5.0)) << "the server stopped answering";
      on_state(s);
      if (s.stamp_s >= t_end_s) break;
      const Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(s.q_rad.data(), 7);
      const Eigen::VectorXd g = model.GravityTorques(q);
      protocol::JointCommandMsg c;
      c.tick = s.tick;
      c.tau_nm.assign(g.data(), g.data() + 7);
      c.gripper_width_m = 0.08;
      robot.write(c);
    }
  }
};

TEST_F(CameraStreamTest, FramesArriveAtTheirRateWithoutStallingTheServer) {
  StartServer({"--render"});
  protocol::Subscriber<protocol::ImageMsg> front(
      *participant_, protocol::topics::Image("franka_table", "front"), protocol::Qos::kSensor);
  protocol::Subscriber<protocol::CameraInfoMsg> info(
      *participant_, protocol::topics::CameraInfo("franka_table", "front"), protocol::Qos::kSensor);
  // A slow subscriber of the wrist camera on its own participant: it takes a
  // frame every 200 ms (wall) and must not hold anything up.
  std::atomic<bool> stop{false};
  std::atomic<int> slow_frames{0};
  std::thread slow([&] {
    protocol::Participant p(domain_);
    protocol::Subscriber<protocol::ImageMsg> wrist(
        p, protocol::topics::Image("franka_table", "wrist"), protocol::Qos::kSensor);
    std::vector<protocol::ImageMsg> got;
    while (!stop) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      got.clear();
      slow_frames += wrist.Take(&got);
    }
  });

  // Drive 2 s of sim time in lockstep, collecting frames as they come.
  std::vector<protocol::ImageMsg> frames;
  const auto wall0 = std::chrono::steady_clock::now();
  HoldPanda(2.0, [&](const protocol::RobotStateMsg&) { front.Take(&frames); });
  if (HasFatalFailure()) {
    stop = true;
    slow.join();
    return;
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  front.Wait(0.5);
  front.Take(&frames);
  stop = true;
  slow.join();

  // The front camera runs at 30 Hz of sim time: 61 frames in [0, 2] s.
  ASSERT_GE(frames.size(), 50u) << "too many frames lost";
  uint64_t gaps = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    const auto& f = frames[i];
    EXPECT_EQ(f.width, 640u);
    EXPECT_EQ(f.height, 480u);
    EXPECT_EQ(f.encoding, "rgb8");
    EXPECT_EQ(f.data.size(), 640u * 480u * 3u);
    const double k = std::round(f.stamp_s * 30.0);
    EXPECT_NEAR(f.stamp_s, k / 30.0, 0.0011) << "frame " << i << " is not on the 30 Hz grid";
    if (i > 0) {
      EXPECT_GT(f.stamp_s, frames[i - 1].stamp_s);
      EXPECT_GT(f.seq, frames[i - 1].seq);
      gaps += f.seq - frames[i - 1].seq - 1;
    }
  }
  std::cerr << frames.size() << " front frames (" << gaps << " lost) in " << wall_s
            << " s wall for 2 s sim; slow "
            << "subscriber took " << slow_frames << "\n";
  EXPECT_EQ(frames.back().seq - frames.front().seq + 1,
            frames.size() + gaps);  // drops are visible as gaps
  EXPECT_GT(slow_frames.load(), 0);
  EXPECT_LT(slow_frames.load(), 120);  // it saw a fraction of the wrist camera's 60 Hz
  // Camera info describes the same camera.
  std::vector<protocol::CameraInfoMsg> infos;
  info.Take(&infos);
  ASSERT_FALSE(infos.empty());
  EXPECT_EQ(infos.back().width, 640u);
  EXPECT_NEAR(infos.back().cx, 320.0, 1e-9);
  EXPECT_GT(infos.back().fx, 100.0);
}

// With --ros --depth: the ROS clock, and each camera as a ROS camera driver
// publishes it (colour and depth images, each with its camera info, one
// optical frame), stamped with the captures of the contract's own frames.
TEST_F(CameraStreamTest, WithRosTheClockAndTheCamerasComeInRos2sLayouts) {
  StartServer({"--render", "--depth", "--ros"});
  using protocol::Qos;
  namespace topics = protocol::topics;
  protocol::Subscriber<protocol::RosClockMsg> clock(*participant_, topics::RosClock(),
                                                    Qos::kSensor);
  protocol::Subscriber<protocol::RosImageMsg> colour(
      *participant_, topics::RosImage("franka_table", "front"), Qos::kSensor);
  protocol::Subscriber<protocol::RosImageMsg> depth(
      *participant_, topics::RosDepthImage("franka_table", "front"), Qos::kSensor);
  protocol::Subscriber<protocol::RosCameraInfoMsg> colour_info(
      *participant_, topics::RosCameraInfo("franka_table", "front"), Qos::kSensor);
  protocol::Subscriber<protocol::RosCameraInfoMsg> depth_info(
      *participant_, topics::RosDepthCameraInfo("franka_table", "front"), Qos::kSensor);
  protocol::Subscriber<protocol::CameraInfoMsg> own_info(
      *participant_, topics::CameraInfo("franka_table", "front"), Qos::kSensor);
  std::vector<protocol::RosClockMsg> clocks;
  std::vector<protocol::RosImageMsg> images, depths;
  std::vector<protocol::RosCameraInfoMsg> colour_infos, depth_infos;
  std::vector<protocol::CameraInfoMsg> own_infos;
  HoldPanda(0.5, [&](const protocol::RobotStateMsg&) {
    clock.Take(&clocks);
    colour.Take(&images);
    depth.Take(&depths);
    colour_info.Take(&colour_infos);
    depth_info.Take(&depth_infos);
    own_info.Take(&own_infos);
  });
  ASSERT_FALSE(clocks.empty());
  ASSERT_FALSE(images.empty());
  ASSERT_FALSE(depths.empty());
  ASSERT_FALSE(colour_infos.empty());
  ASSERT_FALSE(depth_infos.empty());
  ASSERT_FALSE(own_infos.empty());
  const double t_s = clocks.back().sec + 1e-9 * clocks.back().nanosec;
  EXPECT_GT(t_s, 0.3);
  EXPECT_LE(t_s, 0.5 + 1e-9);
  const protocol::RosImageMsg& f = images.back();
  EXPECT_EQ(f.frame_id, "franka_table/front");
  EXPECT_EQ(f.encoding, "rgb8");
  EXPECT_EQ(f.step, f.width * 3);
  EXPECT_EQ(f.data.size(), static_cast<size_t>(f.step) * f.height);
  EXPECT_GT(f.sec + 1e-9 * f.nanosec, 0.0);
  // Depth: metres, the table and the robot hit, +Inf where nothing was.
  const protocol::RosImageMsg& d = depths.back();
  EXPECT_EQ(d.frame_id, f.frame_id);
  EXPECT_EQ(d.encoding, "32FC1");
  EXPECT_EQ(d.is_bigendian, 0);
  EXPECT_EQ(d.width, f.width);
  EXPECT_EQ(d.step, d.width * 4);
  ASSERT_EQ(d.data.size(), static_cast<size_t>(d.step) * d.height);
  int hits = 0;
  for (size_t i = 0; i < d.data.size(); i += 4) {
    float z;
    std::memcpy(&z, &d.data[i], sizeof z);
    ASSERT_TRUE(z > 0.0f) << "pixel " << i / 4 << ": " << z;
    if (std::isfinite(z)) ++hits;
  }
  EXPECT_GT(hits, static_cast<int>(d.width * d.height / 2)) << "the front camera sees the table";
  // The camera infos: the contract's intrinsics as K and P, the principal
  // point half a pixel over (ROS centres pixels on integers).
  const protocol::CameraInfoMsg& own = own_infos.back();
  for (const protocol::RosCameraInfoMsg* info : {&colour_infos.back(), &depth_infos.back()}) {
    EXPECT_EQ(info->frame_id, f.frame_id);
    EXPECT_EQ(info->width, own.width);
    EXPECT_EQ(info->height, own.height);
    EXPECT_EQ(info->k[0], own.fx);
    EXPECT_EQ(info->k[2], own.cx - 0.5);
    EXPECT_EQ(info->k[4], own.fy);
    EXPECT_EQ(info->k[5], own.cy - 0.5);
    EXPECT_EQ(info->p[0], own.fx);
    EXPECT_EQ(info->p[6], own.cy - 0.5);
    EXPECT_EQ(info->distortion_model, "plumb_bob");
  }
}

TEST_F(CameraStreamTest, AFrameDelayPublishesFramesLateWithTheirCaptureStamp) {
  // The front camera 100 ms late and one frame in ten dropped; the wrist
  // camera (60 Hz) on time.
  StartServer({"--render", "--camera-latency", "front:fixed_s=0.1,drop=0.1"});
  protocol::Subscriber<protocol::ImageMsg> front(
      *participant_, protocol::topics::Image("franka_table", "front"), protocol::Qos::kSensor);
  protocol::Subscriber<protocol::ImageMsg> wrist(
      *participant_, protocol::topics::Image("franka_table", "wrist"), protocol::Qos::kSensor);
  std::vector<protocol::ImageMsg> fronts, wrists, got;
  double newest_wrist_lead_s = -1.0;
  HoldPanda(1.0, [&](const protocol::RobotStateMsg& s) {
    got.clear();
    front.Take(&got);
    // A frame is published 100 ms after its capture, so while the robot
    // reports time t no front frame newer than t - 0.1 s can have been sent.
    for (const auto& f : got) EXPECT_LE(f.stamp_s, s.stamp_s - 0.1 + 1e-6) << "at " << s.stamp_s;
    fronts.insert(fronts.end(), got.begin(), got.end());
    got.clear();
    wrist.Take(&got);
    for (const auto& f : got)
      newest_wrist_lead_s = std::max(newest_wrist_lead_s, f.stamp_s - s.stamp_s + 0.1);
    wrists.insert(wrists.end(), got.begin(), got.end());
  });
  ASSERT_FALSE(HasFatalFailure());
  // 30 Hz over [0, 0.9] s published: 28 frames less about one in ten dropped
  // (and the odd one lost on the best-effort topic).
  EXPECT_GE(fronts.size(), 18u);
  EXPECT_LE(fronts.size(), 28u);
  uint64_t gaps = 0;
  for (size_t i = 1; i < fronts.size(); ++i) {
    EXPECT_GT(fronts[i].stamp_s, fronts[i - 1].stamp_s);
    gaps += fronts[i].seq - fronts[i - 1].seq - 1;
  }
  EXPECT_GE(gaps, 1u) << "drops are gaps in seq";
  // The undelayed camera's frames arrive while their time is current.
  EXPECT_GE(wrists.size(), 30u);
  EXPECT_GT(newest_wrist_lead_s, 0.05);
}

// Both sides measure the frame delay: the server the age of each frame it
// publishes, the client (DdsCamera) its age on arrival and the drops.
TEST_F(CameraStreamTest, BothSidesMeasureTheFrameDelayAndTheDrops) {
  StartServer({"--render", "--camera-latency", "front:fixed_s=0.1,drop=0.1"});
  client::DdsCamera front(*participant_, "franka_table", "front", 640, 480, 8);
  client::EpisodeClient status(*participant_, "franka_table");
  HoldPanda(1.0, [&](const protocol::RobotStateMsg& s) { front.Poll(s.stamp_s); });
  ASSERT_FALSE(HasFatalFailure());
  // Arrival: read after the state of its publication tick or the control
  // tick after it (2 ms control period).
  const protocol::StreamHealthMsg seen = front.health();
  EXPECT_EQ(seen.stream, "front/image");
  EXPECT_GE(seen.latency_median_s, 0.1 - 1e-9);
  EXPECT_LE(seen.latency_max_s, 0.102 + 1e-9);
  EXPECT_GE(seen.samples, 18u);
  EXPECT_GE(seen.dropped, 1u);
  EXPECT_EQ(front.frames().size(), 8u) << "the cache keeps its capacity";
  // Publication: exactly 100 ms after capture; the wrist camera on time.
  protocol::EpisodeStatusMsg st;
  ASSERT_TRUE(status.Latest(&st, 2.0));
  const protocol::StreamHealthMsg* sent = protocol::FindStream(st.streams, "front/image");
  ASSERT_NE(sent, nullptr);
  EXPECT_NEAR(sent->latency_median_s, 0.1, 1e-9);
  EXPECT_NEAR(sent->latency_max_s, 0.1, 1e-9);
  EXPECT_GE(sent->dropped, 1u);
  const protocol::StreamHealthMsg* wrist = protocol::FindStream(st.streams, "wrist/image");
  ASSERT_NE(wrist, nullptr);
  EXPECT_NEAR(wrist->latency_max_s, 0.0, 1e-9);
  EXPECT_GT(wrist->samples, 30u);
}

}  // namespace
}  // namespace sail
