// The evaluation runner end to end: a (barely trained) policy evaluated on
// server/client pairs over DDS with two workers gives the same episodes as
// in process, a rerun runs nothing, and a record cut off by an interruption
// is run again with the same result. Remote workers (`sail worker` over the
// evaluation channel) give the same records, a lost one's episode runs
// again elsewhere, and one with other checkpoints refuses and says why.
// Pairs secured with robot keys run the same episodes.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "process.h"
#include "sail/client/policy_runtime.h"
#include "sail/common/check.h"
#include "sail/common/data_paths.h"
#include "sail/dataset/dataset.h"
#include "sail/eval/remote.h"
#include "sail/eval/runner.h"
#include "sail/policy/trainer.h"
#include "sail/protocol/dds.h"
#include "sail/protocol/topics.h"
#include "sail/rollout/demos.h"

namespace sail {
namespace {

namespace fs = std::filesystem;

// A lift policy from two demos and a few training steps: it moves, it
// rarely succeeds; what matters here is that it is a real checkpoint.
// Written to <root>/lift_<name> (name: the action source, or e.g.
// "commanded_weak"), trained on `source` actions.
std::string TinyLiftPolicy(const std::string& root, const std::string& source = "reached",
                           const std::string& name = "reached") {
  const std::string data = root + "/lift.hdf5";
  if (!fs::exists(data)) {
    rollout::LocalEpisode ep(worlds::LoadWorldSpec("lift"), controller::TeleopGains());
    dataset::DatasetWriter w(data, rollout::EnvArgsJson(ep.world(), "lift", {}));
    for (uint64_t seed : {1, 2}) w.Append(rollout::CollectDemo(&ep, "lift", seed, {}));
  }
  policy::PolicyConfig c;
  c.obs_keys = {"robot0_eef_pos", "robot0_gripper_width", "object"};
  c.action_source = ParseEnum<policy::ActionSource>(source);
  c.down_dims = {16, 32};
  c.train_steps = 3;
  c.batch_size = 4;
  c.warmup_steps = 1;
  c.val_fraction = 0.0;
  c.threads = 1;
  c.critical_labels = policy::CriticalLabels::kGripper;
  policy::TrainPolicy(policy::TrainingSet::Load(data, c), c, root + "/lift_" + name, false);
  return root;
}

// An empty directory of this test process under the temp directory.
std::string FreshDir(const std::string& prefix) {
  const std::string root =
      (fs::temp_directory_path() / (prefix + std::to_string(::getpid()))).string();
  fs::remove_all(root);
  fs::create_directories(root);
  return root;
}

// One scenario of Lift with `method`, results under `root`.
eval::EvalConfig OneLiftScenario(const std::string& root, const std::string& method) {
  eval::EvalConfig c;
  c.tasks = {"lift"};
  c.methods = {method};
  c.scenarios = 1;
  c.workers = 1;
  c.results_path = root + "/results.jsonl";
  return c;
}

// Records of a results file, none when it does not exist.
std::vector<eval::EpisodeRecord> LoadResultsOrEmpty(const std::string& path) {
  return fs::exists(path) ? eval::LoadResults(path) : std::vector<eval::EpisodeRecord>{};
}

std::vector<std::string> Lines(const std::string& path) {
  std::vector<std::string> out;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(line);
  return out;
}

TEST(EvalRunner, OverDdsWithTwoWorkersAsInProcessAndResumable) {
  const std::string root = FreshDir("sail_eval_test_");
  eval::EvalConfig c = OneLiftScenario(root, "sail");
  c.trials = 2;
  c.delay_s = 0.1;
  c.policies_dir = TinyLiftPolicy(root);
  c.server_executable = SAIL_EXECUTABLE;
  c.first_domain = testing::TestDomain();

  // Two server/client pairs over DDS.
  c.transport = eval::Transport::kDds;
  c.workers = 2;
  c.results_path = root + "/dds.jsonl";
  const std::vector<eval::EpisodeRecord> dds = eval::RunEvaluation(c, {});
  ASSERT_EQ(dds.size(), 2u);
  EXPECT_EQ(Lines(c.results_path).size(), 2u);

  // The same grid in process gives the same episodes.
  eval::EvalConfig local = c;
  local.transport = eval::Transport::kProcess;
  local.workers = 1;
  local.results_path = root + "/process.jsonl";
  const std::vector<eval::EpisodeRecord> in_process = eval::RunEvaluation(local, {});
  ASSERT_EQ(in_process.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    SCOPED_TRACE("trial " + std::to_string(k));
    EXPECT_EQ(dds[k].trial, in_process[k].trial);
    EXPECT_EQ(dds[k].success, in_process[k].success);
    EXPECT_EQ(dds[k].time_s, in_process[k].time_s);  // both end at the judged tick
    EXPECT_NEAR(dds[k].con_m, in_process[k].con_m, 1e-6);
    EXPECT_NEAR(dds[k].sparc, in_process[k].sparc, 1e-3);
  }
  // Trials of one scenario differ (policy noise).
  EXPECT_NE(dds[0].con_m, dds[1].con_m);

  // A rerun finds everything recorded and runs nothing.
  int ran = 0;
  eval::RunEvaluation(c, [&](const eval::EvalProgress& p) { ran += p.last != nullptr; });
  EXPECT_EQ(ran, 0);
  EXPECT_EQ(Lines(c.results_path).size(), 2u);

  // An interrupted write (half a line) is run again, with the same result.
  std::vector<std::string> lines = Lines(c.results_path);
  {
    std::ofstream f(c.results_path, std::ios::trunc);
    f << lines[0] << "\n" << lines[1].substr(0, lines[1].size() / 2);
  }
  c.workers = 1;
  const std::vector<eval::EpisodeRecord> resumed = eval::RunEvaluation(c, {});
  ASSERT_EQ(resumed.size(), 2u);
  EXPECT_EQ(resumed[1].time_s, dds[1].time_s);
  EXPECT_EQ(resumed[1].con_m, dds[1].con_m);
  fs::remove_all(root);
}

// BID-Fast needs the weaker checkpoint beside the policy: refused (naming
// it) without, run with it.
TEST(EvalRunner, BidFastRunsWithItsWeakCheckpointAndNamesItWhenMissing) {
  const std::string root = FreshDir("sail_eval_bid_");
  TinyLiftPolicy(root, "commanded", "commanded");
  eval::EvalConfig c = OneLiftScenario(root, "bid_fast");
  c.policies_dir = root;
  c.transport = eval::Transport::kProcess;
  try {
    eval::RunEvaluation(c, {});
    FAIL() << "BID-Fast ran without its weaker checkpoint";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("lift_commanded_weak"), std::string::npos) << e.what();
  }
  TinyLiftPolicy(root, "commanded", "commanded_weak");
  const std::vector<eval::EpisodeRecord> records = eval::RunEvaluation(c, {});
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].method, "bid_fast");
  EXPECT_GT(records[0].time_s, 0.0);
  fs::remove_all(root);
}

