// Latency experiment files (YAML: stream -> SPEC, docs/dds.md), with a valid
// histogram file beside them: the loader, and draws from what it accepts.
#include <cmath>

#include "fuzz_support.h"
#include "sail/common/check.h"
#include "sail/common/latency.h"

namespace {

void ExpectSaneDraws(const sail::LatencySpec& spec, const std::string& stream) {
  sail::LatencySampler sampler(spec, 7);
  for (int i = 0; i < 64; ++i) {
    const sail::LatencySampler::Draw d = sampler.Next();
    SAIL_FUZZ_ASSERT(d.dropped || (std::isfinite(d.delay_s) && d.delay_s >= 0 && d.delay_s <= 60),
                     "stream " + stream + " drew a delay of " + std::to_string(d.delay_s) + " s");
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  sail::fuzz::WriteFile(sail::fuzz::ScratchDir() + "/histogram.txt",
                        "# seconds\n0.010\n0.012\n0.030\n0.011\n");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace sail;
  const std::string path = fuzz::ScratchDir() + "/latency.yaml";
  fuzz::WriteFile(path, data, size);
  LatencyConfig config;
  try {
    config = LoadLatencyConfig(path);
  } catch (const Error& e) {
    fuzz::ExpectNamesInput(e.what(), path);
    return 0;
  }
  ExpectSaneDraws(config.state, "state");
  ExpectSaneDraws(config.command, "command");
  ExpectSaneDraws(config.gripper, "gripper");
  ExpectSaneDraws(config.inference, "inference");
  for (const auto& [camera, spec] : config.cameras) ExpectSaneDraws(spec, "camera " + camera);
  SAIL_FUZZ_ASSERT(std::isfinite(LatencyPlanningBound(config.inference)),
                   "the inference delay's planning bound is not finite");
  return 0;
}
