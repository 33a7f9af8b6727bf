// Checkpoint weights (model.pt, a TorchScript/PyTorch zip archive) beside a
// valid policy.json that records no digest, so every mutation reaches the
// weights reader itself (in its child process, then in this one).
#include <filesystem>

#include <nlohmann/json.hpp>

#include "fuzz_support.h"

namespace fs = std::filesystem;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const std::string tiny = sail::fuzz::WriteTinyCheckpoint(sail::fuzz::ScratchDir() + "/tiny");
  const std::string dir = sail::fuzz::ScratchDir() + "/checkpoint";
  fs::create_directories(dir);
  nlohmann::json meta = nlohmann::json::parse(sail::fuzz::ReadFile(tiny + "/policy.json"));
  meta.erase("weights_sha256");
  sail::fuzz::WriteFile(dir + "/policy.json", meta.dump(2));
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string dir = sail::fuzz::ScratchDir() + "/checkpoint";
  sail::fuzz::WriteFile(dir + "/model.pt", data, size);
  sail::fuzz::LoadAndPredict(dir);
  return 0;
}
