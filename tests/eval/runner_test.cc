// The runner's record file (round trip, resume after an interrupted write,
// corrupt files) and the table layout, without running a policy.
#include "sail/eval/runner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include <nlohmann/json.hpp>

#include "../../eval/src/worker.h"
#include "../temp_path.h"
#include "sail/common/check.h"

namespace sail::eval {
namespace {

EpisodeRecord Record(const std::string& method, int scenario, bool success, double time_s) {
  EpisodeRecord r;
  r.task = "stacking_cups";
  r.method = method;
  r.scenario = scenario;
  r.success = success;
  r.time_s = time_s;
  r.t_max_s = 40.0;
  r.guided_ratio = 0.75;
  r.exhaustions = 2;
  r.con_m = 0.004;
  r.wed_m = 0.003;
  r.sparc = -3.5;
  r.ldlj = -9.25;
  return r;
}

std::string TempPath(const std::string& name) {
  return sail::testing::TempPath("runner_test_" + name);
}

TEST(Workers, ServersSleepAtOnceWhenThePairsOutnumberThePairsOfCores) {
  const int cpus = detail::UsableCpus();
  ASSERT_GE(cpus, 1);
  ASSERT_LE(cpus, static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  EvalConfig c;
  c.workers = cpus;  // 2 * cpus processes on `cpus` CPUs
  EXPECT_EQ(detail::ServerSpinWaitUs(c), 0);
  c.server_spin_wait_us = 250;  // what is configured wins
  EXPECT_EQ(detail::ServerSpinWaitUs(c), 250);
  c.server_spin_wait_us = -1;
  c.workers = cpus / 2;
  if (c.workers >= 1) {
    EXPECT_LT(detail::ServerSpinWaitUs(c), 0);  // the server's default
  }
}

TEST(Results, RoundTripThroughJsonLines) {
  const std::string path = TempPath("roundtrip.jsonl");
  {
    std::ofstream f(path);
    f << ToJsonLine(Record("sail", 0, true, 12.5)) << "\n"
      << ToJsonLine(Record("dp_fast", 1, false, 40.0)) << "\n";
  }
  const std::vector<EpisodeRecord> r = LoadResults(path);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].method, "sail");
  EXPECT_TRUE(r[0].success);
  EXPECT_DOUBLE_EQ(r[0].time_s, 12.5);
  EXPECT_DOUBLE_EQ(r[0].guided_ratio, 0.75);
  EXPECT_EQ(r[0].exhaustions, 2);
  EXPECT_DOUBLE_EQ(r[0].sparc, -3.5);
  EXPECT_DOUBLE_EQ(r[0].ldlj, -9.25);
  EXPECT_EQ(r[1].scenario, 1);
  EXPECT_FALSE(r[1].success);
  std::remove(path.c_str());
}

TEST(Results, AnUndefinedConsistencyStaysUndefinedThroughJson) {
  const std::string path = TempPath("nan.jsonl");
  EpisodeRecord e = Record("dp_fast", 0, true, 10.0);
  e.con_m = std::nan("");
  e.wed_m = 0.02;
  e.sparc = e.ldlj = std::nan("");
  { std::ofstream(path) << ToJsonLine(e) << "\n"; }
  const std::vector<EpisodeRecord> r = LoadResults(path);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_TRUE(std::isnan(r[0].con_m));
  EXPECT_DOUBLE_EQ(r[0].wed_m, 0.02);
  EXPECT_TRUE(std::isnan(r[0].sparc));  // no profile measured: null in the file
  // Older files wrote an unmeasured smoothness as 0 and 0.
  nlohmann::json legacy = nlohmann::json::parse(ToJsonLine(e));
  legacy["sparc"] = 0.0;
  legacy["ldlj"] = 0.0;
  EXPECT_TRUE(std::isnan(FromJsonLine(legacy.dump()).sparc));
  EXPECT_TRUE(std::isnan(FromJsonLine(legacy.dump()).ldlj));
  std::remove(path.c_str());
}

TEST(Results, ATruncatedLastLineIsDroppedSoThatEpisodeRunsAgain) {
  const std::string path = TempPath("truncated.jsonl");
  const std::string second = ToJsonLine(Record("sail", 1, true, 10.0));
  {
    std::ofstream f(path);
    f << ToJsonLine(Record("sail", 0, true, 11.0)) << "\n" << second.substr(0, second.size() / 2);
  }
  const std::vector<EpisodeRecord> r = LoadResults(path);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].scenario, 0);
  std::remove(path.c_str());
}

