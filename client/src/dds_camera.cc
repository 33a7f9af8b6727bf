#include "sail/client/dds_camera.h"

#include "sail/protocol/topics.h"

namespace sail::client {

DdsCamera::DdsCamera(const protocol::Participant& p, const std::string& world,
                     const std::string& camera, size_t capacity)
    : camera_(camera),
      sub_(p, protocol::topics::Image(world, camera), protocol::Qos::kSensor),
      frames_(capacity),
      capacity_(capacity) {}

int DdsCamera::Poll(double now_s) {
  inbox_.clear();
  sub_.Take(&inbox_);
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
