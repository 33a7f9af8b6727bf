// A one-line progress bar on stderr for long work (demo collection,
// training, evaluation): done/total, rate, ETA and a caller's status text.
// Redrawn in place on a terminal; on a pipe or file, one line every
// `log_every` steps so logs stay readable.
#pragma once

#include <chrono>
#include <string>

namespace sail {

class ProgressBar {
 public:
  ProgressBar(std::string label, long long total, long long log_every = 10);
  // Work resumed at `done` items: rates and ETA count from there.
  void Resume(long long done) { done_ = resumed_ = done; }
  // Sets the number of finished items and the status text, and redraws.
  void Update(long long done, const std::string& status = "");
  // Draws the final state and ends the line.
  void Finish(const std::string& status = "");

 private:
  void Draw(bool final_line);
  std::string label_, status_;
  long long total_, done_ = 0, resumed_ = 0, log_every_, last_logged_ = -1;
  bool tty_;
  std::chrono::steady_clock::time_point start_;
};

// "1h02m", "3m05s", "12.5s".
std::string FormatDuration(double seconds);

}  // namespace sail