TEST(Results, ACorruptLineInTheMiddleIsAnErrorNamingTheLine) {
  const std::string path = TempPath("corrupt.jsonl");
  {
    std::ofstream f(path);
    f << ToJsonLine(Record("sail", 0, true, 11.0)) << "\n"
      << "{\"task\": 3}\n"
      << ToJsonLine(Record("sail", 2, true, 11.0)) << "\n";
  }
  try {
    LoadResults(path);
    FAIL() << "a corrupt record was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":2"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

TEST(Results, AMissingFileIsAnEmptyEvaluation) {
  EXPECT_TRUE(LoadResults(TempPath("does_not_exist.jsonl")).empty());
}

TEST(Checkpoints, AMissingPolicyNamesTheDirectory) {
  EvalConfig c;
  c.policies_dir = TempPath("no_policies");
  try {
    CheckpointFor(c, "lift", "reached");
    FAIL() << "a missing checkpoint was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("lift_reached"), std::string::npos) << e.what();
  }
}

TEST(Checkpoints, BidFastContrastsWithTheWeakCheckpointOfItsSource) {
  EXPECT_EQ(WeakSource(client::MethodByName("bid_fast")), "commanded_weak");
  EvalConfig c;
  c.policies_dir = TempPath("no_policies");
  try {
    CheckpointFor(c, "lift", WeakSource(client::MethodByName("bid_fast")));
    FAIL() << "a missing checkpoint was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("lift_commanded_weak"), std::string::npos) << e.what();
  }
}

nlohmann::json Settings(double speed, const std::string& checkpoint, const std::string& digest) {
  return {{"speed", speed},
          {"delay_s", 0.1},
          {"first_seed", 1000},
          {"checkpoints", {{checkpoint, digest}}}};
}

std::string MergeError(const nlohmann::json& recorded, const nlohmann::json& now) {
  try {
    MergeResultSettings(recorded, now, "out/results.settings.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Settings, ARerunWithAnotherSettingOrCheckpointIsRefused) {
  const nlohmann::json recorded = Settings(0.5, "lift_commanded", "aaaa");
  EXPECT_EQ(MergeError(recorded, recorded), "");
  const std::string speed = MergeError(recorded, Settings(0.25, "lift_commanded", "aaaa"));
  EXPECT_NE(speed.find("out/results.settings.json"), std::string::npos) << speed;
  EXPECT_NE(speed.find("speed 0.5"), std::string::npos) << speed;
  EXPECT_NE(speed.find("0.25"), std::string::npos) << speed;
  nlohmann::json delay = recorded;
  delay["delay_s"] = 0.2;
  EXPECT_NE(MergeError(recorded, delay).find("delay_s"), std::string::npos);
  nlohmann::json seed = recorded;
  seed["first_seed"] = 2000;
  EXPECT_NE(MergeError(recorded, seed).find("first_seed"), std::string::npos);
  EXPECT_NE(MergeError(nlohmann::json::array(), recorded).find("not a settings file"),
            std::string::npos);
  nlohmann::json bad = recorded;
  bad["checkpoints"] = "lift_commanded";
  EXPECT_NE(MergeError(bad, recorded).find("not a settings file"), std::string::npos);
  const std::string retrained = MergeError(recorded, Settings(0.5, "lift_commanded", "bbbb"));
  EXPECT_NE(retrained.find("checkpoint lift_commanded digest \"aaaa\""), std::string::npos)
      << retrained;
}

TEST(Settings, ARerunMayAddCheckpointsOfFurtherMethods) {
  const nlohmann::json merged =
      MergeResultSettings(Settings(0.5, "lift_commanded", "aaaa"),
                          Settings(0.5, "lift_reached", "cccc"), "results.settings.json");
  EXPECT_EQ(merged["checkpoints"]["lift_commanded"], "aaaa");
  EXPECT_EQ(merged["checkpoints"]["lift_reached"], "cccc");
  EXPECT_EQ(SettingsPathFor("out/eval/results.jsonl"), "out/eval/results.settings.json");
}

TEST(Settings, RunEvaluationRefusesRecordsOfAnotherSpeedAndLeavesThemAsTheyAre) {
  const std::filesystem::path dir = TempPath("settings_run");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "policies" / "lift_commanded");
  std::ofstream(dir / "policies" / "lift_commanded" / "policy.json") << "{}";
  EvalConfig c;
  c.tasks = {"lift"};
  c.methods = {"dp_fast"};
  c.policies_dir = (dir / "policies").string();
  c.results_path = (dir / "results.jsonl").string();
  c.speed = 0.25;
  const std::string recorded = ToJsonLine(Record("dp_fast", 0, true, 5.0)) + "\n{\"cut";
  std::ofstream(c.results_path) << recorded;
  std::ofstream(SettingsPathFor(c.results_path)) << ResultSettings(c).dump();
  c.speed = 0.5;
  try {
    RunEvaluation(c, nullptr);
    FAIL() << "records at c 0.25 were resumed at c 0.5";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("speed 0.25"), std::string::npos) << e.what();
  }
  std::ifstream in(c.results_path);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), recorded);
  std::filesystem::remove_all(dir);
}

