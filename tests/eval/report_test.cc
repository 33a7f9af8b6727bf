// What `sail eval` writes for a person, without running a policy: the
// evaluation report (settings in words, tables, only the videos that exist),
// a sweep's values, names, plots and report.
#include "sail/eval/report.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "../temp_path.h"
#include "sail/common/check.h"

namespace sail::eval {
namespace {

namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  const fs::path d = sail::testing::TempPath("report_test_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

void Touch(const std::string& path) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path) << "x";
}

EvalConfig TwoMethods() {
  EvalConfig c;
  c.tasks = {"lift"};
  c.methods = {"dp_fast", "sail"};
  c.scenarios = 5;
  c.trials = 2;
  c.speed = 0.5;
  c.transport = eval::Transport::kProcess;
  c.workers = 2;
  return c;
}

TEST(EvalReport, SaysTheSettingsAndLinksOnlyTheVideosThatExist) {
  const EvalConfig c = TwoMethods();
  Tables t;
  t.table1_md = "| TABLE1 |\n";
  t.smoothness_md = "| SMOOTH |\n";
  const std::string dir = TempDir("videos");
  Touch(dir + "/videos/" + VideoName("lift", "sail"));
  Touch(dir + "/videos/" + FilmStripName("lift", "sail"));
  const std::string r = EvalReport("Lift check", c, 100.0, t, {{"lift", 4.5}}, dir, true);
  EXPECT_EQ(r.rfind("# Lift check\n", 0), 0u) << r;
  EXPECT_NE(r.find("5 scenario(s) x 2 trial(s) per task and method, lockstep (in process, 2 "
                   "local worker(s)), modelled sensing-to-action delay 100 ms, speed factor c = "
                   "0.50"),
            std::string::npos)
      << r;
  EXPECT_NE(r.find("| TABLE1 |"), std::string::npos);
  EXPECT_NE(r.find("| SMOOTH |"), std::string::npos);
  EXPECT_NE(r.find("lift 4.5 s;"), std::string::npos) << r;
  EXPECT_EQ(r.find("Ablation"), std::string::npos) << "no ablation table, no section";
  EXPECT_NE(r.find("[lift sail](videos/" + VideoName("lift", "sail") + ")"), std::string::npos);
  EXPECT_NE(r.find("videos/" + FilmStripName("lift", "sail")), std::string::npos);
  EXPECT_EQ(r.find("[lift dp_fast]"), std::string::npos) << "its video was never written";
  EXPECT_EQ(EvalReport("t", c, 100.0, t, {}, dir, false).find("## Videos"), std::string::npos);
}

TEST(EvalReport, AProtocolIsDescribedTaskByTask) {
  EvalConfig c = TwoMethods();
  c.protocol.name = "paper";
  c.protocol.file = "eval/protocols/paper.yaml";
  c.protocol.delay_actions = 4;
  TaskProtocol lift;
  lift.speed = 0.2;
  lift.sail_gains = controller::GainsSetting::Parse("3000:0.5");
  lift.guidance_weight = 0.0;
  lift.teb_pos_m = 0.02;
  lift.teb_ori_rad = 0.05;
  c.protocol.tasks["lift"] = lift;
  const std::string s = SettingsText(c, 100.0);
  EXPECT_NE(s.find("the paper protocol (eval/protocols/paper.yaml): the delay is the 4 actions"),
            std::string::npos)
      << s;
  EXPECT_NE(s.find("lift c 0.20, SAIL gains 3000:0.5, CFG w 0.0, TEB 0.020 m / 0.050 rad;"),
            std::string::npos)
      << s;
  EXPECT_EQ(s.find("modelled sensing-to-action delay"), std::string::npos) << s;
}

TEST(SweepValues, ParsesAListAndNamesTheOptionOfABadValue) {
  EXPECT_EQ(SweepValues("0.25,0.5,1", "--speeds", Sweep::Setting::kSpeed),
            (std::vector<double>{0.25, 0.5, 1.0}));
  EXPECT_EQ(SweepValues("0,100,400", "--delays-ms", Sweep::Setting::kDelay),
            (std::vector<double>{0, 100, 400}));
  auto error = [](const std::string& list, Sweep::Setting s) -> std::string {
    try {
      SweepValues(list, "--opt", s);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error("0.5,fast", Sweep::Setting::kSpeed).find("--opt: 'fast' is not a number"),
            std::string::npos);
  EXPECT_NE(error("0.5x", Sweep::Setting::kSpeed).find("'0.5x' is not a number"),
            std::string::npos);
  EXPECT_NE(error("1.5", Sweep::Setting::kSpeed).find("c must be in (0, 1]"), std::string::npos);
  EXPECT_NE(error("-5", Sweep::Setting::kDelay).find("a delay must be in [0, 10000] ms"),
            std::string::npos);
  EXPECT_NE(error("2", Sweep::Setting::kTebPos).find("a bound must be in (0, 1] m"),
            std::string::npos);
  EXPECT_NE(error(",", Sweep::Setting::kDelay).find("--opt is empty"), std::string::npos);
}

TEST(SweepReport, NamesPlotsPerTaskAndLinksTheValuesThatRan) {
  Sweep sweep;
  sweep.setting = Sweep::Setting::kDelay;
  sweep.values = {0, 100};
  sweep.tasks = {"lift"};
  sweep.methods = {"dp", "sail"};
  EXPECT_EQ(SweepName(sweep), "delay");
  EXPECT_EQ(SweepPlotName(sweep, "lift", true), "tpr_vs_delay_lift.png");
  const std::string dir = TempDir("sweep");
  Touch(dir + "/d0ms/report.md");
  const std::string r = SweepReport(sweep, "Delays", "| TABLE |\n", {"d0ms", "d100ms"}, dir);
  EXPECT_EQ(r.rfind("# Delays: delay sweep\n", 0), 0u) << r;
  EXPECT_NE(r.find("(tpr_vs_delay_lift.png)"), std::string::npos) << r;
  EXPECT_NE(r.find("(sr_vs_delay_lift.png)"), std::string::npos) << r;
  EXPECT_NE(r.find("(d0ms/report.md)"), std::string::npos) << r;
  EXPECT_EQ(r.find("d100ms/report.md"), std::string::npos) << "that value never ran";
  // The plots are written, one line per method.
  Summary s;
  s.episodes = 4;
  s.successes = 3;
  s.tpr.value = 0.1;
  sweep.summaries["lift"]["dp"] = {s, s};
  sweep.summaries["lift"]["sail"] = {s, Summary{}};
  const std::string png = dir + "/" + SweepPlotName(sweep, "lift", false);
  PlotSweep(sweep, "lift", false, png);
  EXPECT_GT(fs::file_size(png), 1000u);
  sweep.setting = Sweep::Setting::kSpeed;
  EXPECT_EQ(SweepName(sweep), "speed");
  sweep.setting = Sweep::Setting::kTebPos;
  EXPECT_EQ(SweepName(sweep), "teb");
}

}  // namespace
}  // namespace sail::eval
