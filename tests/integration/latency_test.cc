// Injected latency in lockstep, tick-exact, against a server process: a 30 ms
// state delay shows the client exactly the state of 30 ms earlier; a 5 ms
// command delay applies each command exactly 5 ticks late.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "sail/protocol/topics.h"
#include "sail/robots/robot_model.h"
#include "server_fixture.h"

namespace sail {
namespace {

class LatencyTest : public testing::ServerProcessTest {
 protected:
  // franka_table with a command every tick (1 kHz control).
  std::string World() {
    const std::string path = "/tmp/sail_latency_world_" + std::to_string(::getpid()) + ".yaml";
    std::ifstream in(std::string(SAIL_TEST_DATA_DIR) + "/worlds/franka_table.yaml");
    std::stringstream text;
    text << in.rdbuf();
    std::string s = text.str();
    const auto at = s.find("control_period_ticks: 2");
    EXPECT_NE(at, std::string::npos);
    s.replace(at, std::string("control_period_ticks: 2").size(), "control_period_ticks: 1");
    std::ofstream(path) << s;
    return path;
  }

  // Open-loop torques that depend on the tick only, so two runs apply the
  // same commands whatever the client sees. Returns every received state by tick.
  // The gripper is commanded open, then closed from tick close_at on.
  std::map<int64_t, protocol::RobotStateMsg> Run(const std::vector<std::string>& latency, int ticks,
                                                 int64_t close_at = 1 << 30) {
    std::vector<std::string> args = {"--world", World()};
    args.insert(args.end(), latency.begin(), latency.end());
    StartServer(args);
    client::EpisodeClient episode(*participant_, "franka_table");
    client::DdsRobot robot(*participant_, "franka_table", "panda");
    robot.set_tick_period_s(0.001);
    robot.SetEpisode(episode.Reset(4).episode);
    EXPECT_TRUE(robot.Connect(10.0));
    episode.Start();
    const Eigen::VectorXd g =
        panda_.GravityTorques(robots::LoadRobotDescription(std::string(SAIL_TEST_DATA_DIR) +
                                                           "/robots/franka_panda/robot.yaml")
                                  .home_q_rad);
    std::map<int64_t, protocol::RobotStateMsg> seen;
    protocol::RobotStateMsg s;
    while (true) {
      if (!robot.read(&s, 2.0)) {
        robot.RepeatLast();
        continue;
      }
      seen[s.tick] = s;
      if (s.tick >= ticks) break;
      protocol::JointCommandMsg c;
      c.tick = s.tick;
      c.stamp_s = s.stamp_s;
      c.tau_nm.assign(g.data(), g.data() + g.size());
      c.tau_nm[0] += 3.0 * std::sin(0.02 * static_cast<double>(s.tick));
      c.gripper_width_m = s.tick >= close_at ? 0.0 : 0.08;
      robot.write(c);
    }
    // What both sides measured, per stream.
    client_streams_ = robot.stream_health();
    server_streams_.clear();
    protocol::EpisodeStatusMsg status;
    if (episode.Latest(&status, 1.0)) server_streams_ = status.streams;
    server_.reset();
    participant_.reset();
    return seen;
  }

  // The median latency a side measured on `stream` (-1 when not reported).
  static double Median(const std::vector<protocol::StreamHealthMsg>& streams,
                       const std::string& stream) {
    const protocol::StreamHealthMsg* s = protocol::FindStream(streams, stream);
    return s ? s->latency_median_s : -1.0;
  }
  std::vector<protocol::StreamHealthMsg> client_streams_, server_streams_;

