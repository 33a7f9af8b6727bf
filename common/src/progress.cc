#include "sail/common/progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace sail {

std::string FormatDuration(double s) {
  char buf[32];
  if (!std::isfinite(s) || s < 0) return "?";
  if (s < 60) {
    std::snprintf(buf, sizeof buf, "%.1fs", s);
  } else if (s < 3600) {
    std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%dh%02dm", static_cast<int>(s) / 3600,
                  (static_cast<int>(s) % 3600) / 60);
  }
  return buf;
}

ProgressBar::ProgressBar(std::string label, long long total, long long log_every)
    : label_(std::move(label)),
      total_(total),
      log_every_(log_every < 1 ? 1 : log_every),
      tty_(isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()) {
  Draw(false);
}

void ProgressBar::Update(long long done, const std::string& status) {
  done_ = done;
  status_ = status;
  Draw(false);
}

void ProgressBar::Finish(const std::string& status) {
  if (!status.empty()) status_ = status;
  Draw(true);
}

void ProgressBar::Draw(bool final_line) {
  if (!tty_ && !final_line && done_ != 0 && done_ - last_logged_ < log_every_ && done_ != total_)
    return;
  last_logged_ = done_;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double fraction =
      total_ > 0 ? static_cast<double>(done_) / static_cast<double>(total_) : 1.0;
  const int width = 24;
  const int filled = static_cast<int>(std::round(fraction * width));
  std::string bar(static_cast<size_t>(filled), '#');
  bar += std::string(static_cast<size_t>(width - filled), '.');
  const double eta = done_ > resumed_ ? elapsed * static_cast<double>(total_ - done_) /
                                            static_cast<double>(done_ - resumed_)
                                      : NAN;
  std::fprintf(stderr, "%s%s [%s] %lld/%lld  %s elapsed, ETA %s  %s%s", tty_ ? "\r\033[K" : "",
               label_.c_str(), bar.c_str(), done_, total_, FormatDuration(elapsed).c_str(),
               final_line ? "0s" : FormatDuration(eta).c_str(), status_.c_str(),
               tty_ && !final_line ? "" : "\n");
  std::fflush(stderr);
}

}  // namespace sail
