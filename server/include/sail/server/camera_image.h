// An image a camera produced: RGB, depth and segmentation, as the renderer
// reads them back and as image and video writers take them.
#pragma once

#include <cstdint>
#include <vector>

namespace sail::server {

// Segmentation ids: 0 background/floor, 1..S scenery, 100 + object index,
// 500 + worlds::kMaxArticulationLinks * articulation index + link index
// (from 1, in URDF name order), kFirstMarkSegment + strip of marks,
// kFirstClothSegment + cloth index, 1000 * (robot index + 1) + link index.
constexpr uint16_t kFirstMarkSegment = 981;   // worlds hold at most worlds::kMaxMarks
constexpr uint16_t kFirstClothSegment = 990;  // worlds hold at most worlds::kMaxCloths
struct CameraImage {
  int width_px = 0, height_px = 0;
  double stamp_s = 0.0;
  std::vector<uint8_t> rgb;            // row-major, top row first, 3 bytes per pixel
  std::vector<float> depth_m;          // metres along the optical axis; far_m where nothing was hit
  std::vector<uint16_t> segmentation;  // empty when not requested
};

}  // namespace sail::server
