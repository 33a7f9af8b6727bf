// The loop of `sail eval --speeds / --delays-ms / --teb-pos-m`: one
// evaluation per value of the swept setting, each in a folder of its own,
// then the sweep's table, plots and report. The evaluation of one value is
// the caller's (`sail eval` runs the runner on its options), so the loop is
// tested without running a policy.
#pragma once

#include <cstddef>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "sail/eval/metrics.h"
#include "sail/eval/runner.h"

namespace sail::eval {

// One value of a sweep as it is evaluated: values[index], the folder of its
// evaluation under the sweep's ("c0.50", "d100ms", "teb0.020m") and the
// methods evaluated there.
struct SweepPoint {
  size_t index = 0;
  double value = 0.0;
  std::string dir;
  std::vector<std::string> methods;
};

// The points of `sweep` in order: at the first value every method, later
// only those that RunsAtEveryValue (possibly none: nothing to run there).
// Throws sail::Error when two values would share a folder (c 0.5 and
// 0.501 are both "c0.50").
std::vector<SweepPoint> PlanSweep(const Sweep& sweep);

// What one evaluation gave: every record of its grid and, per task, the
// demos' mean length that SOD uses.
struct EvalOutcome {
  std::vector<EpisodeRecord> records;
  std::map<std::string, double> demo_s;
};

// Evaluates every point that has methods with `run` (in order), fills
// sweep->summaries (a method evaluated only at the first value repeats its
// summary there at every value) and writes to `out_dir`: <name>_sweep.md
// (titled `title`), the SR and TPR plots per task (SweepPlotName) and
// report.md. Returns the sweep's table. Requires sweep->values, tasks and
// methods to be set, and no summaries yet.
std::string RunSweep(Sweep* sweep, const std::string& title, const std::string& out_dir,
                     const std::function<EvalOutcome(const SweepPoint&)>& run);

}  // namespace sail::eval
