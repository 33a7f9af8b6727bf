// A training run's learning curve: one row per logged step, written as
// <checkpoint>/loss.csv and drawn as <checkpoint>/loss.png. Resuming a run
// reads its rows back, so the CSV holds every value to full precision.
#pragma once

#include <string>
#include <vector>

namespace sail::policy {

struct CurvePoint {
  int step = 0;
  double loss = 0.0;           // mean training loss since the previous row
  double val_loss = -1.0;      // validation loss measured at this step (< 0: none)
  double learning_rate = 0.0;  // at this step
  double success = -1.0;       // rollout success rate at this step (< 0: none)
};

// loss.csv: "step,loss,val_loss,learning_rate,success", an empty field for
// a value not measured; written through a temporary file and a rename.
// Throws sail::Error when the file cannot be written.
void WriteLearningCurve(const std::vector<CurvePoint>& curve, const std::string& csv_path);

// The rows WriteLearningCurve wrote (also those of files without the success
// column). Throws sail::Error naming the file and row for a malformed row or
// a file that cannot be read.
std::vector<CurvePoint> ReadLearningCurve(const std::string& csv_path);

// loss.png: the training and validation losses (log scale) and, below them
// on the same step axis, the success rate where rollouts were run. Nothing
// is drawn for an empty curve.
void PlotLearningCurve(const std::vector<CurvePoint>& curve, const std::string& png_path);

}  // namespace sail::policy
