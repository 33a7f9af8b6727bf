// The checkpoint-backed Policy implementations (private to policy/src) and
// the checks they share: DiffusionPolicy (diffusion_policy.cc) and ActPolicy
// (act_policy.cc), one per backbone; LoadPolicy picks by the checkpoint's.
#pragma once

#include <memory>

#include "checkpoint.h"
#include "network.h"
#include "sail/policy/policy.h"

namespace sail::policy::detail {

// Throws sail::Error unless `in` has the T_o x obs_dim finite observation
// rows and the camera frames the policy needs.
void CheckPolicyInput(const PolicyInput& in, const PolicyConfig& c, const PolicyLayout& l);

// Finite weights can still overflow single precision on the way (weights
// near 1e38, a corrupt normaliser): such an output never reaches a robot.
// Throws sail::Error when `out` holds a non-finite value.
void CheckPolicyOutput(const PolicyOutput& out);

// ACT: one deterministic chunk per call (z = 0). It takes no future-action
// condition: Predict ignores `condition` and `guidance` and reports
// guided = false; the runtime keeps its chunks consistent by temporal
// ensembling. Precondition: meta.config.backbone is "act".
std::unique_ptr<Policy> MakeActPolicy(CheckpointMeta meta, std::unique_ptr<ActNetwork> net);

}  // namespace sail::policy::detail
