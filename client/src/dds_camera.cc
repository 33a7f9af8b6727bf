#include "sail/client/dds_camera.h"

#include "sail/protocol/topics.h"

namespace sail::client {

DdsCamera::DdsCamera(const protocol::Participant& p, const std::string& world,
                     const std::string& camera, int width_px, int height_px, size_t capacity)
    : camera_(camera), frames_(capacity), capacity_(capacity) {
  if (p.shared_memory() && protocol::StreamsImageChunks(width_px, height_px))
    chunk_ = std::make_unique<protocol::Subscriber<protocol::ImageMsg, protocol::ImageChunkWire>>(
        p, protocol::topics::ImageChunk(world, camera), protocol::Qos::kSensor);
  else
    image_ = std::make_unique<protocol::Subscriber<protocol::ImageMsg>>(
        p, protocol::topics::Image(world, camera), protocol::Qos::kSensor);
}

int DdsCamera::Poll(double now_s) {
  inbox_.clear();
  if (chunk_)
    chunk_->Take(&inbox_);
  else
    image_->Take(&inbox_);
  int kept = 0;
  for (auto& f : inbox_) {
    if (f.episode < min_episode_) continue;
    if (f.seq <= last_seq_) continue;  // out of order: older than a frame we have
    // A gap in the camera's sequence is a frame lost upstream.
    if (last_seq_ > 0) age_.AddDropped(f.seq - last_seq_ - 1);
    last_seq_ = f.seq;
    age_.Add(now_s - f.stamp_s);
    const double stamp_s = f.stamp_s;
    if (frames_.Push(stamp_s, std::move(f))) ++kept;
  }
  return kept;
}

void DdsCamera::SetEpisode(uint32_t episode) {
  min_episode_ = episode;
  last_seq_ = 0;
  age_.Clear();
  frames_ = TimedCache<protocol::ImageMsg>(capacity_);
}

protocol::StreamHealthMsg DdsCamera::health() const {
  return protocol::ToStreamHealth(camera_ + "/image", age_.Summary());
}

}  // namespace sail::client