// A worker whose live server never answers starts server and client afresh,
// then gives up with the reason: here the "server" is a process that only
// sleeps.
TEST(EvalRunner, AWorkerRestartsAServerItNeverHearsFrom) {
  const std::string root = FreshDir("sail_eval_mute_");
  const std::string mute = root + "/mute_server.sh";
  std::ofstream(mute) << "#!/bin/sh\nexec sleep 60\n";
  fs::permissions(mute, fs::perms::owner_all);
  eval::EvalConfig c = OneLiftScenario(root, "dp");
  c.policies_dir = DataPath("policy/checkpoints");
  c.server_executable = mute;
  c.first_domain = testing::TestDomain();
  c.transport = eval::Transport::kDds;
  c.connect_timeout_s = 0.5;
  try {
    eval::RunEvaluation(c, {});
    FAIL() << "an evaluation ran without a server";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no state from robot 'panda'"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("0 reader(s) of our commands"), std::string::npos)
        << e.what();
  }
  // The first start and two restarts, each with its own log.
  EXPECT_TRUE(fs::exists(root + "/server_0.log"));
  EXPECT_TRUE(fs::exists(root + "/server_0_restart1.log"));
  EXPECT_TRUE(fs::exists(root + "/server_0_restart2.log"));
  EXPECT_FALSE(fs::exists(root + "/server_0_restart3.log"));
  fs::remove_all(root);
}

// Robot keys for secured pairs (--robot-security): the bundles 'server' and
// 'commander' of one robot CA under <root>/<name>.
std::string RobotKeys(const std::string& root, const std::string& name) {
  const std::string dir = root + "/" + name;
  const std::string make = std::string(SAIL_TEST_DATA_DIR) + "/scripts/make-robot-keys.sh " + dir +
                           " server:server commander:commander >/dev/null";
  SAIL_THROW_UNLESS(std::system(make.c_str()) == 0, "cannot make robot keys: " << make);
  return dir;
}