TEST(Tables, Table1HasOneRowPerMethodWithSuccessesAndSpeedUp) {
  EvalConfig c;
  c.tasks = {"stacking_cups"};
  c.methods = {"dp_fast", "sail"};
  const std::vector<EpisodeRecord> records = {
      Record("dp_fast", 0, true, 20.0), Record("dp_fast", 1, false, 40.0),
      Record("sail", 0, true, 10.0), Record("sail", 1, true, 10.0)};
  const Tables t = MakeTables(records, c, {{"stacking_cups", 20.0}});
  // dp_fast: 1/2, ATR 20 s, SOD 1.00; sail: 2/2, ATR 10 s, SOD 2.00, TPR 0.1.
  EXPECT_NE(t.table1_md.find("| dp_fast | 1/2 |"), std::string::npos) << t.table1_md;
  EXPECT_NE(t.table1_md.find("| sail | 2/2 | 0.100 | 10.0 | 2.00 |"), std::string::npos)
      << t.table1_md;
  // dp_fast TPR = (1/20 - 1/40) / 2.
  EXPECT_NE(t.table1_md.find("| 0.013 | 20.0 | 1.00 |"), std::string::npos) << t.table1_md;
  EXPECT_NE(t.table1_csv.find("sail,1,"), std::string::npos) << t.table1_csv;
  EXPECT_NE(t.smoothness_md.find("| stacking_cups | sail | 1.00 | -3.50 |"), std::string::npos)
      << t.smoothness_md;
}

