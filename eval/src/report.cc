#include "sail/eval/report.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "sail/common/check.h"
#include "sail/common/strings.h"
#include "sail/plot/line_plot.h"

namespace sail::eval {
std::string SettingsText(const EvalConfig& c, double delay_ms) {
  char setup[320];
  std::snprintf(setup, sizeof setup,
                "%d scenario(s) x %d trial(s) per task and method, lockstep (%s, %d "
                "local worker(s)%s), ",
                c.scenarios, c.trials,
                c.transport == Transport::kDds ? "server/client over DDS" : "in process", c.workers,
                c.remote ? " and remote workers" : "");
  std::string settings = setup;
  if (c.protocol.delay_actions > 0) {
    settings += "the " + c.protocol.name + " protocol (" + c.protocol.file +
                "): the delay is the " + std::to_string(c.protocol.delay_actions) +
                " actions the robot executes while inference runs, every method keeps "
                "executing meanwhile, per task c (DP-Fast; SAIL's c_fast):";
    for (const auto& t : c.tasks) {
      const TaskProtocol& p = c.protocol.tasks.at(t);
      char line[160];
      std::snprintf(line, sizeof line,
                    " %s c %.2f, SAIL gains %s, CFG w %.1f, TEB %.3f m / %.3f rad;", t.c_str(),
                    p.speed, p.sail_gains ? p.sail_gains->name.c_str() : "", p.guidance_weight,
                    p.teb_pos_m, p.teb_ori_rad);
      settings += line;
    }
  } else {
    char line[160];
    std::snprintf(line, sizeof line,
                  "modelled sensing-to-action delay %.0f ms, speed factor c = %.2f (DP-Fast; "
                  "SAIL's c_fast).",
                  delay_ms, c.speed);
    settings += line;
  }
  if (!c.guidance.empty()) {
    char line[160];
    std::snprintf(
        line, sizeof line,
        " Guided methods with CFG weight %s, TEB %s m / %s rad (given on the command "
        "line).",
        c.guidance.weight >= 0 ? std::to_string(c.guidance.weight).c_str() : "as above",
        c.guidance.teb_pos_m > 0 ? std::to_string(c.guidance.teb_pos_m).c_str() : "as above",
        c.guidance.teb_ori_rad > 0 ? std::to_string(c.guidance.teb_ori_rad).c_str() : "as above");
    settings += line;
  }
  return settings;
}

std::string EvalReport(const std::string& title, const EvalConfig& c, double delay_ms,
                       const Tables& tables, const std::map<std::string, double>& demo_s,
                       const std::string& out_dir, bool videos) {
  std::ostringstream report;
  report << "# " << title << "\n\n"
         << SettingsText(c, delay_ms) << "\n\n## Table 1 (SR = successes/episodes)\n\n"
         << tables.table1_md << "\nMean scripted demo length (SOD):";
  for (const auto& [t, s] : demo_s) report << " " << t << " " << s << " s;";
  report << "\n\n## Smoothness and runtime\n\n" << tables.smoothness_md;
  if (!tables.ablation_md.empty())
    report << "\n## Ablation (the paper's appendix layout)\n\n" << tables.ablation_md;
  if (videos) {
    report << "\n## Videos (first scenario of each method, 20 fps of sim time)\n\n";
    for (const auto& t : c.tasks)
      for (const auto& m : c.methods) {
        const std::string v = "videos/" + VideoName(t, m);
        if (!std::filesystem::exists(out_dir + "/" + v)) continue;
        report << "- [" << t << " " << m << "](" << v << ")\n";
        const std::string still = "videos/" + FilmStripName(t, m);
        if (std::filesystem::exists(out_dir + "/" + still))
          report << "\n  ![" << t << " " << m << ", six instants of the episode](" << still
                 << ")\n\n";
      }
  }
  report << "\nRecords: results.jsonl (one line per episode; rerun to resume), the settings and "
            "checkpoint digests they were recorded with in results.settings.json (a rerun with "
            "others is refused).\n";
  return report.str();
}

std::vector<double> SweepValues(const std::string& list, const std::string& option,
                                Sweep::Setting setting) {
  std::vector<double> out;
  for (const auto& v : SplitList(list)) {
    double x = 0.0;
    size_t used = 0;
    try {
      x = std::stod(v, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    SAIL_THROW_UNLESS(used == v.size() && std::isfinite(x),
                      option << ": '" << v << "' is not a number");
    switch (setting) {
      case Sweep::Setting::kSpeed:
        SAIL_THROW_UNLESS(x > 0 && x <= 1, option << ": c must be in (0, 1], got " << v);
        break;
      case Sweep::Setting::kDelay:
        SAIL_THROW_UNLESS(x >= 0 && x <= 10000,
                          option << ": a delay must be in [0, 10000] ms, got " << v);
        break;
      case Sweep::Setting::kTebPos:
        SAIL_THROW_UNLESS(x > 0 && x <= 1, option << ": a bound must be in (0, 1] m, got " << v);
        break;
    }
    out.push_back(x);
  }
  SAIL_THROW_UNLESS(!out.empty(), option << " is empty");
  return out;
}

std::string SweepName(const Sweep& sweep) {
  switch (sweep.setting) {
    case Sweep::Setting::kSpeed:
      return "speed";
    case Sweep::Setting::kTebPos:
      return "teb";
    case Sweep::Setting::kDelay:
      break;
  }
  return "delay";
}

std::string SweepPlotName(const Sweep& sweep, const std::string& task, bool tpr) {
  return std::string(tpr ? "tpr" : "sr") + "_vs_" + SweepName(sweep) + "_" + task + ".png";
}

void PlotSweep(const Sweep& sweep, const std::string& task, bool tpr, const std::string& path) {
  plot::LinePlot p;
  const char* against = "sensing-to-action delay";
  p.x_label = "modelled sensing-to-action delay (ms)";
  if (sweep.setting == Sweep::Setting::kSpeed) {
    against = "speed factor";
    p.x_label = "speed factor c (< 1 is faster)";
  } else if (sweep.setting == Sweep::Setting::kTebPos) {
    against = "guidance's tracking-error bound";
    p.x_label = "position tracking-error bound of guidance (m)";
  }
  p.title =
      task + ": " + (tpr ? "throughput with regret" : "success rate") + " against the " + against;
  p.y_label = tpr ? "TPR (1/s)" : "SR";
  for (size_t i = 0; i < sweep.methods.size(); ++i) {
    plot::Series s{
        sweep.methods[i], sweep.values, {}, plot::SeriesColor(static_cast<int>(i)), true};
    for (const Summary& summary : sweep.summaries.at(task).at(sweep.methods[i]))
      s.y.push_back(summary.episodes == 0 ? std::nan("")
                    : tpr                 ? summary.tpr.value
                          : static_cast<double>(summary.successes) / summary.episodes);
    p.series.push_back(std::move(s));
  }
  plot::SavePlot(p, path);
}

std::string SweepReport(const Sweep& sweep, const std::string& title, const std::string& table,
                        const std::vector<std::string>& value_dirs, const std::string& out_dir) {
  const std::string against = sweep.setting == Sweep::Setting::kSpeed ? "the speed factor c"
                              : sweep.setting == Sweep::Setting::kTebPos
                                  ? "guidance's tracking-error bound"
                                  : "the modelled delay";
  std::ostringstream r;
  r << "# " << title << ": " << SweepName(sweep) << " sweep\n\n" << table << "\n## Plots\n\n";
  for (const auto& t : sweep.tasks)
    r << "### " << t << "\n\n![" << t << ": TPR against " << against << "]("
      << SweepPlotName(sweep, t, true) << ")\n![" << t << ": SR against " << against << "]("
      << SweepPlotName(sweep, t, false) << ")\n\n";
  r << "## Per value\n\nTables, smoothness and (at the first value) videos:";
  for (size_t k = 0; k < value_dirs.size(); ++k)
    if (std::filesystem::exists(out_dir + "/" + value_dirs[k] + "/report.md"))
      r << " [" << SweepLabel(sweep, k) << "](" << value_dirs[k] << "/report.md)";
  r << "\n";
  return r.str();
}

}  // namespace sail::eval