TEST(EvalRunner, SecuredPairsRunTheSameEpisodesAndRefuseAnotherCasCommander) {
  const std::string root = FreshDir("sail_eval_robot_keys_");
  eval::EvalConfig c = OneLiftScenario(root, "sail");
  c.delay_s = 0.1;
  c.policies_dir = TinyLiftPolicy(root);
  c.server_executable = SAIL_EXECUTABLE;
  c.first_domain = testing::TestDomain();
  ASSERT_LE(c.first_domain, protocol::kMaxSecuredDomainId);
  c.transport = eval::Transport::kDds;
  c.robot_security_dir = RobotKeys(root, "robot");
  c.results_path = root + "/secured.jsonl";
  c.log_dir = root + "/secured_logs";
  fs::create_directories(c.log_dir);
  const std::vector<eval::EpisodeRecord> secured = eval::RunEvaluation(c, {});

  // The server ran secured, and the episode is the one run in process.
  std::ifstream log(c.log_dir + "/server_0.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("secured, keys " + c.robot_security_dir + "/server"), std::string::npos)
      << text;
  eval::EvalConfig local = c;
  local.transport = eval::Transport::kProcess;
  local.robot_security_dir.clear();
  local.results_path = root + "/process.jsonl";
  const std::vector<eval::EpisodeRecord> in_process = eval::RunEvaluation(local, {});
  ASSERT_EQ(secured.size(), 1u);
  ASSERT_EQ(in_process.size(), 1u);
  EXPECT_EQ(eval::ToJsonLine(secured[0]), eval::ToJsonLine(in_process[0]));

  // A commander of another CA never reaches the secured server.
  const std::string other = RobotKeys(root, "other");
  fs::remove_all(c.robot_security_dir + "/commander");
  fs::copy(other + "/commander", c.robot_security_dir + "/commander");
  c.results_path = root + "/intruder.jsonl";
  c.log_dir = root + "/intruder_logs";
  fs::create_directories(c.log_dir);
  c.connect_timeout_s = 1.0;
  EXPECT_THROW(eval::RunEvaluation(c, {}), Error);
  EXPECT_TRUE(LoadResultsOrEmpty(c.results_path).empty());

  // Missing bundles are named with the command that makes them.
  fs::remove_all(c.robot_security_dir + "/commander");
  try {
    eval::RunEvaluation(c, {});
    FAIL() << "an evaluation ran without its commander keys";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no key bundle " + c.robot_security_dir + "/commander"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("server:server commander:commander"), std::string::npos)
        << e.what();
  }
  fs::remove_all(root);
}

// A `sail worker` process: its own server/client pair on `pair_domain`, the
// worker channel on `eval_domain`, checkpoints from `policies`.
// `security`: its DDS Security keys (empty: an open channel).
std::unique_ptr<ChildProcess> StartWorker(const std::string& name, const std::string& policies,
                                          int pair_domain, int eval_domain, int max_jobs,
                                          const std::string& dir,
                                          const std::string& security = "") {
  std::vector<std::string> argv = {SAIL_EXECUTABLE, "worker",
                                   "--name",        name,
                                   "--eval-domain", std::to_string(eval_domain),
                                   "--domain",      std::to_string(pair_domain),
                                   "--policies",    policies,
                                   "--log-dir",     dir + "/" + name,
                                   "--max-jobs",    std::to_string(max_jobs)};
  if (!security.empty()) argv.insert(argv.end(), {"--eval-security", security});
  auto w = std::make_unique<ChildProcess>(argv, dir + "/" + name + ".log");
  EXPECT_TRUE(w->started());
  EXPECT_TRUE(w->WaitForLog("waiting for jobs", 30.0)) << w->log();
  return w;
}

// Only remote workers: the episodes run in the worker process and their
// records equal, byte for byte, those of a local server/client pair.
TEST(EvalRemote, ARemoteWorkersRecordsEqualALocalPairs) {
  const std::string root = FreshDir("sail_eval_remote_");
  eval::EvalConfig c = OneLiftScenario(root, "dp_fast");
  c.trials = 2;
  c.policies_dir = TinyLiftPolicy(root, "commanded", "commanded");
  c.server_executable = SAIL_EXECUTABLE;
  const int domain = testing::TestDomain();

  std::unique_ptr<ChildProcess> worker = StartWorker("w1", root, domain, domain + 1, 2, root);
  c.remote = true;
  c.workers = 0;
  c.eval_domain = domain + 1;
  c.results_path = root + "/remote.jsonl";
  const std::vector<eval::EpisodeRecord> remote = eval::RunEvaluation(c, {});
  ASSERT_EQ(remote.size(), 2u);
  EXPECT_TRUE(worker->Wait(30.0)) << "the worker did not stop after its 2 jobs";
  EXPECT_EQ(worker->exit_code(), 0) << worker->log();
  EXPECT_NE(worker->log().find("job 2 done"), std::string::npos) << worker->log();

  eval::EvalConfig local = c;
  local.remote = false;
  local.workers = 1;
  local.first_domain = domain;
  local.results_path = root + "/local.jsonl";
  const std::vector<eval::EpisodeRecord> here = eval::RunEvaluation(local, {});
  ASSERT_EQ(here.size(), 2u);
  for (size_t k = 0; k < 2; ++k) EXPECT_EQ(eval::ToJsonLine(remote[k]), eval::ToJsonLine(here[k]));
  fs::remove_all(root);
}

// One Lift DP-Fast scenario with a tiny policy, every episode for remote
// workers on `eval_domain`.
eval::EvalConfig RemoteOnlyLift(const std::string& root, int eval_domain) {
  eval::EvalConfig c = OneLiftScenario(root, "dp_fast");
  c.policies_dir = TinyLiftPolicy(root, "commanded", "commanded");
  c.server_executable = SAIL_EXECUTABLE;
  c.remote = true;
  c.workers = 0;
  c.eval_domain = eval_domain;
  return c;
}

// A secured channel (DDS Security, keys from scripts/make-eval-keys.sh):
// a worker with keys from another CA and one without keys are never heard,
// though they wait from the start; the episode runs on the fleet's worker.
TEST(EvalRemote, ASecuredChannelHearsOnlyItsOwnFleet) {
  const std::string root = FreshDir("sail_eval_secured_");
  const std::string script = DataPath("scripts/make-eval-keys.sh");
  ASSERT_EQ(std::system((script + " " + root + "/fleet coord w1 >/dev/null").c_str()), 0);
  ASSERT_EQ(std::system((script + " " + root + "/other rogue >/dev/null").c_str()), 0);
  const int domain = testing::TestDomain();
  eval::EvalConfig c = RemoteOnlyLift(root, domain + 1);
  c.eval_security_dir = root + "/fleet/coord";

  std::unique_ptr<ChildProcess> rogue =
      StartWorker("rogue", c.policies_dir, domain, domain + 1, 1, root, root + "/other/rogue");
  std::unique_ptr<ChildProcess> open =
      StartWorker("open", c.policies_dir, domain, domain + 1, 1, root);
  std::vector<eval::EpisodeRecord> records;
  std::thread coordinator([&] { records = eval::RunEvaluation(c, {}); });
  std::this_thread::sleep_for(std::chrono::seconds(5));  // an open channel hands out a job in ~1 s
  std::unique_ptr<ChildProcess> member =
      StartWorker("w1", c.policies_dir, domain, domain + 1, 1, root, root + "/fleet/w1");
  coordinator.join();
  ASSERT_EQ(records.size(), 1u);
  EXPECT_TRUE(member->Wait(30.0)) << member->log();
  EXPECT_NE(member->log().find("job 1 done"), std::string::npos) << member->log();
  EXPECT_NE(member->log().find("secured"), std::string::npos) << member->log();
  EXPECT_EQ(rogue->log().find(" done"), std::string::npos) << rogue->log();
  EXPECT_EQ(open->log().find(" done"), std::string::npos) << open->log();
  // Keys for domain ids the access-control plugin cannot read: a clear error.
  eval::EvalConfig high = c;
  high.eval_domain = 231;
  high.results_path = root + "/high.jsonl";
  try {
    eval::RunEvaluation(high, {});
    FAIL() << "a secured channel on domain 231 was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--eval-domain <= 230"), std::string::npos) << e.what();
  }
  fs::remove_all(root);
}

