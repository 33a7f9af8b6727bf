// Frames per second of the headless renderer (Mesa llvmpipe here) per world
// and resolution, with the scene's triangles at full detail and those the
// camera and shadow passes submitted (levels of detail, frustum culling). One physics tick runs
// between frames, as in an episode, so the shadow map is redrawn each frame.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdlib>

#include "sail/common/process.h"
#include "sail/server/renderer.h"

namespace {

// A built-in world with only its first camera, at width x height.
sail::worlds::WorldSpec OneCameraWorld(const char* world_name, int width_px, int height_px) {
  auto spec = sail::worlds::LoadWorldSpec(std::string(SAIL_BENCH_DATA_DIR) + "/worlds/" +
                                          world_name + ".yaml");
  spec.cameras.resize(1);
  spec.cameras[0].width_px = width_px;
  spec.cameras[0].height_px = height_px;
  return spec;
}

void BM_Render(benchmark::State& state, const char* world_name) {
  sail::TuneAllocator();
  sail::server::SimWorld world(OneCameraWorld(world_name, static_cast<int>(state.range(0)),
                                              static_cast<int>(state.range(1))));
  sail::server::Renderer renderer(world);
  sail::server::CameraImage image;
  renderer.Render(world, 0, &image);  // warm-up: buffers, shader compilation
  const auto start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    world.Step();
    renderer.Render(world, 0, &image);
  }
  // Wall-clock rate: llvmpipe rasterises on threads of its own.
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  state.counters["fps"] = static_cast<double>(state.iterations()) / wall_s;
  state.counters["triangles"] = static_cast<double>(renderer.triangles_per_frame());
  // Submitted after levels of detail and frustum culling.
  state.counters["camera_tris"] = static_cast<double>(renderer.last_stats().camera_triangles);
  state.counters["shadow_tris"] = static_cast<double>(renderer.last_stats().shadow_triangles);
}

// The cost of a 128x128 frame against the level-of-detail bound
// (state.range(0) in thousandths of a pixel; 0 = full detail), and what the
// bound costs in fidelity: the mean |RGB| difference (of 255) from a
// full-detail render of the same state, over the frames timed.
void BM_RenderLodBound(benchmark::State& state, const char* world_name) {
  sail::TuneAllocator();
  sail::server::SimWorld world(OneCameraWorld(world_name, 128, 128));
  sail::server::RendererOptions bound, full;
  bound.lod_max_error_px = 1e-3 * static_cast<double>(state.range(0));
  full.lod_max_error_px = 0.0;
  sail::server::Renderer renderer(world, bound), reference(world, full);
  sail::server::CameraImage image, detailed;
  renderer.Render(world, 0, &image);
  double wall_s = 0.0, abs_sum = 0.0;
  for (auto _ : state) {
    world.Step();
    const auto start = std::chrono::steady_clock::now();
    renderer.Render(world, 0, &image);
    wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.PauseTiming();
    reference.Render(world, 0, &detailed);
    double sum = 0.0;
    for (size_t i = 0; i < image.rgb.size(); ++i)
      sum += std::abs(static_cast<int>(image.rgb[i]) - static_cast<int>(detailed.rgb[i]));
    abs_sum += sum / static_cast<double>(image.rgb.size());
    state.ResumeTiming();
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["ms_per_frame"] = 1e3 * wall_s / n;
  state.counters["camera_tris"] = static_cast<double>(renderer.last_stats().camera_triangles);
  state.counters["mean_abs_rgb_vs_full"] = abs_sum / n;
}

// What issue 5's target measures, without DDS: two 128x128 cameras of the
// same view rendered at the same tick (the second reuses the shadow map),
// one physics tick between pairs; ms_per_frame is the mean of the two.
void BM_RenderTwoCameras(benchmark::State& state, const char* world_name) {
  sail::TuneAllocator();
  auto spec = OneCameraWorld(world_name, 128, 128);
  spec.cameras.push_back(spec.cameras[0]);
  spec.cameras[1].name += "_copy";
  sail::server::SimWorld world(spec);
  sail::server::Renderer renderer(world);
  sail::server::CameraImage a, b;
  renderer.Render(world, 0, &a);
  renderer.Render(world, 1, &b);
  double wall_s = 0.0;
  for (auto _ : state) {
    world.Step();
    const auto start = std::chrono::steady_clock::now();
    renderer.Render(world, 0, &a);
    renderer.Render(world, 1, &b);
    wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  state.counters["ms_per_frame"] = 1e3 * wall_s / (2.0 * static_cast<double>(state.iterations()));
  state.counters["camera_tris"] = static_cast<double>(renderer.last_stats().camera_triangles);
}

BENCHMARK_CAPTURE(BM_RenderTwoCameras, franka_table, "franka_table")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderTwoCameras, dual_ur5_table, "dual_ur5_table")
    ->Unit(benchmark::kMillisecond);

BENCHMARK_CAPTURE(BM_RenderLodBound, franka_table, "franka_table")
    ->Arg(0)
    ->Arg(500)
    ->Arg(1000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderLodBound, dual_ur5_table, "dual_ur5_table")
    ->Arg(0)
    ->Arg(500)
    ->Arg(1000)
    ->Unit(benchmark::kMillisecond);

BENCHMARK_CAPTURE(BM_Render, franka_table, "franka_table")
    ->Args({128, 128})
    ->Args({256, 256})
    ->Args({640, 480})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Render, dual_ur5_table, "dual_ur5_table")
    ->Args({128, 128})
    ->Args({256, 256})
    ->Args({640, 480})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
// A soft world: its breasts' surfaces rewritten from their nodes every frame.
BENCHMARK_CAPTURE(BM_Render, pack_chicken, "pack_chicken")
    ->Args({128, 128})
    ->Args({320, 240})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