TEST(Tables, AblationTableHasTheMetricsAsRowsAndTheAblationsAsColumns) {
  EvalConfig c;
  c.tasks = {"stacking_cups"};
  // Configured out of the paper's order; sail_commanded configured, no episodes.
  c.methods = {"sail_no_as", "dp_fast", "sail", "dp", "sail_commanded"};
  const std::vector<EpisodeRecord> records = {
      Record("dp", 0, true, 20.0),        Record("dp", 1, true, 20.0),
      Record("sail", 0, true, 10.0),      Record("sail", 1, true, 10.0),
      Record("sail_no_as", 0, true, 8.0), Record("sail_no_as", 1, false, 40.0),
      Record("dp_fast", 0, true, 12.0)};
  const std::string t = MakeTables(records, c, {{"stacking_cups", 20.0}}).ablation_md;
  // Columns in the paper's order, dp_fast (not an ablation) left out.
  EXPECT_NE(t.find("| task | metric | DP | SAIL | -AS | Commanded poses |"), std::string::npos)
      << t;
  EXPECT_NE(t.find("| stacking_cups | SR | 1.00 | 1.00 | 0.50 | - |"), std::string::npos) << t;
  // TPR: dp 1/20, sail 1/10, sail_no_as (1/8 - 1/40) / 2.
  EXPECT_NE(t.find("|  | TPR | 0.050 | 0.100 | 0.050 | - |"), std::string::npos) << t;
  EXPECT_NE(t.find("|  | ATR (s) | 20.00 | 10.00 | 8.00 | - |"), std::string::npos) << t;
  EXPECT_NE(t.find("|  | SOD | 1.00 | 2.00 | 2.50 | - |"), std::string::npos) << t;
  // Without an ablation configured there is no ablation table.
  c.methods = {"dp", "sail"};
  EXPECT_EQ(MakeTables(records, c, {}).ablation_md, "");
}

TEST(Tables, AMethodWithoutEpisodesShowsDashes) {
  EvalConfig c;
  c.tasks = {"lift"};
  c.methods = {"dp"};
  const Tables t = MakeTables({}, c, {});
  EXPECT_NE(t.table1_md.find("| dp | - | - | - | - |"), std::string::npos) << t.table1_md;
}

TEST(SpeedSweep, OnlyMethodsWithASpeedFactorDependOnIt) {
  for (const char* m : {"dp_fast", "bid_fast", "sail", "sail_no_as", "sail_no_c"})
    EXPECT_TRUE(DependsOnSpeed(m)) << m;
  for (const char* m : {"dp", "awe", "aggregated_actions"}) EXPECT_FALSE(DependsOnSpeed(m)) << m;
  EXPECT_THROW(DependsOnSpeed("warp_drive"), Error);
}

TEST(SpeedSweep, TableHasAColumnPairPerSpeedAndDashesForMissingRuns) {
  Sweep sweep;
  sweep.values = {0.25, 0.5};
  sweep.tasks = {"lift"};
  sweep.methods = {"dp_fast", "sail"};
  Summary a;
  a.episodes = 10;
  a.successes = 9;
  a.tpr.value = 0.105;
  Summary b = a;
  b.successes = 6;
  b.tpr.value = 0.12;
  sweep.summaries["lift"]["dp_fast"] = {a, b};
  const std::string md = SweepTable(sweep);
  EXPECT_NE(md.find("| method | c = 0.25 SR | TPR | c = 0.50 SR | TPR |"), std::string::npos) << md;
  EXPECT_NE(md.find("| dp_fast | 9/10 | 0.105 | 6/10 | 0.120 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| sail | - | - | - | - |"), std::string::npos) << md;
  EXPECT_FALSE(RunsAtEveryValue(sweep, "dp"));
  EXPECT_TRUE(RunsAtEveryValue(sweep, "dp_fast"));
}

// A delay sweep labels its columns in ms and runs every method at every delay.
TEST(DelaySweep, ColumnsInMillisecondsAndEveryMethodAtEveryDelay) {
  Sweep sweep;
  sweep.setting = Sweep::Setting::kDelay;
  sweep.values = {0, 200};
  sweep.tasks = {"lift"};
  sweep.methods = {"dp"};
  const std::string md = SweepTable(sweep);
  EXPECT_NE(md.find("| method | 0 ms SR | TPR | 200 ms SR | TPR |"), std::string::npos) << md;
  EXPECT_TRUE(RunsAtEveryValue(sweep, "dp"));
  EXPECT_EQ(SweepLabel(sweep, 1), "200 ms");
  EXPECT_THROW(SweepLabel(sweep, 2), std::out_of_range);
}

}  // namespace
}  // namespace sail::eval
