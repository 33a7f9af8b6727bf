// Writing camera images out: encoded bytes (JPEG, PNG), image files, videos
// and film strips (OpenCV). Apart from the renderer, so what only writes
// images (evaluation reports, demo videos, the server's encoded frames)
// does not depend on how they were rendered.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sail/common/enum_names.h"
#include "sail/server/camera_image.h"

namespace sail::server {

// How a camera frame's bytes are published: "rgb8" (raw, 3 bytes a pixel),
// "jpeg" or "png" (OpenCV). The name is the Image message's `encoding`.
enum class ImageEncoding { kRgb8, kJpeg, kPng };

// Appends frames to a video file (OpenCV; MJPG in .avi, mp4v in .mp4).
class VideoRecorder {
 public:
  // Throws sail::Error when the file cannot be opened for writing.
  VideoRecorder(const std::string& path, int width_px, int height_px, double fps);
  ~VideoRecorder();
  void Add(const CameraImage& frame);  // frame must have the recorder's size
  int frames() const { return frames_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int frames_ = 0;
};

// A still of an episode for a person to glance at: `tiles` frames at
// evenly spaced sim times from the first frame added to the last, side by
// side, each labelled with its time. Keeps at most 4 * tiles + 1 frames and
// the newest however long the episode (every other kept frame is dropped
// when full), so filming a 40 s episode at 320x240 costs about 6 MB.
class FilmStrip {
 public:
  // Precondition: tiles >= 2. Throws sail::Error otherwise.
  explicit FilmStrip(int tiles = 6);
  // Frames must all have the first one's size and come in time order.
  void Add(const CameraImage& frame, double time_s);
  int tiles() const { return tiles_; }
  // The sim times of the frames Write would tile (fewer than tiles() when
  // fewer frames were added).
  std::vector<double> TileTimes() const;
  // Writes the strip (JPEG at quality 85, PNG, or what OpenCV infers from
  // the name): tiles separated by 4 px, a time label in each. Throws
  // sail::Error when no frame was added or the file cannot be written.
  void Write(const std::string& path) const;

 private:
  struct Kept {
    double time_s;
    std::vector<uint8_t> rgb;
  };
  std::vector<const Kept*> Picks() const;
  int tiles_;
  int width_px_ = 0, height_px_ = 0;
  std::vector<Kept> kept_;  // every stride_-th frame added, oldest first
  Kept newest_{0.0, {}};
  long added_ = 0, stride_ = 1;
};

// The image's bytes in `encoding` into `out`: its RGB rows as they are
// (kRgb8), or a JPEG (quality 90) or PNG (fast compression) file's bytes.
void EncodeImage(const CameraImage& image, ImageEncoding encoding, std::vector<uint8_t>* out);

// Writes an RGB image as PNG (or any format OpenCV infers from the name).
void WriteImage(const CameraImage& image, const std::string& path);
// Depth as a 16-bit PNG in millimetres.
void WriteDepthImage(const CameraImage& image, const std::string& path);

}  // namespace sail::server

namespace sail {
template <>
struct EnumNames<server::ImageEncoding> {
  static constexpr const char* kWhat = "image encoding";
  static constexpr std::array<std::pair<server::ImageEncoding, const char*>, 3> kNames = {
      {{server::ImageEncoding::kRgb8, "rgb8"},
       {server::ImageEncoding::kJpeg, "jpeg"},
       {server::ImageEncoding::kPng, "png"}}};
};
}  // namespace sail
