// Parallel invariance (style.md: serial and parallel runs go through the same body), for every
// kernel of the registry: the ray image, the counters and the per-voxel visit counts are identical
// for 1 and 2 threads, the auto, simple and static partitioners and grains 1, 3, 16, 1000, in both
// modes, on the c60 scene at 48^3 and on a random non-cubic volume; and equal to one serial call of
// the kernel on the whole k1/k2 rectangle made in the test thread without TBB, which itself equals
// the full-scan reference.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "harness/core/frame.hpp"
#include "harness/core/screen.hpp"
#include "harness/render/render.hpp"
#include "harness/scenes/scene.hpp"
#include "harness/verify/verify.hpp"
#include "harness/verify/verify_sweep.hpp"

namespace drc {
namespace {

struct Result {
  RayImage rays;
  Counters counters;
  std::vector<std::uint16_t> visits;  // empty for the timed path
  ScreenImage screen;
};

std::vector<std::uint16_t> copy_visits(const VisitCounts& v) {
  std::vector<std::uint16_t> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out[i] = v[i];
  return out;
}

// One call of the kernel body on its whole index space (the k1/k2 rectangle, or the screen's
// pixels), in this thread.
Result serial_reference(const KernelInfo& kernel, const KernelInput& in, bool with_visits) {
  Frame frame;
  prepare_frame(kernel, in.view, in.screen, frame);
  VisitCounts visits(in.volume.voxel_count());
  FrameBuffers buffers{&frame.rays, &frame.screen, with_visits ? &visits : nullptr};
  const Tile all = kernel.space == IndexSpace::rays ? Tile{in.view.k1_min(), in.view.k1_max() + 1,
                                                           in.view.k2_min(), in.view.k2_max() + 1}
                                                    : Tile{0, in.screen.height, 0, in.screen.width};
  kernel.run(in, all, buffers, frame.counters);
  return {frame.rays, frame.counters,
          with_visits ? copy_visits(visits) : std::vector<std::uint16_t>{}, frame.screen};
}

Result parallel_run(const KernelInfo& kernel, const KernelInput& in, const ParallelOptions& p,
                    bool with_visits) {
  VisitCounts visits(in.volume.voxel_count());
  Frame frame = render_frame(kernel, in, p, with_visits ? &visits : nullptr);
  return {frame.rays, frame.counters,
          with_visits ? copy_visits(visits) : std::vector<std::uint16_t>{}, frame.screen};
}

std::string counters_str(const Counters& c) {
  return fmt::format("rectangle {} crossing {} hit {} visits {}", c.rays_rectangle, c.rays_crossing,
                     c.rays_hit, c.voxels_tested);
}

void check_invariance(const KernelInfo& kernel, const Volume& volume, const IVec3& d,
                      double threshold, const std::string& scene) {
  const std::string name = kernel.name + " on " + scene;
  const View view(volume.dims(), d);
  const Screen screen = make_screen(view, 32);
  const Dims& n = volume.dims();
  const RayImage full_scan = reference_ray_image(volume, view, threshold);
  for (bool early : {true, false}) {
    RenderParams params;
    params.threshold = threshold;
    params.early_termination = early;
    const std::shared_ptr<const void> prepared = prepare_kernel(kernel, volume, view, params);
    const KernelInput in{volume, view, screen, params, prepared.get()};
    const bool fr = kernel.space == IndexSpace::rays && kernel.exactly_once;
    const std::string ctx = fmt::format("{} dir ({},{},{}) dims {}x{}x{} {}", name, d[0], d[1],
                                        d[2], n[0], n[1], n[2], early ? "first-hit" : "visit-all");
    for (bool with_visits : {false, true}) {
      const Result ref = serial_reference(kernel, in, with_visits);
      if (fr) {
        ASSERT_TRUE(ref.rays == full_scan) << ctx << ": serial kernel call vs full-scan reference";
      }
      ASSERT_GT(ref.counters.rays_hit, 0u) << ctx << ": the scene should be hit";
      if (!early && kernel.exactly_once) {
        ASSERT_EQ(ref.counters.voxels_decided(), volume.voxel_count()) << ctx;
      }
      ScreenImage first_screen;
      bool have_screen = false;
      for (int threads : {1, 2}) {
        const ThreadLimit limit(threads);
        if (threads == 1) {
          ASSERT_EQ(active_threads(), 1);
        }
        for (Partitioner part : {Partitioner::automatic, Partitioner::simple, Partitioner::fixed}) {
          for (std::int64_t grain : {1, 3, 16, 1000}) {
            const ParallelOptions p{grain, part};
            const std::string cfg = fmt::format("{} threads {} partitioner {} grain {}{}", ctx,
                                                threads, partitioner_name(part), grain,
                                                with_visits ? " (verification path)" : "");
            const Result r = parallel_run(kernel, in, p, with_visits);
            EXPECT_TRUE(r.rays == ref.rays) << cfg << ": ray image differs from the serial call";
            EXPECT_TRUE(r.counters == ref.counters)
                << cfg << ": counters " << counters_str(r.counters) << " vs serial "
                << counters_str(ref.counters);
            EXPECT_TRUE(r.visits == ref.visits) << cfg << ": per-voxel visit counts differ";
            if (kernel.space == IndexSpace::pixels) {
              EXPECT_TRUE(r.screen.depth == ref.screen.depth && r.screen.hit == ref.screen.hit)
                  << cfg << ": screen depth or hit mask differs from the serial call";
            }
            if (!have_screen) {
              first_screen = r.screen;
              have_screen = true;
            } else {
              EXPECT_TRUE(r.screen.shade == first_screen.shade &&
                          r.screen.depth == first_screen.depth && r.screen.hit == first_screen.hit)
                  << cfg << ": screen image differs";
            }
          }
        }
      }
    }
  }
}

// Every kernel of the registry (a kernel added later is covered without touching this file).
TEST(ParallelInvariance, C60Scene48) {
  const Dims n{48, 48, 48};
  const Volume volume = voxelize(make_scene("c60", n, 1), n);
  for (const KernelInfo& kernel : kernel_table()) {
    check_invariance(kernel, volume, {7, -3, 5}, 1.0, "scene c60 seed 1");
    check_invariance(kernel, volume, quantize_direction(direction_from_angles(30, 20), 1024), 1.0,
                     "scene c60 seed 1 azimuth 30 elevation 20");
  }
}

TEST(ParallelInvariance, RandomVolume) {
  const Dims n{37, 23, 29};
  const Volume volume = random_volume(n, 0.02, 12345);
  for (const KernelInfo& kernel : kernel_table())
    check_invariance(kernel, volume, {-5, 11, 2}, 128.0, "random volume fill 0.02 seed 12345");
}

}  // namespace
}  // namespace drc

