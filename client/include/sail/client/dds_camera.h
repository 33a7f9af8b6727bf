// One camera's frames over the topic contract, as a client receives them:
// the newest frames in a TimedCache by capture stamp (the paper's
// per-modality cache, for observation alignment), frames lost upstream
// counted from sequence gaps, and each frame's age on arrival: the sim time
// the client is at (the tick time of its newest robot state) minus the
// capture stamp, so a camera delay injected by the server is seen here.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sail/client/observation_cache.h"
#include "sail/common/latency_stats.h"
#include "sail/protocol/dds.h"

namespace sail::client {

class DdsCamera {
 public:
  // `capacity` frames are kept (>= 1). A camera of `width_px` x
  // `height_px` that streams image chunks (protocol::StreamsImageChunks) is
  // read from its image_chunk topic when the participant is on shared
  // memory (zero-copy from a server on this host; docs/dds.md), from its
  // image topic otherwise.
  DdsCamera(const protocol::Participant& participant, const std::string& world,
            const std::string& camera, int width_px, int height_px, size_t capacity = 100);

  // Takes every frame that arrived; `now_s` is the client's sim time (the
  // tick time of the newest state it read). Frames of earlier episodes are
  // skipped. Returns how many new frames were kept.
  int Poll(double now_s);

  // From now on, frames of episodes before `episode` are stale; the cache
  // and statistics restart.
  void SetEpisode(uint32_t episode);

  const std::string& camera() const { return camera_; }
  // Whether frames arrive in place through shared memory (image_chunk).
  bool zero_copy() const { return chunk_ && chunk_->zero_copy(); }
  const TimedCache<protocol::ImageMsg>& frames() const { return frames_; }
  // "<camera>/image": age on arrival (sim time), frames kept, frames lost.
  protocol::StreamHealthMsg health() const;

 private:
  std::string camera_;
  // One of the two forms of the camera's frames.
  std::unique_ptr<protocol::Subscriber<protocol::ImageMsg>> image_;
  std::unique_ptr<protocol::Subscriber<protocol::ImageMsg, protocol::ImageChunkWire>> chunk_;
  std::vector<protocol::ImageMsg> inbox_;
  TimedCache<protocol::ImageMsg> frames_;
  size_t capacity_;
  uint32_t min_episode_ = 0;
  uint64_t last_seq_ = 0;
  LatencyStats age_;
};

}  // namespace sail::client
