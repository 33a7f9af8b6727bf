// Checkpoint metadata (policy.json) beside valid weights: the loader, and one
// inference of whatever it accepts.
#include <filesystem>

#include "fuzz_support.h"

namespace fs = std::filesystem;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const std::string dir = sail::fuzz::ScratchDir() + "/checkpoint";
  sail::fuzz::WriteTinyCheckpoint(sail::fuzz::ScratchDir() + "/tiny");
  fs::create_directories(dir);
  fs::copy_file(sail::fuzz::ScratchDir() + "/tiny/model.pt", dir + "/model.pt");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string dir = sail::fuzz::ScratchDir() + "/checkpoint";
  sail::fuzz::WriteFile(dir + "/policy.json", data, size);
  sail::fuzz::LoadAndPredict(dir);
  return 0;
}
