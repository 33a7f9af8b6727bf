// The Slurm side of `sail eval` without a cluster: sharding, the job's
// configuration, the batch script and the merging of shard files. The
// submission itself runs against a real one-node cluster in
// tests/integration/slurm_eval_test.sh.
#include "sail/eval/slurm.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "sail/common/check.h"

namespace sail::eval {
namespace {

namespace fs = std::filesystem;

EvalConfig Grid() {
  EvalConfig c;
  c.tasks = {"lift", "can"};
  c.methods = {"dp", "dp_fast", "sail"};
  c.scenarios = 5;
  c.trials = 3;
  return c;
}

std::string Key(const EpisodeId& e) {
  return e.task + "/" + e.method + "/" + std::to_string(e.scenario) + "/" + std::to_string(e.trial);
}

TEST(SlurmShards, EveryEpisodeIsInExactlyOneShardForAnyArraySize) {
  const std::vector<EpisodeId> episodes = GridEpisodes(Grid());
  ASSERT_EQ(episodes.size(), 2u * 3 * 5 * 3);
  for (int n : {1, 2, 3, 7, 64, 89, 90, 200}) {
    std::map<std::string, int> seen;
    size_t largest = 0, smallest = episodes.size();
    for (int k = 0; k < n; ++k) {
      const std::vector<EpisodeId> shard = ShardOf(episodes, k, n);
      largest = std::max(largest, shard.size());
      smallest = std::min(smallest, shard.size());
      for (const EpisodeId& e : shard) ++seen[Key(e)];
    }
    EXPECT_EQ(seen.size(), episodes.size()) << n << " tasks";
    for (const auto& [key, count] : seen) EXPECT_EQ(count, 1) << key << " with " << n << " tasks";
    EXPECT_LE(largest - smallest, 1u) << "shards of " << n << " tasks are balanced";
  }
}

TEST(SlurmShards, TheSameListAndArraySizeGiveTheSameShards) {
  const std::vector<EpisodeId> a = GridEpisodes(Grid()), b = GridEpisodes(Grid());
  for (int k = 0; k < 7; ++k) {
    const std::vector<EpisodeId> x = ShardOf(a, k, 7), y = ShardOf(b, k, 7);
    ASSERT_EQ(x.size(), y.size());
    for (size_t i = 0; i < x.size(); ++i) EXPECT_TRUE(x[i] == y[i]);
  }
  // In the grid's order: task, method, scenario, trial.
  EXPECT_EQ(Key(a.front()), "lift/dp/0/0");
  EXPECT_EQ(Key(a[1]), "lift/dp/0/1");
  EXPECT_EQ(Key(a.back()), "can/sail/4/2");
  EXPECT_THROW(ShardOf(a, 7, 7), Error);
  EXPECT_THROW(ShardOf(a, 0, 0), Error);
}

TEST(SlurmJob, TheConfigurationAnArrayTaskReadsIsTheCoordinators) {
  EvalConfig c = Grid();
  c.speed = 0.25;
  c.delay_s = 0.15;
  c.first_seed = 2000;
  c.transport = Transport::kProcess;
  c.guidance.teb_pos_m = 0.03;
  c.policies_dir = "policy/checkpoints";
  c.shared_memory = true;
  c.server_spin_wait_us = 40;
  const EvalConfig back = EvalConfigFromJson(EvalConfigToJson(c));
  EXPECT_EQ(back.tasks, c.tasks);
  EXPECT_EQ(back.methods, c.methods);
  EXPECT_EQ(back.scenarios, 5);
  EXPECT_EQ(back.trials, 3);
  EXPECT_EQ(back.speed, 0.25);
  EXPECT_EQ(back.delay_s, 0.15);
  EXPECT_EQ(back.first_seed, 2000u);
  EXPECT_EQ(back.transport, Transport::kProcess);
  EXPECT_EQ(back.guidance.teb_pos_m, 0.03);
  EXPECT_TRUE(back.shared_memory);
  EXPECT_EQ(back.server_spin_wait_us, 40);
  EXPECT_TRUE(fs::path(back.policies_dir).is_absolute()) << "array tasks start elsewhere";
  EXPECT_EQ(ToJson(back.protocol, back.guidance), ToJson(c.protocol, c.guidance));
  EXPECT_THROW(EvalConfigFromJson({{"tasks", {"lift"}}}), Error);
}

TEST(SlurmJob, TheBatchScriptCarriesTheClustersOptions) {
  SlurmOptions o;
  o.partition = "gpu-short";
  o.time_limit = "2:00:00";
  o.cpus_per_task = 4;
  o.max_concurrent = 3;
  const std::string s = BatchScript("/shared/out/slurm/job_2", 10, o, "/opt/sail/bin/sail");
  EXPECT_EQ(s.rfind("#!/bin/bash\n", 0), 0u);
  for (const char* line :
       {"#SBATCH --array=0-9%3\n", "#SBATCH --cpus-per-task=4\n", "#SBATCH --partition=gpu-short\n",
        "#SBATCH --time=2:00:00\n", "#SBATCH --output=/shared/out/slurm/job_2/logs/task_%a.out\n",
        "exec '/opt/sail/bin/sail' eval --slurm-shard '/shared/out/slurm/job_2'\n"})
    EXPECT_NE(s.find(line), std::string::npos) << line << "\n" << s;
  // Unset options are left to the cluster's defaults.
  const std::string plain = BatchScript("/o/slurm/job_1", 1, SlurmOptions{}, "/s");
  EXPECT_NE(plain.find("#SBATCH --array=0-0\n"), std::string::npos);
  EXPECT_EQ(plain.find("--partition"), std::string::npos);
  EXPECT_EQ(plain.find("--time"), std::string::npos);
  EXPECT_THROW(BatchScript("/o", 0, o, "/s"), Error);
  o.cpus_per_task = 0;
  EXPECT_THROW(BatchScript("/o", 2, o, "/s"), Error);
}

TEST(SlurmJob, MergingShardsAddsEachEpisodeOnceAndKeepsWhatWasRecorded) {
  const fs::path out = fs::temp_directory_path() / ("sail_slurm_merge_" + std::to_string(getpid()));
  fs::remove_all(out);
  fs::create_directories(out / "slurm/job_1");
  fs::create_directories(out / "slurm/job_2");
  EvalConfig c = Grid();
  c.results_path = (out / "results.jsonl").string();
  const auto record = [](int scenario, bool success) {
    EpisodeRecord r;
    r.task = "lift";
    r.method = "dp";
    r.scenario = scenario;
    r.success = success;
    r.time_s = 5.0 + scenario;
    return ToJsonLine(r) + "\n";
  };
  // Recorded before, with an interrupted last line.
  std::ofstream(c.results_path) << record(0, true) << "{\"task\":\"li";
  // Job 1 repeats scenario 0 and adds 1 and 2; job 2 (a rerun) adds 3 and
  // repeats 2; a cancelled task's cut-off line is not a record.
  std::ofstream(out / "slurm/job_1/shard_0.jsonl") << record(0, true) << record(2, false);
  std::ofstream(out / "slurm/job_1/shard_1.jsonl") << record(1, true) << "{\"ta";
  std::ofstream(out / "slurm/job_2/shard_0.jsonl") << record(3, true) << record(2, false);
  EXPECT_EQ(MergeShards(c), 3);
  const std::vector<EpisodeRecord> merged = LoadResults(c.results_path);
  ASSERT_EQ(merged.size(), 4u);
  std::set<int> scenarios;
  for (const EpisodeRecord& r : merged) scenarios.insert(r.scenario);
  EXPECT_EQ(scenarios, (std::set<int>{0, 1, 2, 3}));
  EXPECT_EQ(MergeShards(c), 0) << "merging again adds nothing";
  EXPECT_EQ(LoadResults(c.results_path).size(), 4u);
  fs::remove_all(out);
}

}  // namespace
}  // namespace sail::eval
