// What the fuzz targets share. Each target feeds one reader of untrusted
// input the bytes libFuzzer gives it, the way `sail` would meet them (most
// readers take a file, so the bytes go to a file first), and holds it to the
// project's rule: a bad input ends in a sail::Error that names it, and an
// accepted one builds something sound. Any other exception, a signal, a
// sanitizer report or a broken invariant (SAIL_FUZZ_ASSERT) is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace sail::fuzz {

// A scratch folder private to this process (removed at exit), under
// $TMPDIR or /tmp.
const std::string& ScratchDir();

// Writes `size` bytes to `path`, replacing it.
void WriteFile(const std::string& path, const uint8_t* data, size_t size);
void WriteFile(const std::string& path, const std::string& text);
std::string ReadFile(const std::string& path);

// Aborts with `what` on stderr: libFuzzer reports the input as a crash.
[[noreturn]] void Fail(const std::string& what);

// A sail::Error for input at `path` must say which input it is about.
void ExpectNamesInput(const std::string& message, const std::string& path);

// Trains the smallest diffusion policy (two 8/16 U-Net levels, one step) on
// a synthetic task into `dir` (policy.json + model.pt): a checkpoint that
// loads in milliseconds, so the checkpoint targets can go past the loader
// into inference. Returns `dir`.
std::string WriteTinyCheckpoint(const std::string& dir);

// Loads the checkpoint in `dir` as `sail` does; a refusal must name it. An
// accepted checkpoint predicts a finite chunk of its length for a finite
// observation, or refuses the observation with a reason.
void LoadAndPredict(const std::string& dir);

}  // namespace sail::fuzz

#define SAIL_FUZZ_ASSERT(cond, what)                                   \
  do {                                                                 \
    if (!(cond)) ::sail::fuzz::Fail(std::string(#cond ": ") + (what)); \
  } while (0)
