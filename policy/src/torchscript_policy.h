// TorchScript policies (private; the format is documented in the .cc and docs/policy.md).
#pragma once

#include <memory>
#include <string>

#include "sail/policy/policy.h"

namespace sail::policy::detail {

bool IsTorchScriptPolicy(const std::string& dir);
std::unique_ptr<Policy> LoadTorchScriptPolicy(const std::string& dir);

}  // namespace sail::policy::detail