// A worker that takes an episode and falls silent is lost after
// worker_timeout_s: its episode runs on the next worker, and the answer it
// sends later is ignored.
TEST(EvalRemote, ALostWorkersEpisodeRunsAgainOnAnother) {
  const std::string root = FreshDir("sail_eval_lost_");
  const int domain = testing::TestDomain();
  eval::EvalConfig c = RemoteOnlyLift(root, domain + 1);
  c.worker_timeout_s = 1.0;

  // The ghost: announces itself until it is given a job.
  protocol::DdsConfig d;
  d.domain_id = domain + 1;
  protocol::Participant p(d);
  protocol::Publisher<protocol::EvalWorkerMsg> announce(p, protocol::topics::EvalWorkers(),
                                                        protocol::Qos::kSensor);
  protocol::Subscriber<protocol::EvalJobMsg> jobs(p, protocol::topics::EvalJobs(),
                                                  protocol::Qos::kLatched);
  protocol::Publisher<protocol::EvalResultMsg> answers(p, protocol::topics::EvalResults(),
                                                       protocol::Qos::kLatched);
  std::vector<eval::EpisodeRecord> records;
  std::thread coordinator([&] { records = eval::RunEvaluation(c, {}); });
  std::vector<protocol::EvalJobMsg> got;
  for (uint64_t beat = 1; got.empty() && beat < 200; ++beat) {
    announce.Publish({"ghost", "nowhere", beat, false, 0});
    if (jobs.Wait(0.1)) jobs.Take(&got);
  }
  ASSERT_EQ(got.size(), 1u) << "the ghost never got a job";
  EXPECT_EQ(got[0].worker, "ghost");
  EXPECT_NE(got[0].spec_json.find("\"task\":\"lift\""), std::string::npos) << got[0].spec_json;

  // A real worker joins; the ghost's late answer (a made-up success) must
  // not count.
  std::unique_ptr<ChildProcess> worker = StartWorker("w2", root, domain, domain + 1, 1, root);
  std::this_thread::sleep_for(std::chrono::seconds(3));
  eval::EpisodeRecord fake;
  fake.task = "lift";
  fake.method = "dp_fast";
  fake.success = true;
  fake.time_s = 1.0;
  answers.Publish({got[0].coordinator, "ghost", got[0].job_id, true, eval::ToJsonLine(fake), ""});
  coordinator.join();
  ASSERT_EQ(records.size(), 1u);
  EXPECT_NE(records[0].time_s, 1.0) << "the lost worker's answer was taken";
  EXPECT_TRUE(worker->Wait(30.0));
  EXPECT_NE(worker->log().find("job 2 done"), std::string::npos) << worker->log();
  fs::remove_all(root);
}