  robots::RobotModel panda_ = robots::RobotModel::FromDescription(robots::LoadRobotDescription(
      std::string(SAIL_TEST_DATA_DIR) + "/robots/franka_panda/robot.yaml"));
};

TEST_F(LatencyTest, AStateDelayOf30msShowsExactlyTheStateOf30msEarlier) {
  const auto plain = Run({}, 200);
  const auto delayed = Run({"--state-latency", "fixed_s=0.03"}, 200);
  int compared = 0;
  for (int64_t k = 30; k <= 200; ++k) {
    ASSERT_TRUE(delayed.count(k) && plain.count(k - 30)) << k;
    const auto& d = delayed.at(k);
    const auto& p = plain.at(k - 30);
    EXPECT_EQ(d.q_rad, p.q_rad) << "tick " << k;  // bit-identical
    EXPECT_EQ(d.qd_rad_s, p.qd_rad_s) << "tick " << k;
    EXPECT_DOUBLE_EQ(d.stamp_s, p.stamp_s) << "tick " << k;  // stamped when measured
    ++compared;
  }
  EXPECT_EQ(compared, 171);
  EXPECT_DOUBLE_EQ(delayed.at(10).stamp_s,
                   0.0);  // before the first sample arrives: the initial state
  // Both sides measured the state delay; sensing to actuation includes it
  // (a command answers a state measured 30 ms before it acts).
  EXPECT_NEAR(Median(server_streams_, "panda/state"), 0.03, 1e-9);
  EXPECT_NEAR(Median(client_streams_, "panda/state"), 0.03, 1e-9);
  EXPECT_NEAR(Median(server_streams_, "panda/command"), 0.03, 1e-9);
}

TEST_F(LatencyTest, ACommandDelayOf5msAppliesEachCommandExactly5TicksLate) {
  const auto plain = Run({}, 200);
  const auto delayed = Run({"--command-latency", "fixed_s=0.005"}, 200);
  // tau_nm in the state of tick k is what acted during tick k - 1: without
  // delay the command of tick k - 1, with 5 ticks of delay that of k - 6.
  for (int64_t k = 20; k <= 200; ++k) {
    ASSERT_TRUE(delayed.count(k) && plain.count(k - 5)) << k;
    EXPECT_EQ(delayed.at(k).tau_nm, plain.at(k - 5).tau_nm) << "tick " << k;
  }
  // The server measured it, on the gripper too (it goes with the command).
  EXPECT_NEAR(Median(server_streams_, "panda/command"), 0.005, 1e-9);
  EXPECT_NEAR(Median(server_streams_, "panda/gripper"), 0.005, 1e-9);
  EXPECT_NEAR(Median(server_streams_, "panda/state"), 0.0, 1e-9);
}

TEST_F(LatencyTest, AGripperDelayOf20msMovesOnlyTheGripperCommand) {
  const auto plain = Run({}, 200, 50);
  const auto delayed = Run({"--gripper-latency", "fixed_s=0.02"}, 200, 50);
  // The close command of tick 50 acts from tick 70: the set-point the servo
  // drives follows the undelayed one exactly 20 ticks late.
  EXPECT_DOUBLE_EQ(delayed.at(60).gripper_setpoint_m, plain.at(50).gripper_setpoint_m);
  EXPECT_LT(plain.at(60).gripper_setpoint_m, plain.at(50).gripper_setpoint_m);
  for (int64_t k = 20; k <= 200; ++k)
    EXPECT_DOUBLE_EQ(delayed.at(k).gripper_setpoint_m, plain.at(k - 20).gripper_setpoint_m)
        << "tick " << k;
  // The torques are not delayed: the same command acted at every tick.
  for (int64_t k = 1; k <= 200; ++k)
    EXPECT_EQ(delayed.at(k).tau_nm, plain.at(k).tau_nm) << "tick " << k;
  EXPECT_NEAR(Median(server_streams_, "panda/gripper"), 0.02, 1e-9);
  EXPECT_NEAR(Median(server_streams_, "panda/command"), 0.0, 1e-9);
}

TEST_F(LatencyTest, JitterAndDropsRepeatWithTheSameSeed) {
  const std::vector<std::string> latency = {
      "--state-latency", "fixed_s=0.01,uniform_s=0.01,drop=0.1", "--command-latency",
      "fixed_s=0.002,normal_s=0.002,drop=0.05"};
  const auto a = Run(latency, 150), b = Run(latency, 150);
  ASSERT_EQ(a.size(), b.size());
  int stale = 0;
  for (const auto& [tick, s] : a) {
    ASSERT_TRUE(b.count(tick));
    EXPECT_EQ(s.q_rad, b.at(tick).q_rad) << "tick " << tick;
    EXPECT_DOUBLE_EQ(s.stamp_s, b.at(tick).stamp_s) << "tick " << tick;
    stale += s.stamp_s < 0.001 * static_cast<double>(tick) -
                             0.0105;  // older than the fixed part + jitter bound
  }
  EXPECT_GT(stale, 0) << "drops should sometimes leave an older state in place";
}

TEST_F(LatencyTest, BadLatencySpecsStopTheServerWithAReason) {
  testing::ChildProcess bad(
      {SAIL_EXECUTABLE, "server", "--state-latency", "fixed_s=-1", "--duration-s", "1"},
      log_ + ".bad");
  ASSERT_TRUE(bad.Wait(20.0));
  EXPECT_NE(bad.exit_code(), 0);
  EXPECT_NE(bad.log().find("stream 'state': fixed delay must be in [0, 60] s"), std::string::npos)
      << bad.log();
  testing::ChildProcess camera({SAIL_EXECUTABLE, "server", "--render", "--camera-latency",
                                "side:fixed_s=0.1", "--duration-s", "1"},
                               log_ + ".camera");
  ASSERT_TRUE(camera.Wait(20.0));
  EXPECT_NE(camera.exit_code(), 0);
  EXPECT_NE(camera.log().find("camera latency for 'side': world 'franka_table' has no such camera"),
            std::string::npos)
      << camera.log();
}

// Real time: the injected delays are on top of what the machine costs, and
// the statistics both sides report include them (tolerant bounds).
TEST_F(LatencyTest, RealTimeLatencyStatisticsIncludeTheInjectedDelay) {
  StartServer({"--clock", "realtime", "--state-latency", "fixed_s=0.02", "--command-latency",
               "fixed_s=0.01"});
  client::EpisodeClient status(*participant_, "franka_table");
  protocol::EpisodeStatusMsg first;
  ASSERT_TRUE(status.Latest(&first, 20.0)) << "the server did not come up";
  testing::ChildProcess client(
      {SAIL_EXECUTABLE, "client", "--domain", std::to_string(domain_.domain_id), "--clock",
       "realtime", "--duration-s", "1.5", "--controller", "high", "--client-name", "rt-test"},
      log_ + ".rt_client.log");
  // The client publishes what it experiences while it runs.
  protocol::Subscriber<protocol::ClientHealthMsg> health(
      *participant_, protocol::topics::ClientHealth("franka_table"),
      protocol::Qos::kLatchedPerWriter);
  std::vector<protocol::ClientHealthMsg> reports, got;
  const auto start = std::chrono::steady_clock::now();
  while (client.running() && std::chrono::steady_clock::now() - start < std::chrono::seconds(30)) {
    got.clear();
    health.Take(&got);
    reports.insert(reports.end(), got.begin(), got.end());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(client.Wait(5.0));
  ASSERT_EQ(client.exit_code(), 0) << client.log();
  ASSERT_FALSE(reports.empty()) << "no ClientHealth report";
  EXPECT_EQ(reports.back().client, "rt-test");
  const protocol::StreamHealthMsg* age =
      protocol::FindStream(reports.back().streams, "panda/state");
  ASSERT_NE(age, nullptr);
  EXPECT_NEAR(age->latency_median_s, 0.02, 1e-9) << "the injected state delay, in sim time";
  EXPECT_GT(age->samples, 100u);
  const std::string out = client.log();
  // "actuation latency (server): median 32.000 ms, p99 ..."
  const auto at = out.find("actuation latency (server): median ");
  ASSERT_NE(at, std::string::npos) << out;
  const double median_ms = std::stod(out.substr(at + 35));
  EXPECT_GE(median_ms, 30.0 - 1e-6) << "20 ms state + 10 ms command delay, at least";
  EXPECT_LT(median_ms, 30.0 + 60.0) << "the machine's own part should be small";
  const auto st = out.find("state stream (client): ");
  ASSERT_NE(st, std::string::npos) << out;
  EXPECT_GT(std::stoi(out.substr(st + 23)), 300) << "states at 500 Hz over 1.5 s";
  // The per-stream table has both sides.
  EXPECT_NE(out.find("panda/state_interarrival     client"), std::string::npos) << out;
  EXPECT_NE(out.find("panda/command                server"), std::string::npos) << out;
}

// The comma-separated fields of a line of sweep.csv.
std::vector<std::string> CsvFields(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  for (std::string v; std::getline(ss, v, ',');) f.push_back(v);
  return f;
}

// `sail sweep`: a server child per delay, a circle client, CSV and plot.
TEST_F(LatencyTest, TheSweepReportsTrackingAgainstDelay) {
  const std::string out = log_ + ".sweep";
  testing::ChildProcess sweep({SAIL_EXECUTABLE, "sweep", "--delays-ms", "0,50", "--controllers",
                               "high", "--domain", std::to_string(domain_.domain_id), "--out", out},
                              log_ + ".sweep.log");
  ASSERT_TRUE(sweep.Wait(120.0));
  ASSERT_EQ(sweep.exit_code(), 0) << sweep.log();
  std::ifstream csv(out + "/sweep.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("stream,delay_ms,controller,", 0), 0u) << header;
  std::vector<double> rms;
  while (std::getline(csv, line)) {
    const std::vector<std::string> f = CsvFields(line);
    ASSERT_GE(f.size(), 6u) << line;
    EXPECT_EQ(f[0], "command");
    EXPECT_EQ(f[2], "high");
    rms.push_back(std::stod(f[5]));
  }
  ASSERT_EQ(rms.size(), 2u);
  // Without delay the high-gain loop tracks the circle within millimetres;
  // 50 ms of actuation delay makes it unstable.
  EXPECT_LT(rms[0], 10.0);
  EXPECT_GT(rms[1], 10.0 * rms[0]);
  EXPECT_GT(std::filesystem::file_size(out + "/sweep.png"), 1000u);
  testing::ChildProcess bad({SAIL_EXECUTABLE, "sweep", "--stream", "camera", "--out", out},
                            log_ + ".sweep_bad.log");
  ASSERT_TRUE(bad.Wait(20.0));
  EXPECT_NE(bad.exit_code(), 0);
  EXPECT_NE(bad.log().find("--stream must be 'command', 'state', 'gripper' or 'inference'"),
            std::string::npos)
      << bad.log();
  std::filesystem::remove_all(out);
}

// `sail sweep --robot-security`: servers and clients of one robot CA track
// exactly as on an open domain (lockstep), and missing keys are named.
TEST_F(LatencyTest, ASecuredSweepTracksAsAnOpenOne) {
  const std::string keys = log_ + ".keys";
  std::filesystem::remove_all(keys);
  ASSERT_EQ(std::system((std::string(SAIL_TEST_DATA_DIR) + "/scripts/make-robot-keys.sh " + keys +
                         " server:server commander:commander >/dev/null")
                            .c_str()),
            0);
  auto sweep = [&](const std::vector<std::string>& extra, const std::string& name) {
    std::vector<std::string> argv = {
        SAIL_EXECUTABLE, "sweep",          "--delays-ms", "10",
        "--controllers", "high",           "--domain",    std::to_string(domain_.domain_id),
        "--out",         log_ + "." + name};
    argv.insert(argv.end(), extra.begin(), extra.end());
    testing::ChildProcess p(argv, log_ + "." + name + ".log");
    EXPECT_TRUE(p.Wait(120.0));
    std::ifstream csv(log_ + "." + name + "/sweep.csv");
    std::string header, line;
    std::getline(csv, header);
    std::getline(csv, line);
    return std::make_pair(p.exit_code(), line + "\n" + p.log());
  };
  const auto open = sweep({}, "open");
  const auto secured = sweep({"--robot-security", keys}, "secured");
  ASSERT_EQ(open.first, 0) << open.second;
  ASSERT_EQ(secured.first, 0) << secured.second;
  const std::vector<std::string> a = CsvFields(open.second.substr(0, open.second.find('\n')));
  const std::vector<std::string> b = CsvFields(secured.second.substr(0, secured.second.find('\n')));
  ASSERT_GE(a.size(), 10u);
  EXPECT_EQ(a.back(), "\"\"") << "the open sweep did not finish: " << open.second;
  EXPECT_EQ(a, b) << "a secured sweep tracked otherwise";
  // Its server ran with the keys, and the client with the commander's (an
  // open client never matches a secured server).
  std::ifstream server_log(log_ + ".secured/server.log");
  const std::string served((std::istreambuf_iterator<char>(server_log)),
                           std::istreambuf_iterator<char>());
  EXPECT_NE(served.find("secured, keys " + keys + "/server"), std::string::npos) << served;
  std::filesystem::remove_all(keys + "/commander");
  const auto missing = sweep({"--robot-security", keys}, "missing");
  EXPECT_NE(missing.first, 0);
  EXPECT_NE(missing.second.find("no key bundle " + keys + "/commander"), std::string::npos)
      << missing.second;
  std::filesystem::remove_all(keys);
}

// `sail sweep --stream inference`: the evaluation runner per delay on the
// shipped Lift checkpoint, success rate against delay.
TEST_F(LatencyTest, TheInferenceSweepReportsSuccessAgainstDelay) {
  const std::string out = log_ + ".sweep_inference";
  // SAIL on Lift, one episode per delay, in process.
  const auto sweep_args = [](const std::string& delays_ms, const std::string& to) {
    return std::vector<std::string>{
        SAIL_EXECUTABLE, "sweep",
        "--stream",      "inference",
        "--task",        "lift",
        "--methods",     "sail",
        "--delays-ms",   delays_ms,
        "--seeds",       "1",
        "--transport",   "process",
        "--workers",     "1",
        "--policies",    std::string(SAIL_TEST_DATA_DIR) + "/policy/checkpoints",
        "--out",         to};
  };
  testing::ChildProcess sweep(sweep_args("0,100", out), log_ + ".sweep_inference.log");
  ASSERT_TRUE(sweep.Wait(300.0));
  ASSERT_EQ(sweep.exit_code(), 0) << sweep.log();
  std::ifstream csv(out + "/sweep.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("stream,delay_ms,task,method,", 0), 0u) << header;
  std::vector<std::string> delays;
  while (std::getline(csv, line)) {
    const std::vector<std::string> f = CsvFields(line);
    ASSERT_GE(f.size(), 8u) << line;
    EXPECT_EQ(f[2], "lift");
    EXPECT_EQ(f[3], "sail");
    EXPECT_EQ(f[5], "1");  // one episode per point
    const double sr = std::stod(f[7]);
    EXPECT_TRUE(sr == 0.0 || sr == 1.0) << line;
    delays.push_back(f[1]);
  }
  EXPECT_EQ(delays, (std::vector<std::string>{"0", "100"}));
  EXPECT_GT(std::filesystem::file_size(out + "/sweep.png"), 1000u);
  // One results file per delay: a rerun resumes instead of repeating.
  EXPECT_TRUE(std::filesystem::exists(out + "/inference_100ms.jsonl"));
  std::filesystem::remove_all(out);

  // 150 ms at c 0.5 spans 6 intervals, more than SAIL's guidance conditions
  // on: the sweep refuses before its first point runs.
  const std::string refused = log_ + ".sweep_inference_refused";
  testing::ChildProcess stale(sweep_args("0,150", refused), log_ + ".sweep_inference_refused.log");
  ASSERT_TRUE(stale.Wait(60.0));
  EXPECT_NE(stale.exit_code(), 0);
  EXPECT_NE(stale.log().find("spans 6 action intervals"), std::string::npos) << stale.log();
  EXPECT_FALSE(std::filesystem::exists(refused + "/inference_0ms.jsonl"));
  std::filesystem::remove_all(refused);
}

}  // namespace
}  // namespace sail
