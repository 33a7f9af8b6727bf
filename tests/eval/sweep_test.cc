// The sweep loop of `sail eval --speeds / --delays-ms / --teb-pos-m` with a
// stand-in for the evaluation of one value: which methods run at which
// value, in which folder, and what the summaries, table and files hold.
#include "sail/eval/sweep.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "sail/common/check.h"
#include "sail/eval/report.h"

namespace sail::eval {
namespace {

namespace fs = std::filesystem;

// A fresh folder of this test process, removed when the test ends.
class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_((fs::temp_directory_path() /
               ("sail_sweep_test_" + name + "_" + std::to_string(::getpid())))
                  .string()) {
    fs::remove_all(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  operator const std::string&() const { return path_; }

 private:
  std::string path_;
};

// `successes` of 4 episodes of (task, method), each taking 5 s.
std::vector<EpisodeRecord> Episodes(const std::string& task, const std::string& method,
                                    int successes) {
  std::vector<EpisodeRecord> out;
  for (int i = 0; i < 4; ++i) {
    EpisodeRecord r;
    r.task = task;
    r.method = method;
    r.scenario = i;
    r.success = i < successes;
    r.time_s = 5.0;
    r.t_max_s = 30.0;
    out.push_back(r);
  }
  return out;
}

Sweep SpeedSweep() {
  Sweep sweep;
  sweep.setting = Sweep::Setting::kSpeed;
  sweep.values = {1.0, 0.5, 0.25};
  sweep.tasks = {"lift"};
  sweep.methods = {"dp", "dp_fast"};
  return sweep;
}

TEST(Sweep, AMethodThatDoesNotDependOnTheSweptSettingRunsOnlyAtTheFirstValue) {
  const std::vector<SweepPoint> speed = PlanSweep(SpeedSweep());
  ASSERT_EQ(speed.size(), 3u);
  EXPECT_EQ(speed[0].dir, "c1.00");
  EXPECT_EQ(speed[1].dir, "c0.50");
  EXPECT_EQ(speed[2].dir, "c0.25");
  EXPECT_EQ(speed[0].methods, (std::vector<std::string>{"dp", "dp_fast"}));
  EXPECT_EQ(speed[1].methods, (std::vector<std::string>{"dp_fast"}));  // dp ignores c
  EXPECT_EQ(speed[2].value, 0.25);
  Sweep delay = SpeedSweep();
  delay.setting = Sweep::Setting::kDelay;
  delay.values = {0, 100};
  const std::vector<SweepPoint> d = PlanSweep(delay);
  EXPECT_EQ(d[1].dir, "d100ms");
  EXPECT_EQ(d[1].methods, delay.methods) << "every method at every delay";
  Sweep teb = SpeedSweep();
  teb.setting = Sweep::Setting::kTebPos;
  teb.values = {0.02};
  teb.methods = {"dp"};
  EXPECT_EQ(PlanSweep(teb)[0].dir, "teb0.020m");
  Sweep close = SpeedSweep();
  close.values = {0.5, 0.501};
  EXPECT_THROW(PlanSweep(close), Error) << "0.5 and 0.501 share c0.50";
}

TEST(Sweep, EachValueIsEvaluatedOnceAndAMethodRunOnceRepeatsItsSummary) {
  Sweep sweep = SpeedSweep();
  std::vector<std::string> calls;
  const TempDir temp("speed");
  const std::string& dir = temp;
  const std::string table = RunSweep(&sweep, "Speeds", dir, [&](const SweepPoint& p) {
    std::ostringstream call;
    call << p.dir << ":";
    for (const auto& m : p.methods) call << " " << m;
    calls.push_back(call.str());
    EvalOutcome out;
    for (const auto& m : p.methods) {
      // dp_fast succeeds less the faster it runs: 4, 3, 2 of 4.
      const int successes = m == "dp" ? 4 : 4 - static_cast<int>(p.index);
      const auto e = Episodes("lift", m, successes);
      out.records.insert(out.records.end(), e.begin(), e.end());
    }
    out.demo_s["lift"] = 10.0;
    return out;
  });
  EXPECT_EQ(calls,
            (std::vector<std::string>{"c1.00: dp dp_fast", "c0.50: dp_fast", "c0.25: dp_fast"}));
  const auto& dp = sweep.summaries.at("lift").at("dp");
  const auto& fast = sweep.summaries.at("lift").at("dp_fast");
  ASSERT_EQ(dp.size(), 3u);
  ASSERT_EQ(fast.size(), 3u);
  for (const Summary& s : dp) EXPECT_EQ(s.successes, 4);
  EXPECT_EQ(fast[0].successes, 4);
  EXPECT_EQ(fast[1].successes, 3);
  EXPECT_EQ(fast[2].successes, 2);
  EXPECT_DOUBLE_EQ(fast[0].sod, 2.0);  // 10 s demos, 5 s episodes
  EXPECT_EQ(table, SweepTable(sweep));
  std::ifstream md(dir + "/speed_sweep.md");
  std::stringstream text;
  text << md.rdbuf();
  EXPECT_EQ(text.str().rfind("# Speeds: speed sweep\n", 0), 0u) << text.str();
  EXPECT_NE(text.str().find(table), std::string::npos);
  EXPECT_TRUE(fs::exists(dir + "/report.md"));
  EXPECT_GT(fs::file_size(dir + "/" + SweepPlotName(sweep, "lift", true)), 1000u);
  EXPECT_GT(fs::file_size(dir + "/" + SweepPlotName(sweep, "lift", false)), 1000u);
}

TEST(Sweep, AValueWithNothingToRunIsNotEvaluated) {
  Sweep sweep = SpeedSweep();
  sweep.methods = {"dp"};  // nothing depends on c
  int calls = 0;
  const TempDir none("none"), again("again");
  RunSweep(&sweep, "Speeds", none, [&](const SweepPoint&) {
    ++calls;
    EvalOutcome out;
    out.records = Episodes("lift", "dp", 1);
    return out;
  });
  EXPECT_EQ(calls, 1);
  ASSERT_EQ(sweep.summaries.at("lift").at("dp").size(), 3u);
  EXPECT_EQ(sweep.summaries.at("lift").at("dp")[2].successes, 1);
  EXPECT_THROW(RunSweep(&sweep, "again", again, nullptr), Error)
      << "a sweep that already has summaries";
}

}  // namespace
}  // namespace sail::eval
