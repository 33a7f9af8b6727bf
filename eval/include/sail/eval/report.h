// What `sail eval` writes for a person: the Markdown report of one
// evaluation (its settings in words, Table 1, smoothness, the ablation
// layout, links to videos and film strips) and of a sweep (its table, SR and
// TPR plots against the swept setting, links to each value's report), and
// the parsing of a sweep's values. Pure functions of records, settings and
// what exists in the output directory.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "sail/eval/runner.h"

namespace sail::eval {

// The settings of an evaluation in one paragraph: scenarios and trials,
// transport and workers, the protocol (its delay in actions and per task c,
// gains, CFG weight and bounds) or the fixed delay `delay_ms` and c, and
// guidance given on the command line.
std::string SettingsText(const EvalConfig& config, double delay_ms);

// report.md of one evaluation in `out_dir`: the settings, Table 1, the
// demos' mean lengths, smoothness, the ablation table when there is one and,
// with `videos`, a link to every video (and film strip) in out_dir/videos.
std::string EvalReport(const std::string& title, const EvalConfig& config, double delay_ms,
                       const Tables& tables, const std::map<std::string, double>& demo_s,
                       const std::string& out_dir, bool videos);

// The values of a --speeds, --delays-ms or --teb-pos-m list (comma
// separated). Throws sail::Error naming `option` for a value that is not a
// number or out of range (c in (0, 1], a delay in [0, 10000] ms, a bound in
// (0, 1] m), or an empty list.
std::vector<double> SweepValues(const std::string& list, const std::string& option,
                                Sweep::Setting setting);

// "speed", "delay" or "teb": the sweep's files are <name>_sweep.md and
// SweepPlotName's.
std::string SweepName(const Sweep& sweep);
// The SR or TPR plot of `task` in a sweep's directory.
std::string SweepPlotName(const Sweep& sweep, const std::string& task, bool tpr);
// Writes that plot: the metric of every method against the swept setting.
void PlotSweep(const Sweep& sweep, const std::string& task, bool tpr, const std::string& path);

// report.md of a sweep in `out_dir`: its table, the SR and TPR plots per
// task, and a link to the report of each value (value_dirs[k], relative to
// out_dir) that exists.
std::string SweepReport(const Sweep& sweep, const std::string& title, const std::string& table,
                        const std::vector<std::string>& value_dirs, const std::string& out_dir);

}  // namespace sail::eval