namespace drc {
namespace {

// A steady frame's ray image (same view, same size) is cleared in parallel chunks: every ray of
// it, up to the last, is a miss again after reset, on 1 and 2 threads, and a size change still
// gives a fully cleared image.
TEST(ParallelInvariance, SteadyRayImageResetClearsEveryRay) {
  const View big(Dims{256, 256, 256}, IVec3{3, 5, 7}), small(Dims{40, 30, 20}, IVec3{3, 5, 7});
  ASSERT_GT(big.ray_count(), 4 * 32768);  // several chunks, the last one partial
  for (int threads : {1, 2}) {
    const ThreadLimit limit(threads);
    RayImage img;
    for (const View* v : {&big, &big, &small, &big}) {
      img.reset(*v);
      const auto n = static_cast<std::size_t>(v->ray_count());
      ASSERT_EQ(img.depth.size(), n);
      std::size_t dirty = 0;
      for (std::size_t i = 0; i < n; ++i) {
        dirty += img.depth[i] != -1 || img.hit_x[i] != -1 || img.value[i] != 0.0f ? 1 : 0;
      }
      EXPECT_EQ(dirty, 0u) << threads << " threads, " << v->describe();
      std::fill(img.depth.begin(), img.depth.end(), 7);  // the next frame's hits
      std::fill(img.hit_x.begin(), img.hit_x.end(), 3);
      std::fill(img.value.begin(), img.value.end(), 9.0f);
    }
  }
}

}  // namespace
}  // namespace drc
