// DDPM noise schedules and the DDIM update, in plain C++ (no LibTorch), so
// the numbers the policy uses can be checked against the formulas directly.
// Conventions follow Ho et al. 2020 (DDPM) and Song et al. 2021 (DDIM, eta = 0)
// as used by Diffusion Policy (Chi et al. 2023): epsilon prediction, the
// "squaredcos_cap_v2" schedule of Nichol & Dhariwal 2021, "leading" DDIM
// timesteps, and the final step to alpha_bar = 1.
#pragma once

#include <vector>

namespace sail::policy {

struct NoiseSchedule {
  std::vector<double> betas;           // beta_t, t = 0 .. T-1
  std::vector<double> alphas;          // 1 - beta_t
  std::vector<double> alphas_cumprod;  // alpha_bar_t = prod_{s <= t} alpha_s
  int steps() const { return static_cast<int>(betas.size()); }

  // beta_t = min(1 - abar(t+1)/abar(t), 0.999), abar(s) = cos^2((s/T + 0.008)/1.008 pi/2).
  static NoiseSchedule SquaredCosCapV2(int train_steps);
  // Linearly spaced betas (DDPM's original), for comparison.
  static NoiseSchedule Linear(int train_steps, double beta_start = 1e-4, double beta_end = 0.02);
};

// The DDIM timesteps for `inference_steps` out of `train_steps`, descending:
// (k * (train_steps / inference_steps)) for k = inference_steps-1 .. 0.
// Precondition: 0 < inference_steps <= train_steps.
std::vector<int> DdimTimesteps(int train_steps, int inference_steps);

// One deterministic DDIM step for one scalar: from x_t and the predicted
// noise eps at timestep t to x at `prev_t` (-1 means alpha_bar = 1).
// x0 = (x_t - sqrt(1 - abar_t) eps) / sqrt(abar_t), clipped to [-clip, clip]
// when clip > 0; x_prev = sqrt(abar_prev) x0 + sqrt(1 - abar_prev) eps.
double DdimStep(const NoiseSchedule& s, int t, int prev_t, double x_t, double eps, double clip);

}  // namespace sail::policy
