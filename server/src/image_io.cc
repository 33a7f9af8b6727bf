#include "sail/server/image_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "sail/common/check.h"

namespace sail::server {

struct VideoRecorder::Impl {
  cv::VideoWriter writer;
  int width = 0, height = 0;
  cv::Mat bgr;
};

VideoRecorder::VideoRecorder(const std::string& path, int width_px, int height_px, double fps)
    : impl_(std::make_unique<Impl>()) {
  const bool mp4 = path.size() > 4 && path.substr(path.size() - 4) == ".mp4";
  const int fourcc = mp4 ? cv::VideoWriter::fourcc('m', 'p', '4', 'v')
                         : cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
  impl_->writer.open(path, fourcc, fps, cv::Size(width_px, height_px));
  SAIL_THROW_UNLESS(impl_->writer.isOpened(), "cannot open video '" << path << "' for writing");
  impl_->width = width_px;
  impl_->height = height_px;
}

VideoRecorder::~VideoRecorder() { impl_->writer.release(); }

void VideoRecorder::Add(const CameraImage& frame) {
  SAIL_THROW_UNLESS(frame.width_px == impl_->width && frame.height_px == impl_->height,
                    "video frame is " << frame.width_px << "x" << frame.height_px << ", the video "
                                      << impl_->width << "x" << impl_->height);
  cv::Mat rgb(frame.height_px, frame.width_px, CV_8UC3, const_cast<uint8_t*>(frame.rgb.data()));
  cv::cvtColor(rgb, impl_->bgr, cv::COLOR_RGB2BGR);
  impl_->writer.write(impl_->bgr);
  ++frames_;
}

FilmStrip::FilmStrip(int tiles) : tiles_(tiles) {
  SAIL_THROW_UNLESS(tiles >= 2, "a film strip needs at least 2 tiles, got " << tiles);
}

void FilmStrip::Add(const CameraImage& frame, double time_s) {
  // The first frame fixes the size; time runs forward.
  if (added_ == 0) {
    width_px_ = frame.width_px;
    height_px_ = frame.height_px;
  }
  SAIL_THROW_UNLESS(frame.width_px == width_px_ && frame.height_px == height_px_ &&
                        frame.rgb.size() == static_cast<size_t>(width_px_) * height_px_ * 3,
                    "film strip frame is " << frame.width_px << "x" << frame.height_px << " with "
                                           << frame.rgb.size() << " RGB bytes, the strip "
                                           << width_px_ << "x" << height_px_);
  SAIL_THROW_UNLESS(std::isfinite(time_s) && (added_ == 0 || time_s >= newest_.time_s),
                    "film strip frames must come in time order, got " << time_s << " s after "
                                                                      << newest_.time_s << " s");
  newest_ = {time_s, frame.rgb};
  // Every stride-th frame is kept; when full, every other kept one goes.
  if (added_ % stride_ == 0) {
    kept_.push_back(newest_);
    if (kept_.size() > static_cast<size_t>(4 * tiles_)) {
      std::vector<Kept> half;
      for (size_t i = 0; i < kept_.size(); i += 2) half.push_back(std::move(kept_[i]));
      kept_ = std::move(half);
      stride_ *= 2;
    }
  }
  ++added_;
}

// The frames nearest to evenly spaced times from the first frame to the
// newest (which is kept_'s last unless it fell between strides).
std::vector<const FilmStrip::Kept*> FilmStrip::Picks() const {
  std::vector<const Kept*> frames;
  for (const Kept& k : kept_) frames.push_back(&k);
  if (added_ > 0 && (added_ - 1) % stride_ != 0) frames.push_back(&newest_);
  if (frames.size() <= static_cast<size_t>(tiles_)) return frames;
  const double t0 = frames.front()->time_s, t1 = frames.back()->time_s;
  std::vector<const Kept*> out;
  size_t next = 0;  // picks are distinct and in order
  for (int i = 0; i < tiles_; ++i) {
    const double want = t0 + (t1 - t0) * i / (tiles_ - 1);
    size_t best = next;
    for (size_t j = next; j + (tiles_ - 1 - i) < frames.size(); ++j)
      if (std::abs(frames[j]->time_s - want) < std::abs(frames[best]->time_s - want)) best = j;
    out.push_back(frames[best]);
    next = best + 1;
  }
  return out;
}

std::vector<double> FilmStrip::TileTimes() const {
  std::vector<double> out;
  for (const Kept* k : Picks()) out.push_back(k->time_s);
  return out;
}

void FilmStrip::Write(const std::string& path) const {
  SAIL_THROW_UNLESS(added_ > 0, "film strip '" << path << "' has no frames");
  const std::vector<const Kept*> picks = Picks();
  const int gap_px = 4, n = static_cast<int>(picks.size());
  cv::Mat strip(height_px_, n * width_px_ + (n - 1) * gap_px, CV_8UC3, cv::Scalar(255, 255, 255));
  const double font_scale = std::max(0.35, height_px_ / 480.0);
  for (int i = 0; i < n; ++i) {
    const Kept& k = *picks[i];
    cv::Mat rgb(height_px_, width_px_, CV_8UC3, const_cast<uint8_t*>(k.rgb.data()));
    cv::Mat tile = strip(cv::Rect(i * (width_px_ + gap_px), 0, width_px_, height_px_));
    cv::cvtColor(rgb, tile, cv::COLOR_RGB2BGR);
    // The tile's sim time, white on a dark outline so it reads on any scene.
    char label[32];
    std::snprintf(label, sizeof label, "%.1f s", k.time_s);
    const cv::Point at(6, static_cast<int>(6 + 22 * font_scale));
    cv::putText(tile, label, at, cv::FONT_HERSHEY_SIMPLEX, font_scale, cv::Scalar(0, 0, 0), 3,
                cv::LINE_AA);
    cv::putText(tile, label, at, cv::FONT_HERSHEY_SIMPLEX, font_scale, cv::Scalar(255, 255, 255), 1,
                cv::LINE_AA);
  }
  SAIL_THROW_UNLESS(cv::imwrite(path, strip, {cv::IMWRITE_JPEG_QUALITY, 85}),
                    "cannot write film strip '" << path << "'");
}

void EncodeImage(const CameraImage& image, ImageEncoding encoding, std::vector<uint8_t>* out) {
  if (encoding == ImageEncoding::kRgb8) {
    *out = image.rgb;
    return;
  }
  const bool jpeg = encoding == ImageEncoding::kJpeg;
  cv::Mat rgb(image.height_px, image.width_px, CV_8UC3, const_cast<uint8_t*>(image.rgb.data())),
      bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  const std::vector<int> params = jpeg ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, 90}
                                       : std::vector<int>{cv::IMWRITE_PNG_COMPRESSION, 1};
  SAIL_THROW_UNLESS(cv::imencode(jpeg ? ".jpg" : ".png", bgr, *out, params),
                    "cannot encode a camera image as " << EnumName(encoding));
}

void WriteImage(const CameraImage& image, const std::string& path) {
  cv::Mat rgb(image.height_px, image.width_px, CV_8UC3, const_cast<uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  SAIL_THROW_UNLESS(cv::imwrite(path, bgr), "cannot write image '" << path << "'");
}

void WriteDepthImage(const CameraImage& image, const std::string& path) {
  cv::Mat mm(image.height_px, image.width_px, CV_16UC1);
  for (int y = 0; y < image.height_px; ++y)
    for (int x = 0; x < image.width_px; ++x)
      mm.at<uint16_t>(y, x) = static_cast<uint16_t>(
          std::min(65535.0, 1000.0 * image.depth_m[static_cast<size_t>(y * image.width_px + x)]));
  SAIL_THROW_UNLESS(cv::imwrite(path, mm), "cannot write depth image '" << path << "'");
}

}  // namespace sail::server
