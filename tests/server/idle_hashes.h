// The state hash of a world after each tick of a rollout with no command
// sent (its arms hold themselves in safe stop), for determinism tests of
// what moves by itself: drawers, cloth.
#pragma once

#include <cstdint>
#include <vector>

#include "sail/server/sim_world.h"

namespace sail::server {

inline std::vector<uint64_t> IdleHashes(SimWorld* w, uint64_t seed, int ticks) {
  w->Reset(seed);
  std::vector<uint64_t> hashes;
  for (int k = 0; k < ticks; ++k) {
    w->Step();
    hashes.push_back(w->StateHash());
  }
  return hashes;
}

}  // namespace sail::server