// A worker whose checkpoint is not the coordinator's refuses the episode;
// the evaluation fails with the worker's name and the reason.
TEST(EvalRemote, AWorkerWithAnotherCheckpointRefusesAndSaysWhy) {
  const std::string root = FreshDir("sail_eval_digest_");
  eval::EvalConfig c = OneLiftScenario(root, "dp_fast");
  fs::create_directories(root + "/mine");
  c.policies_dir = TinyLiftPolicy(root + "/mine", "commanded", "commanded");
  const std::string theirs = root + "/theirs";
  fs::create_directories(theirs);
  fs::copy(root + "/mine/lift_commanded", theirs + "/lift_commanded", fs::copy_options::recursive);
  std::ofstream(theirs + "/lift_commanded/policy.json", std::ios::app) << " ";
  const int domain = testing::TestDomain();
  std::unique_ptr<ChildProcess> worker = StartWorker("w3", theirs, domain, domain + 1, 1, root);
  c.remote = true;
  c.workers = 0;
  c.eval_domain = domain + 1;
  try {
    eval::RunEvaluation(c, {});
    FAIL() << "an episode ran on another checkpoint";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("worker 'w3'"), std::string::npos) << what;
    EXPECT_NE(what.find("differs from the coordinator's lift_commanded"), std::string::npos)
        << what;
  }
  EXPECT_TRUE(LoadResultsOrEmpty(c.results_path).empty());
  fs::remove_all(root);
}

// FNV-1a over a checkpoint's file names and bytes: equal for equal files,
// different after a changed byte or a renamed file.
TEST(EvalRemote, CheckpointDigestFollowsNamesAndBytes) {
  const std::string root = FreshDir("sail_eval_fnv_");
  for (const char* d : {"/a", "/b"}) {
    fs::create_directories(root + d);
    std::ofstream(root + d + "/policy.json") << "{\"x\": 1}";
    std::ofstream(root + d + "/model.pt") << "weights";
  }
  EXPECT_EQ(eval::CheckpointDigest(root + "/a"), eval::CheckpointDigest(root + "/b"));
  std::ofstream(root + "/b/model.pt") << "weightz";
  EXPECT_NE(eval::CheckpointDigest(root + "/a"), eval::CheckpointDigest(root + "/b"));
  std::ofstream(root + "/b/model.pt") << "weights";
  fs::rename(root + "/b/model.pt", root + "/b/model2.pt");
  EXPECT_NE(eval::CheckpointDigest(root + "/a"), eval::CheckpointDigest(root + "/b"));
  EXPECT_THROW(eval::CheckpointDigest(root + "/none"), Error);
  fs::remove_all(root);
}

}  // namespace
}  // namespace sail
