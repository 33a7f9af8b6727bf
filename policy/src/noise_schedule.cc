#include "sail/policy/noise_schedule.h"

#include <algorithm>
#include <cmath>

#include "sail/common/check.h"

namespace sail::policy {
namespace {

NoiseSchedule FromBetas(std::vector<double> betas) {
  NoiseSchedule s;
  s.betas = std::move(betas);
  double cumprod = 1.0;
  for (double b : s.betas) {
    s.alphas.push_back(1.0 - b);
    cumprod *= 1.0 - b;
    s.alphas_cumprod.push_back(cumprod);
  }
  return s;
}

}  // namespace

NoiseSchedule NoiseSchedule::SquaredCosCapV2(int n) {
  SAIL_THROW_UNLESS(n > 0, "noise schedule needs a positive number of steps, got " << n);
  auto alpha_bar = [](double s) {
    const double c = std::cos((s + 0.008) / 1.008 * M_PI / 2.0);
    return c * c;
  };
  std::vector<double> betas;
  for (int i = 0; i < n; ++i) {
    const double t1 = static_cast<double>(i) / n, t2 = static_cast<double>(i + 1) / n;
    betas.push_back(std::min(1.0 - alpha_bar(t2) / alpha_bar(t1), 0.999));
  }
  return FromBetas(std::move(betas));
}

NoiseSchedule NoiseSchedule::Linear(int n, double beta_start, double beta_end) {
  SAIL_THROW_UNLESS(n > 1, "linear schedule needs at least 2 steps, got " << n);
  std::vector<double> betas;
  for (int i = 0; i < n; ++i) betas.push_back(beta_start + (beta_end - beta_start) * i / (n - 1));
  return FromBetas(std::move(betas));
}

std::vector<int> DdimTimesteps(int train_steps, int inference_steps) {
  SAIL_THROW_UNLESS(inference_steps > 0 && inference_steps <= train_steps,
                    "DDIM needs 0 < inference steps (" << inference_steps << ") <= train steps ("
                                                       << train_steps << ")");
  const int ratio = train_steps / inference_steps;
  std::vector<int> t;
  for (int k = inference_steps - 1; k >= 0; --k) t.push_back(k * ratio);
  return t;
}

double DdimStep(const NoiseSchedule& s, int t, int prev_t, double x_t, double eps, double clip) {
  SAIL_THROW_UNLESS(t >= 0 && t < s.steps() && prev_t < t,
                    "DDIM step from " << t << " to " << prev_t);
  const double abar = s.alphas_cumprod[static_cast<size_t>(t)];
  const double abar_prev = prev_t >= 0 ? s.alphas_cumprod[static_cast<size_t>(prev_t)] : 1.0;
  double x0 = (x_t - std::sqrt(1.0 - abar) * eps) / std::sqrt(abar);
  if (clip > 0) x0 = std::clamp(x0, -clip, clip);
  return std::sqrt(abar_prev) * x0 + std::sqrt(1.0 - abar_prev) * eps;
}

}  // namespace sail::policy
