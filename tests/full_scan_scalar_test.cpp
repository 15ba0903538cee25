// full_scan_scalar (kernels/full_scan_scalar.cpp), the paper's scalar "volume" baseline, against
// fr_ray: the same ray image bit for bit and the same ray counters over all 48 sign/axis cases,
// scenes and random volumes, thin volumes and every dtype; every voxel tested exactly once in
// both modes (the shared FR verifier); 1 and 2 threads alike (one whole-frame call).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <set>

#include "harness/render/render.hpp"
#include "harness/scenes/scene.hpp"
#include "harness/verify/verify.hpp"
#include "harness/verify/verify_sweep.hpp"

namespace drc {
namespace {

struct Cast {
  RayImage rays;
  Counters counters;
};

Cast cast_rays(const KernelInfo& kernel, const Volume& volume, const View& view,
               const RenderParams& params, VisitCounts* visits = nullptr) {
  const Screen screen = make_screen(view, 4);
  const KernelInput in{volume, view, screen, params};
  Frame frame;
  prepare_frame(kernel, view, screen, frame);
  FrameBuffers buffers{&frame.rays, &frame.screen, visits};
  cast(kernel, in, ParallelOptions{}, buffers, frame.counters);
  return {std::move(frame.rays), frame.counters};
}

int symmetry_class(const IVec3& d) {
  std::array<int, 3> order = {0, 1, 2};
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return std::llabs(d[a]) > std::llabs(d[b]); });
  const int major = order[0], minor = order[1];
  const int signs = (d[0] < 0 ? 1 : 0) | (d[1] < 0 ? 2 : 0) | (d[2] < 0 ? 4 : 0);
  return (major * 3 + minor) * 8 + signs;
}

TEST(FullScanScalar, EqualsFrRayBitForBit) {
  const KernelInfo& fr_ray = find_kernel("fr_ray");
  const KernelInfo& scalar = find_kernel("full_scan_scalar");
  const Dims scene_dims{24, 31, 17};
  std::vector<std::pair<std::string, Volume>> scenes;
  for (const auto& s : scene_table())
    scenes.emplace_back(s.name, voxelize(make_scene(s.name, scene_dims, 3), scene_dims));
  const double scene_thresholds[] = {1, 120, 161, 221, 251};
  const std::vector<VerifyCase> cases = verify_cases(300, 20261217);
  std::set<int> classes;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const VerifyCase& vc = cases[i];
    const bool scene = i % 2 == 1;
    const Volume random = scene ? Volume() : random_volume(vc.dims, vc.fill, vc.seed);
    const auto& [scene_name, scene_volume] = scenes[(i / 2) % scenes.size()];
    const Volume& volume = scene ? scene_volume : random;
    const View view(volume.dims(), vc.direction);
    classes.insert(symmetry_class(vc.direction));
    RenderParams params;
    params.threshold = scene ? scene_thresholds[(i / 2) % 5] : vc.threshold;
    const Dims& n = volume.dims();
    const std::string where =
        fmt::format("case {} dir ({},{},{}) dims {}x{}x{} volume {} threshold {}", i,
                    vc.direction[0], vc.direction[1], vc.direction[2], n[0], n[1], n[2],
                    scene ? scene_name : fmt::format("random seed {} fill {}", vc.seed, vc.fill),
                    params.threshold);
    params.early_termination = false;
    const Cast reference = cast_rays(fr_ray, volume, view, params);
    for (bool early : {false, true}) {
      params.early_termination = early;
      const Cast s = cast_rays(scalar, volume, view, params);
      ASSERT_EQ(compare_ray_images(reference.rays, s.rays, where), "");
      ASSERT_EQ(s.counters.voxels_tested, volume.voxel_count()) << where;
      ASSERT_EQ(s.counters, reference.counters) << where;
    }
    if (i % 5 == 0) {
      params.early_termination = i % 10 == 0;
      VisitCounts visits(volume.voxel_count());
      const Cast s = cast_rays(scalar, volume, view, params, &visits);
      const VisitReport report =
          verify_fr(volume, view, params, s.rays, visits, "full_scan_scalar");
      ASSERT_TRUE(report.ok()) << report.first_bad;
      ASSERT_EQ(report.histogram[1], volume.voxel_count()) << where;
    }
  }
  EXPECT_EQ(classes.size(), 48u) << "not every sign/axis case was covered";
}

TEST(FullScanScalar, ThinVolumesDtypesAndThreads) {
  const KernelInfo& fr_ray = find_kernel("fr_ray");
  const KernelInfo& scalar = find_kernel("full_scan_scalar");
  for (const Dims& dims : std::vector<Dims>{{1, 1, 1}, {1, 13, 1}, {37, 1, 2}, {5, 6, 7}}) {
    for (const DType t : {DType::u8, DType::u16, DType::f32}) {
      Volume volume(dims, t);
      for (std::size_t i = 0; i < volume.voxel_count(); ++i)
        volume.set(i, (i * 7919) % 5 == 0 ? 3.0 : 0.0);
      for (const IVec3& d : {IVec3{1, 0, 0}, IVec3{-1, -1, -1}, IVec3{2, -7, 3}, IVec3{0, 0, -1}}) {
        const View view(dims, d);
        RenderParams params;
        params.threshold = 2;
        params.early_termination = false;
        const Cast a = cast_rays(fr_ray, volume, view, params);
        Cast b;
        {
          const ThreadLimit two(2);
          b = cast_rays(scalar, volume, view, params);
        }
        ASSERT_EQ(compare_ray_images(a.rays, b.rays, view.describe()), "");
        ASSERT_EQ(a.counters, b.counters) << view.describe();
      }
    }
  }
  EXPECT_TRUE(scalar.whole_frame);
  EXPECT_FALSE(scalar.honours_early_termination);
}

}  // namespace
}  // namespace drc
