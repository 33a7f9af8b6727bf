#include "sail/eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core.hpp>

#include "sail/common/check.h"

namespace sail::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Wilson score interval for k successes of n at 95 %.
Interval Wilson(int k, int n) {
  if (n == 0) return {kNaN, kNaN, kNaN};
  const double z = 1.96, p = static_cast<double>(k) / n;
  const double d = 1 + z * z / n;
  const double centre = (p + z * z / (2 * n)) / d;
  const double half = z * std::sqrt(p * (1 - p) / n + z * z / (4.0 * n * n)) / d;
  return {p, std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

// Mean and 95 % normal interval.
Interval MeanInterval(const std::vector<double>& x) {
  if (x.empty()) return {kNaN, kNaN, kNaN};
  double mean = 0.0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  double var = 0.0;
  for (double v : x) var += (v - mean) * (v - mean);
  const double se =
      x.size() > 1
          ? std::sqrt(var / static_cast<double>(x.size() - 1) / static_cast<double>(x.size()))
          : 0.0;
  return {mean, mean - 1.96 * se, mean + 1.96 * se};
}

// The previous chunk's position at t, linearly between its scheduled actions
// (NaN outside them).
Eigen::Vector3d PlanAt(const TimedChunk& c, double t) {
  const auto& ts = c.times_s;
  if (ts.empty() || t < ts.front() - 1e-12 || t > ts.back() + 1e-12)
    return Eigen::Vector3d::Constant(kNaN);
  size_t k = 0;
  while (k + 2 < ts.size() && ts[k + 1] < t) ++k;
  if (ts.size() == 1) return c.positions_m.row(0).transpose();
  const double s = std::clamp((t - ts[k]) / (ts[k + 1] - ts[k]), 0.0, 1.0);
  return ((1 - s) * c.positions_m.row(static_cast<Eigen::Index>(k)) +
          s * c.positions_m.row(static_cast<Eigen::Index>(k + 1)))
      .transpose();
}

// Mean of a field over the records where it is finite; NaN when none is.
double FiniteMean(const std::vector<EpisodeRecord>& e, double EpisodeRecord::*field) {
  double sum = 0.0;
  int n = 0;
  for (const EpisodeRecord& r : e)
    if (std::isfinite(r.*field)) {
      sum += r.*field;
      ++n;
    }
  return n ? sum / n : kNaN;
}

}  // namespace

Summary Summarize(const std::vector<EpisodeRecord>& e, double demo_s) {
  Summary s;
  s.episodes = static_cast<int>(e.size());
  std::vector<double> tpr;
  double t_ok = 0.0;
  for (const EpisodeRecord& r : e) {
    SAIL_THROW_UNLESS(r.time_s > 0 && r.t_max_s > 0,
                      "episode " << r.task << "/" << r.method << "/" << r.scenario
                                 << ": duration and time limit must be > 0");
    s.successes += r.success;
    if (r.success) t_ok += r.time_s;
    tpr.push_back(r.success ? 1.0 / r.time_s : -1.0 / r.t_max_s);
    if (!std::isfinite(r.sparc) || !std::isfinite(r.ldlj)) ++s.smoothness_left_out;
    s.guided_ratio += r.guided_ratio / s.episodes;
    s.exhaustions += static_cast<double>(r.exhaustions) / s.episodes;
  }
  // CON and WED over the episodes where consecutive chunks overlapped.
  s.con_m = FiniteMean(e, &EpisodeRecord::con_m);
  s.wed_m = FiniteMean(e, &EpisodeRecord::wed_m);
  // Smoothness likewise: an episode without a profile is left out (and
  // counted), not averaged in as perfectly smooth.
  s.sparc = FiniteMean(e, &EpisodeRecord::sparc);
  s.ldlj = FiniteMean(e, &EpisodeRecord::ldlj);
  s.sr = Wilson(s.successes, s.episodes);
  s.tpr = MeanInterval(tpr);
  s.atr_s = s.successes ? t_ok / s.successes : kNaN;
  s.sod = s.successes && demo_s > 0 ? demo_s / s.atr_s : kNaN;
  return s;
}

Eigen::VectorXd SpeedProfile(const Eigen::MatrixXd& p, double fs_hz) {
  SAIL_THROW_UNLESS(p.rows() >= 2 && fs_hz > 0, "speed profile needs 2 samples and fs > 0");
  Eigen::VectorXd v(p.rows() - 1);
  for (Eigen::Index k = 0; k + 1 < p.rows(); ++k) v[k] = (p.row(k + 1) - p.row(k)).norm() * fs_hz;
  return v;
}

double Sparc(const Eigen::VectorXd& v, double fs_hz, const SparcConfig& c) {
  SAIL_THROW_UNLESS(v.size() >= 2 && fs_hz > 0 && v.allFinite(), "SPARC needs a finite profile");
  // Magnitude spectrum of the zero-padded profile, normalised to its peak.
  const int nfft =
      1 << (static_cast<int>(std::ceil(std::log2(static_cast<double>(v.size())))) + c.pad_level);
  cv::Mat in = cv::Mat::zeros(1, nfft, CV_64F), out;
  for (Eigen::Index k = 0; k < v.size(); ++k) in.at<double>(0, static_cast<int>(k)) = v[k];
  cv::dft(in, out, cv::DFT_COMPLEX_OUTPUT);
  std::vector<double> f, m;
  double peak = 0.0;
  for (int k = 0; k < nfft; ++k) {
    const double freq = fs_hz * k / nfft;
    if (freq > c.cutoff_hz) break;
    const cv::Vec2d z = out.at<cv::Vec2d>(0, k);
    f.push_back(freq);
    m.push_back(std::hypot(z[0], z[1]));
  }
  for (int k = 0; k < nfft; ++k) {
    const cv::Vec2d z = out.at<cv::Vec2d>(0, k);
    peak = std::max(peak, std::hypot(z[0], z[1]));
  }
  SAIL_THROW_UNLESS(peak > 0, "SPARC of a zero speed profile");
  for (double& x : m) x /= peak;
  // The band between the first and last magnitudes above the threshold.
  size_t lo = 0, hi = m.size();
  while (lo < m.size() && m[lo] < c.amplitude_threshold) ++lo;
  while (hi > lo && m[hi - 1] < c.amplitude_threshold) --hi;
  if (hi - lo < 2) return kNaN;
  const double span = f[hi - 1] - f[lo];
  double arc = 0.0;
  for (size_t k = lo + 1; k < hi; ++k) arc += std::hypot((f[k] - f[k - 1]) / span, m[k] - m[k - 1]);
  return -arc;
}

double Ldlj(const Eigen::VectorXd& v, double fs_hz) {
  SAIL_THROW_UNLESS(v.size() >= 3 && fs_hz > 0 && v.allFinite(), "LDLJ needs 3 finite samples");
  const double dt = 1.0 / fs_hz, duration = static_cast<double>(v.size()) * dt;
  const double peak = v.cwiseAbs().maxCoeff();
  SAIL_THROW_UNLESS(peak > 0, "LDLJ of a zero speed profile");
  double integral = 0.0;
  for (Eigen::Index k = 0; k + 2 < v.size(); ++k) {
    const double jerk = (v[k + 2] - 2 * v[k + 1] + v[k]) / (dt * dt);
    integral += jerk * jerk * dt;
  }
  return -std::log(std::abs(-std::pow(duration, 3) / (peak * peak) * integral));
}

double Consistency(const std::vector<TimedChunk>& chunks) {
  double sum = 0.0;
  int n = 0;
  for (size_t k = 1; k < chunks.size(); ++k) {
    const TimedChunk& now = chunks[k];
    // The new chunk's first action after the switch.
    for (size_t j = 0; j < now.times_s.size(); ++j) {
      if (now.times_s[j] <= now.t_switch_s) continue;
      const Eigen::Vector3d old = PlanAt(chunks[k - 1], now.times_s[j]);
      if (old.allFinite()) {
        sum += (now.positions_m.row(static_cast<Eigen::Index>(j)).transpose() - old).norm();
        ++n;
      }
      break;
    }
  }
  return n ? sum / n : kNaN;
}

double WeightedEuclideanDistance(const std::vector<TimedChunk>& chunks, double decay) {
  SAIL_THROW_UNLESS(decay > 0 && decay <= 1, "WED decay must be in (0, 1]");
  double sum = 0.0;
  int n = 0;
  for (size_t k = 1; k < chunks.size(); ++k) {
    const TimedChunk& now = chunks[k];
    double num = 0.0, den = 0.0, w = 1.0;
    for (size_t j = 0; j < now.times_s.size(); ++j) {
      if (now.times_s[j] <= now.t_switch_s) continue;
      const Eigen::Vector3d old = PlanAt(chunks[k - 1], now.times_s[j]);
      if (!old.allFinite()) break;  // past the old plan: no overlap
      num += w * (now.positions_m.row(static_cast<Eigen::Index>(j)).transpose() - old).norm();
      den += w;
      w *= decay;
    }
    if (den > 0) {
      sum += num / den;
      ++n;
    }
  }
  return n ? sum / n : kNaN;
}

}  // namespace sail::eval
