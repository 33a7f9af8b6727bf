// Latency histogram files (one delay in seconds per line): the loader, and a
// histogram stream spec drawing from what it accepts.
#include <cmath>

#include "fuzz_support.h"
#include "sail/common/check.h"
#include "sail/common/latency.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace sail;
  const std::string path = fuzz::ScratchDir() + "/histogram.txt";
  fuzz::WriteFile(path, data, size);
  std::vector<double> samples;
  try {
    samples = LoadLatencyHistogram(path);
  } catch (const Error& e) {
    fuzz::ExpectNamesInput(e.what(), path);
    return 0;
  }
  SAIL_FUZZ_ASSERT(!samples.empty(), "an accepted histogram has no samples");
  for (double s : samples)
    SAIL_FUZZ_ASSERT(std::isfinite(s) && s >= 0 && s <= 60,
                     "an accepted histogram holds " + std::to_string(s) + " s");
  LatencySampler sampler(ParseLatencySpec("histogram=" + path, "state"), 3);
  for (int i = 0; i < 16; ++i) {
    const double d = sampler.Next().delay_s;
    SAIL_FUZZ_ASSERT(std::isfinite(d) && d >= 0, "drew " + std::to_string(d) + " s");
  }
  return 0;
}
