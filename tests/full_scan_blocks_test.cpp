// full_scan's empty-block path (kernels/full_scan.cpp: runs read in blocks of 64 voxels, an
// empty block skipped by one vectorized test) against fr_ray, bit for bit, for every voxel type
// and thresholds at the edges of each type's range, runs that are not multiples of the block
// (including runs of 1), mirrored axes and both scan orders (original axis 0 major or not), and
// every tiling. tests/full_scan_test.cpp covers the scenes and the visit counts.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "harness/core/screen.hpp"
#include "harness/render/render.hpp"
#include "harness/verify/verify.hpp"

namespace drc {
namespace {

struct Cast {
  RayImage rays;
  Counters counters;
};

Cast cast_rays(const std::string& name, const Volume& volume, const View& view,
               const RenderParams& params, std::int64_t grain) {
  const KernelInfo& kernel = find_kernel(name);
  const Screen screen = make_screen(view, 4);
  const KernelInput in{volume, view, screen, params};
  Frame frame;
  prepare_frame(kernel, view, screen, frame);
  FrameBuffers buffers{&frame.rays, &frame.screen, nullptr};
  ParallelOptions parallel;
  parallel.grain = grain;
  cast(kernel, in, parallel, buffers, frame.counters);
  return {std::move(frame.rays), frame.counters};
}

// Sparse random objects, with a few long runs so some blocks are full and some have one voxel.
Volume random_volume(const Dims& dims, DType type, std::uint64_t seed) {
  Volume v(dims, type);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double top = type == DType::u8 ? 255 : type == DType::u16 ? 65535 : 1000.0;
  for (std::size_t i = 0; i < v.voxel_count(); ++i) {
    const double r = u(rng);
    if (r < 0.03)
      v.set(i, top);
    else if (r < 0.06)
      v.set(i, std::floor(u(rng) * top));
    else if (r < 0.07 && type == DType::f32)
      v.set(i, -5.5);
  }
  if (type == DType::f32)
    v.data<float>()[v.voxel_count() / 2] = std::numeric_limits<float>::quiet_NaN();
  for (std::int64_t x = 0; x < dims[0]; ++x) v.set(v.index(x, dims[1] / 2, dims[2] / 2), top);
  return v;
}

TEST(FullScanBlocks, EqualsFrRayForEveryTypeThresholdAndOrder) {
  const std::vector<Dims> all_dims = {{130, 9, 7}, {7, 130, 9}, {9, 7, 130},
                                      {1, 65, 3},  {64, 64, 2}, {5, 3, 200}};
  // Major axis 0 (x-inner runs along the FR walk) and not (runs along a minor axis), both signs.
  const std::vector<IVec3> dirs = {{9, 4, 2},   {-9, 4, -2}, {2, 9, 4},  {-2, -9, 4}, {3, 2, 9},
                                   {-3, 2, -9}, {1, 0, 0},   {0, -1, 0}, {5, 5, 5},   {-7, 7, 1}};
  int checked = 0;
  for (const DType type : {DType::u8, DType::u16, DType::f32}) {
    const double top = type == DType::u8 ? 255 : type == DType::u16 ? 65535 : 1000.0;
    const std::vector<double> thresholds = {-1e30, -5.5, 0, 0.5, 1, top, top + 1, 1e30};
    for (std::size_t di = 0; di < all_dims.size(); ++di) {
      const Volume volume = random_volume(all_dims[di], type, 17 + di);
      for (const IVec3& d : dirs) {
        const View view(volume.dims(), d);
        for (const double t : thresholds) {
          RenderParams params;
          params.threshold = t;
          const Cast ref = cast_rays("fr_ray", volume, view, params, 16);
          for (const std::int64_t grain :
               {std::int64_t{3}, std::int64_t{16}, std::int64_t{1} << 20}) {
            const Cast fs = cast_rays("full_scan", volume, view, params, grain);
            const std::string where = fmt::format("{} {} threshold {} grain {}", dtype_name(type),
                                                  view.describe(), t, grain);
            ASSERT_EQ(compare_ray_images(ref.rays, fs.rays, where), "");
            ASSERT_EQ(fs.counters.rays_rectangle, ref.counters.rays_rectangle) << where;
            ASSERT_EQ(fs.counters.rays_crossing, ref.counters.rays_crossing) << where;
            ASSERT_EQ(fs.counters.rays_hit, ref.counters.rays_hit) << where;
            ASSERT_EQ(fs.counters.voxels_tested, volume.voxel_count()) << where;
            ++checked;
          }
        }
      }
    }
  }
  EXPECT_EQ(checked, 3 * 6 * 10 * 8 * 3);
}

}  // namespace
}  // namespace drc
