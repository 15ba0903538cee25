// full_scan against fr_ray (fr-lines.md §3: the minimal naive depth per ray is the first hit front
// to back, so the two ray images are equal bit for bit), its visit total (n0*n1*n2 in every
// mode), its ray counters, and its independence of the tiling.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <set>

#include "harness/render/render.hpp"
#include "harness/scenes/scene.hpp"
#include "harness/verify/verify.hpp"
#include "harness/verify/verify_sweep.hpp"
#include "tests/support/symmetries.hpp"

namespace drc {
namespace {

struct Cast {
  RayImage rays;
  Counters counters;
};

Cast cast_rays(const KernelInfo& kernel, const Volume& volume, const View& view,
               const RenderParams& params, const ParallelOptions& parallel,
               VisitCounts* visits = nullptr) {
  const Screen screen = make_screen(view, 4);
  const KernelInput in{volume, view, screen, params};
  Frame frame;
  prepare_frame(kernel, view, screen, frame);
  FrameBuffers buffers{&frame.rays, &frame.screen, visits};
  cast(kernel, in, parallel, buffers, frame.counters);
  return {std::move(frame.rays), frame.counters};
}

// Which of the 48 sign/axis cases a direction is in: the order of |d_i| (ties to the lower
// index, as the major axis is chosen) and the three signs.

TEST(FullScan, EqualsFrRayOverScenesAndRandomVolumes) {
  const KernelInfo& fr_ray = find_kernel("fr_ray");
  const KernelInfo& full_scan = find_kernel("full_scan");
  const Dims scene_dims{24, 31, 17};
  std::vector<std::pair<std::string, Volume>> scenes;
  for (const auto& s : scene_table()) {
    scenes.emplace_back(s.name, voxelize(make_scene(s.name, scene_dims, 3), scene_dims));
  }
  // Scene values: bonds 120, atoms 160..250; thresholds below, between and above them.
  const double scene_thresholds[] = {1, 120, 121, 161, 200.5, 221, 250, 251};
  const std::int64_t grains[] = {1, 3, 7, 16, 64};
  const Partitioner partitioners[] = {Partitioner::automatic, Partitioner::simple,
                                      Partitioner::fixed};
  const std::vector<VerifyCase> cases = verify_cases(528, 20240611);
  std::set<int> classes;
  std::size_t checked = 0;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const VerifyCase& vc = cases[i];
    const bool scene = i % 2 == 1;
    const Volume random = scene ? Volume() : random_volume(vc.dims, vc.fill, vc.seed);
    const auto& [scene_name, scene_volume] = scenes[(i / 2) % scenes.size()];
    const Volume& volume = scene ? scene_volume : random;
    const View view(volume.dims(), vc.direction);
    classes.insert(test::symmetry_class(vc.direction));
    RenderParams params;
    params.threshold = scene ? scene_thresholds[(i / 6) % 8] : vc.threshold;
    ParallelOptions parallel;
    parallel.grain = grains[i % 5];
    parallel.partitioner = partitioners[(i / 5) % 3];
    const Dims& n = volume.dims();
    const std::string where =
        fmt::format("case {} dir ({},{},{}) dims {}x{}x{} volume {} threshold {} grain {}", i,
                    vc.direction[0], vc.direction[1], vc.direction[2], n[0], n[1], n[2],
                    scene ? scene_name : fmt::format("random seed {} fill {}", vc.seed, vc.fill),
                    params.threshold, parallel.grain);
    params.early_termination = false;
    const Cast reference = cast_rays(fr_ray, volume, view, params, parallel);
    for (bool early : {false, true}) {
      params.early_termination = early;
      const Cast fs = cast_rays(full_scan, volume, view, params, parallel);
      const std::string mode = early ? "first-hit" : "visit-all";
      ASSERT_EQ(compare_ray_images(reference.rays, fs.rays, where), "") << mode;
      // Every voxel once, in every mode; the ray counters are fr_ray's.
      ASSERT_EQ(fs.counters.voxels_tested, volume.voxel_count()) << where << " " << mode;
      ASSERT_EQ(fs.counters, reference.counters) << where << " " << mode;
      ++checked;
    }
    if (i % 4 == 0) {  // the verification path: per-voxel counts and the shared FR verifier
      params.early_termination = false;
      VisitCounts visits(volume.voxel_count());
      const Cast fs = cast_rays(full_scan, volume, view, params, parallel, &visits);
      const VisitReport report = verify_fr(volume, view, params, fs.rays, visits, "full_scan");
      ASSERT_TRUE(report.ok()) << report.first_bad;
      ASSERT_TRUE(report.exactly_once) << where;
      ASSERT_EQ(report.histogram[1], volume.voxel_count()) << where;
    }
  }
  EXPECT_EQ(classes.size(), 48u) << "not every sign/axis case was covered";
  EXPECT_GE(checked, 2 * 500u);
}

TEST(FullScan, FirstHitModeStillVisitsEveryVoxelOnce) {
  const Dims dims{24, 31, 17};
  const Volume volume = voxelize(make_scene("c60", dims, 1), dims);
  const KernelInfo& full_scan = find_kernel("full_scan");
  for (const IVec3& d : {IVec3{3, -7, 2}, IVec3{-9, 4, 4}, IVec3{1, 1, -30}}) {
    const View view(dims, d);
    RenderParams params;
    params.threshold = 100;
    params.early_termination = true;
    VisitCounts visits(volume.voxel_count());
    const Cast fs = cast_rays(full_scan, volume, view, params, {}, &visits);
    const VisitReport report = visit_histogram(visits);
    EXPECT_EQ(report.histogram[1], volume.voxel_count()) << view.describe();
    EXPECT_EQ(fs.counters.voxels_tested, volume.voxel_count()) << view.describe();
    EXPECT_GT(fs.counters.rays_hit, 0u) << view.describe();
    // The shared FR verifier holds full_scan to its own contract (visit-all) in first-hit mode.
    const VisitReport fr = verify_fr(volume, view, params, fs.rays, visits, "full_scan");
    EXPECT_TRUE(fr.ok()) << fr.first_bad;
    EXPECT_TRUE(fr.image_exact) << view.describe();
  }
}

TEST(FullScan, SameImageForEveryTiling) {
  const Dims dims{24, 31, 17};
  const Volume volume = voxelize(make_scene("molecule", dims, 5), dims);
  const KernelInfo& full_scan = find_kernel("full_scan");
  // Original axis 0 major (inner run along x) and minor (inner run along y or z), mirrored.
  for (const IVec3& d : {IVec3{9, 4, -2}, IVec3{-2, 9, 4}, IVec3{4, -2, -9}, IVec3{1, 0, 0},
                         IVec3{0, -1, 0}, IVec3{5, 5, 5}}) {
    const View view(dims, d);
    RenderParams params;
    params.threshold = 150;
    ParallelOptions serial;
    serial.grain = 1 << 20;  // one tile: the whole rectangle
    const Cast whole = cast_rays(full_scan, volume, view, params, serial);
    EXPECT_EQ(compare_ray_images(reference_ray_image(volume, view, params.threshold), whole.rays,
                                 view.describe()),
              "");
    for (std::int64_t grain : {1, 2, 5, 13}) {
      for (Partitioner p : {Partitioner::automatic, Partitioner::simple, Partitioner::fixed}) {
        ParallelOptions parallel;
        parallel.grain = grain;
        parallel.partitioner = p;
        const Cast tiled = cast_rays(full_scan, volume, view, params, parallel);
        EXPECT_EQ(compare_ray_images(
                      whole.rays, tiled.rays,
                      fmt::format("{} grain {} {}", view.describe(), grain, partitioner_name(p))),
                  "");
        EXPECT_EQ(tiled.counters, whole.counters) << view.describe() << " grain " << grain;
      }
    }
  }
}

TEST(CompareRayImages, ReportsTheFirstDifferingRay) {
  const Dims dims{5, 6, 7};
  const View view(dims, {2, 1, -1});
  const Volume volume = random_volume(dims, 0.3, 11);
  const RayImage a = reference_ray_image(volume, view, 128);
  EXPECT_EQ(compare_ray_images(a, a), "");
  RayImage b = a;
  const std::size_t i = b.at(view.k1_min() + 2, view.k2_min() + 3);
  b.value[i] = -0.0f;  // bit for bit: -0 differs from the +0 of a miss
  b.value[i + 1] = std::nextafter(b.value[i + 1], 1e9f);
  const std::string msg = compare_ray_images(a, b, "here");
  EXPECT_NE(msg.find(fmt::format("here: ray ({},{})", view.k1_min() + 2, view.k2_min() + 3)),
            std::string::npos)
      << msg;
  RayImage c = a;
  c.cols += 1;
  EXPECT_NE(compare_ray_images(a, c).find("rectangles differ"), std::string::npos);
}

}  // namespace
}  // namespace drc
