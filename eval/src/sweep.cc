#include "sail/eval/sweep.h"

#include <cstdio>
#include <filesystem>

#include "sail/common/check.h"
#include "sail/common/files.h"
#include "sail/eval/report.h"

namespace sail::eval {
namespace {

std::string PointDir(Sweep::Setting setting, double value) {
  char dir[32];
  switch (setting) {
    case Sweep::Setting::kSpeed:
      std::snprintf(dir, sizeof dir, "c%.2f", value);
      break;
    case Sweep::Setting::kDelay:
      std::snprintf(dir, sizeof dir, "d%.0fms", value);
      break;
    case Sweep::Setting::kTebPos:
      std::snprintf(dir, sizeof dir, "teb%.3fm", value);
      break;
  }
  return dir;
}

}  // namespace

std::vector<SweepPoint> PlanSweep(const Sweep& sweep) {
  std::vector<SweepPoint> points;
  for (size_t k = 0; k < sweep.values.size(); ++k) {
    SweepPoint p;
    p.index = k;
    p.value = sweep.values[k];
    p.dir = PointDir(sweep.setting, p.value);
    for (const auto& m : sweep.methods)
      if (k == 0 || RunsAtEveryValue(sweep, m)) p.methods.push_back(m);
    for (const SweepPoint& q : points)
      SAIL_THROW_UNLESS(q.dir != p.dir, "sweep values " << q.value << " and " << p.value
                                                        << " share the folder '" << p.dir
                                                        << "'; give values that differ there");
    points.push_back(std::move(p));
  }
  return points;
}

std::string RunSweep(Sweep* sweep, const std::string& title, const std::string& out_dir,
                     const std::function<EvalOutcome(const SweepPoint&)>& run) {
  SAIL_THROW_UNLESS(!sweep->values.empty() && !sweep->tasks.empty() && !sweep->methods.empty(),
                    "internal: a sweep needs values, tasks and methods");
  SAIL_THROW_UNLESS(sweep->summaries.empty(), "internal: a sweep that already has summaries");
  std::vector<std::string> value_dirs;
  for (const SweepPoint& p : PlanSweep(*sweep)) {
    value_dirs.push_back(p.dir);
    const EvalOutcome ran = p.methods.empty() ? EvalOutcome{} : run(p);
    for (const auto& t : sweep->tasks)
      for (const auto& m : sweep->methods) {
        std::vector<Summary>& row = sweep->summaries[t][m];
        row.push_back(p.index > 0 && !RunsAtEveryValue(*sweep, m)
                          ? row.front()
                          : SummaryOf(ran.records, t, m, ran.demo_s));
      }
  }
  std::filesystem::create_directories(out_dir);
  const std::string name = SweepName(*sweep);
  const std::string table = SweepTable(*sweep);
  WriteTextFile(out_dir + "/" + name + "_sweep.md",
                "# " + title + ": " + name + " sweep\n\n" + table);
  for (const auto& t : sweep->tasks) {
    PlotSweep(*sweep, t, true, out_dir + "/" + SweepPlotName(*sweep, t, true));
    PlotSweep(*sweep, t, false, out_dir + "/" + SweepPlotName(*sweep, t, false));
  }
  WriteTextFile(out_dir + "/report.md", SweepReport(*sweep, title, table, value_dirs, out_dir));
  return table;
}

}  // namespace sail::eval
