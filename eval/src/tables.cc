#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <utility>

#include "sail/eval/runner.h"

namespace sail::eval {
namespace {

std::string Fmt(const char* f, double v) {
  if (!std::isfinite(v)) return "-";
  char buf[48];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// The ablation table's columns, in the paper's order, with its headings.
const std::vector<std::pair<std::string, std::string>>& AblationColumns() {
  static const std::vector<std::pair<std::string, std::string>> columns = {
      {"dp", "DP"},
      {"sail", "SAIL"},
      {"sail_no_hg", "-HG"},
      {"sail_no_as", "-AS"},
      {"sail_no_c", "-C"},
      {"sail_commanded", "Commanded poses"},
      {"sail_gripper", "Gripper-event speed"}};
  return columns;
}

// The paper's ablation layout (its appendix table): per task, rows SR, TPR,
// ATR, SOD; columns DP, SAIL and its ablations, those configured. Empty
// unless SAIL and at least one ablation are.
std::string AblationTable(const std::vector<EpisodeRecord>& records, const EvalConfig& c,
                          const std::map<std::string, double>& demo_length_s) {
  auto configured = [&c](const std::string& m) {
    return std::find(c.methods.begin(), c.methods.end(), m) != c.methods.end();
  };
  std::vector<std::pair<std::string, std::string>> columns;
  for (const auto& col : AblationColumns())
    if (configured(col.first)) columns.push_back(col);
  const bool has_ablation = std::any_of(columns.begin(), columns.end(), [](const auto& col) {
    return col.first != "dp" && col.first != "sail";
  });
  if (!configured("sail") || !has_ablation) return "";
  std::ostringstream md;
  md << "| task | metric |";
  for (const auto& col : columns) md << " " << col.second << " |";
  md << "\n| --- | --- |";
  for (size_t i = 0; i < columns.size(); ++i) md << " --- |";
  md << "\n";
  for (const auto& t : c.tasks) {
    std::vector<Summary> s;
    for (const auto& col : columns) s.push_back(SummaryOf(records, t, col.first, demo_length_s));
    // One row per metric; a method without episodes shows a dash.
    auto row = [&](const std::string& task_cell, const char* metric, auto cell) {
      md << "| " << task_cell << " | " << metric << " |";
      for (const Summary& x : s) md << " " << (x.episodes == 0 ? "-" : cell(x)) << " |";
      md << "\n";
    };
    row(t, "SR", [](const Summary& x) { return Fmt("%.2f", x.sr.value); });
    row("", "TPR", [](const Summary& x) { return Fmt("%.3f", x.tpr.value); });
    row("", "ATR (s)", [](const Summary& x) { return Fmt("%.2f", x.atr_s); });
    row("", "SOD", [](const Summary& x) { return Fmt("%.2f", x.sod); });
  }
  return md.str();
}

}  // namespace

Summary SummaryOf(const std::vector<EpisodeRecord>& records, const std::string& task,
                  const std::string& method, const std::map<std::string, double>& demo_length_s) {
  std::vector<EpisodeRecord> episodes;
  for (const auto& r : records)
    if (r.task == task && r.method == method) episodes.push_back(r);
  const auto it = demo_length_s.find(task);
  return Summarize(episodes, it == demo_length_s.end() ? std::nan("") : it->second);
}

Tables MakeTables(const std::vector<EpisodeRecord>& records, const EvalConfig& c,
                  const std::map<std::string, double>& demo_length_s) {
  std::ostringstream md, csv, smooth;
  // Table 1: methods x tasks x {SR, TPR, ATR, SOD}.
  md << "| method |";
  std::string rule = "| --- |";
  csv << "method";
  for (const auto& t : c.tasks) {
    md << " " << t << " SR | TPR | ATR (s) | SOD |";
    rule += " --- | --- | --- | --- |";
    csv << "," << t << "_sr," << t << "_sr_low," << t << "_sr_high," << t << "_tpr," << t
        << "_atr_s," << t << "_sod," << t << "_episodes";
  }
  md << "\n" << rule << "\n";
  csv << "\n";
  smooth << "| task | method | SR | SPARC | LDLJ | CON (mm) | WED (mm) | guided | exhaustions |\n"
         << "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& m : c.methods) {
    md << "| " << m << " |";
    csv << m;
    for (const auto& t : c.tasks) {
      const Summary s = SummaryOf(records, t, m, demo_length_s);
      if (s.episodes == 0) {
        md << " - | - | - | - |";
        csv << ",,,,,,,0";
        continue;
      }
      md << " " << s.successes << "/" << s.episodes << " | " << Fmt("%.3f", s.tpr.value) << " | "
         << Fmt("%.1f", s.atr_s) << " | " << Fmt("%.2f", s.sod) << " |";
      csv << "," << s.sr.value << "," << s.sr.low << "," << s.sr.high << "," << s.tpr.value << ","
          << Fmt("%.3f", s.atr_s) << "," << Fmt("%.3f", s.sod) << "," << s.episodes;
      smooth << "| " << t << " | " << m << " | " << Fmt("%.2f", s.sr.value) << " | "
             << Fmt("%.2f", s.sparc)
             << (s.smoothness_left_out
                     ? " (" + std::to_string(s.smoothness_left_out) + " without a profile)"
                     : std::string())
             << " | " << Fmt("%.2f", s.ldlj) << " | " << Fmt("%.1f", 1000 * s.con_m) << " | "
             << Fmt("%.1f", 1000 * s.wed_m) << " | " << Fmt("%.0f%%", 100 * s.guided_ratio) << " | "
             << Fmt("%.1f", s.exhaustions) << " |\n";
    }
    md << "\n";
    csv << "\n";
  }
  return {md.str(), csv.str(), smooth.str(), AblationTable(records, c, demo_length_s)};
}

bool DependsOnSpeed(const std::string& method) {
  const client::MethodSpec slow = client::MethodByName(method, 1.0),
                           fast = client::MethodByName(method, 0.5);
  return slow.speed.c_fast != fast.speed.c_fast || slow.speed.c_slow != fast.speed.c_slow;
}

bool RunsAtEveryValue(const Sweep& sweep, const std::string& method) {
  switch (sweep.setting) {
    case Sweep::Setting::kDelay:
      return true;
    case Sweep::Setting::kTebPos:
      return client::MethodByName(method).guidance.weight > 0;
    case Sweep::Setting::kSpeed:
      break;
  }
  return DependsOnSpeed(method);
}

std::string SweepLabel(const Sweep& sweep, size_t k) {
  const double v = sweep.values.at(k);
  switch (sweep.setting) {
    case Sweep::Setting::kSpeed:
      return "c = " + Fmt("%.2f", v);
    case Sweep::Setting::kTebPos:
      return "TEB " + Fmt("%.3f m", v);
    case Sweep::Setting::kDelay:
      break;
  }
  return Fmt("%.0f ms", v);
}

std::string SweepTable(const Sweep& sweep) {
  std::ostringstream md;
  for (const auto& t : sweep.tasks) {
    md << "### " << t << "\n\n| method |";
    std::string rule = "| --- |";
    for (size_t k = 0; k < sweep.values.size(); ++k) {
      md << " " << SweepLabel(sweep, k) << " SR | TPR |";
      rule += " --- | --- |";
    }
    md << "\n" << rule << "\n";
    const auto task = sweep.summaries.find(t);
    for (const auto& m : sweep.methods) {
      md << "| " << m << " |";
      const std::vector<Summary>* row = nullptr;
      if (task != sweep.summaries.end()) {
        const auto it = task->second.find(m);
        if (it != task->second.end()) row = &it->second;
      }
      for (size_t k = 0; k < sweep.values.size(); ++k) {
        if (!row || k >= row->size() || (*row)[k].episodes == 0) {
          md << " - | - |";
          continue;
        }
        const Summary& s = (*row)[k];
        md << " " << s.successes << "/" << s.episodes << " | " << Fmt("%.3f", s.tpr.value) << " |";
      }
      md << "\n";
    }
    md << "\n";
  }
  return md.str();
}

}  // namespace sail::eval
