// Checkpoint metadata (policy.json): format version, config, layout,
// normalisers, training step. Private to policy/src; no LibTorch.
#pragma once

#include <functional>
#include <string>

#include "sail/policy/config.h"
#include "sail/policy/normalizer.h"
#include "sail/policy/training_set.h"

namespace sail::policy::detail {

constexpr int kCheckpointVersion = 1;
constexpr const char* kCheckpointFormat = "sail-diffusion-policy";

struct CheckpointMeta {
  PolicyConfig config;
  PolicyLayout layout;
  LimitsNormalizer obs_normalizer, action_normalizer;
  int step = 0;
  long long parameters = 0;
  double val_loss = -1.0;
  // How model.pt stores the weights: "float32" (as trained) or "float16"
  // (PackPolicy); they are single precision in memory either way.
  std::string weights = "float32";
  // SHA-256 of model.pt as hex, written with policy.json and checked before
  // the weights load, so flipped bytes or another checkpoint's model.pt are
  // refused. Empty in checkpoints written before it was recorded.
  std::string weights_sha256;
};

// SHA-256 of a file's bytes as 64 hex digits; throws sail::Error when the
// file cannot be read.
std::string FileSha256(const std::string& path);

// Writes dir/policy.json (through a temporary file and a rename, so a crash
// never leaves half a file). Throws sail::Error when it cannot.
void WriteMeta(const std::string& dir, const CheckpointMeta& meta);
// Reads dir/policy.json; throws sail::Error naming the file and what is
// wrong (missing, not JSON, other format or version, missing fields).
CheckpointMeta ReadMeta(const std::string& dir);
// Runs `read` (a LibTorch read of `file`, a weights archive no digest vouches
// for) in a child process first: LibTorch's TorchScript parser crashes on
// some corrupt archives (found by fuzz/checkpoint_weights_fuzzer), and such a
// crash must end in an error naming the file, not in the caller. Throws
// sail::Error when the child crashed, did not finish in 120 s, or threw (its
// message); returns when it read the file.
void ReadUntrustedArchiveInChild(const std::string& file, const std::function<void()>& read);

// Throws sail::Error when dir/model.pt does not have meta's recorded digest
// (nothing to check when none is recorded).
void CheckWeightsDigest(const std::string& dir, const CheckpointMeta& meta);

}  // namespace sail::policy::detail
