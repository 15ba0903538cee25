// Effects on demand: the projections mip, xray and composite over the FR rays, the
// refusal of requests a kernel cannot serve, and the stages built only when asked.
//
// - xray: the FR rays tile the volume, so the sum over the ray image equals the sum over the
//   volume exactly, in int64 (fr_ray, fr_slice and full_scan, every sign/axis class). A per-pixel
//   DDA X-ray would sum each voxel as many times as it visits it: that mass is checked against a
//   replay of its rays. Exact past float precision: one 1000-voxel uint16 ray sums to 65532003.
// - mip: the ray image of each FR ray-order kernel (fr_ray, fr_slice) equals full_scan's bit for
//   bit (maximum and first occurrence). The FrProjections tests are parameterised over them.
// - composite: early termination at opacity threshold T changes a ray's colour by at most its
//   remaining transmittance 1 - A_stop <= 1 - T per channel (colours in [0, 1]).
// - stages: the recorded stage times (StageTimes' ran flags) show that a stage not requested
//   never runs.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>

#include "harness/core/ray_trace.hpp"
#include "harness/render/render.hpp"
#include "harness/scenes/scene.hpp"
#include "harness/verify/projection_verify.hpp"
#include "harness/verify/verify_sweep.hpp"
#include "tests/support/symmetries.hpp"

namespace drc {
namespace {

// The kernel's timed path: prepared (fr_slice's slice layout) when the kernel has a preparation.
RayImage cast_rays(const KernelInfo& kernel, const Volume& volume, const View& view,
                   const RenderParams& params, Counters* counters = nullptr,
                   VisitCounts* visits = nullptr) {
  const Screen screen = make_screen(view, 4);
  const std::shared_ptr<const void> prepared = prepare_kernel(kernel, volume, view, params);
  const KernelInput in{volume, view, screen, params, prepared.get()};
  Frame frame;
  prepare_frame(kernel, in, frame);
  FrameBuffers buffers{&frame.rays, &frame.screen, visits};
  ParallelOptions parallel;
  parallel.grain = 5;
  cast(kernel, in, parallel, buffers, frame.counters);
  if (counters != nullptr) *counters = frame.counters;
  return std::move(frame.rays);
}

std::int64_t volume_sum(const Volume& v) {
  const auto* data = v.data<std::uint8_t>();
  std::int64_t total = 0;
  for (std::uint64_t i = 0; i < v.voxel_count(); ++i) total += data[i];
  return total;
}

// Keeps the sweep small enough for ASan: dims capped at 40 per axis.
Dims capped(const Dims& d) {
  return {std::min<std::int64_t>(d[0], 40), std::min<std::int64_t>(d[1], 40),
          std::min<std::int64_t>(d[2], 40)};
}

TEST(Effects, XrayConservesMassExactlyOnFrKernels) {
  const std::vector<VerifyCase> cases = verify_cases(240, 7007);
  std::set<int> classes;
  for (const char* name : {"fr_ray", "fr_slice", "full_scan"}) {
    const KernelInfo& kernel = find_kernel(name);
    for (const VerifyCase& vc : cases) {
      const Volume volume = random_volume(capped(vc.dims), 0.3, vc.seed);
      const View view(volume.dims(), vc.direction);
      classes.insert(test::symmetry_class(vc.direction));
      RenderParams params;
      params.projection = Projection::xray;
      Counters counters;
      const RayImage rays = cast_rays(kernel, volume, view, params, &counters);
      ASSERT_FALSE(rays.sum.empty()) << "integer voxels, no attenuation: exact int64 sums";
      const std::int64_t image_sum =
          std::accumulate(rays.sum.begin(), rays.sum.end(), std::int64_t{0});
      ASSERT_EQ(image_sum, volume_sum(volume))
          << name << " dir (" << vc.direction[0] << "," << vc.direction[1] << "," << vc.direction[2]
          << ") dims " << volume.dims()[0] << "x" << volume.dims()[1] << "x" << volume.dims()[2]
          << " seed " << vc.seed;
      ASSERT_EQ(counters.voxels_tested, volume.voxel_count()) << name;
    }
  }
  EXPECT_EQ(classes.size(), 48u);
  EXPECT_GE(cases.size(), 200u);
}

// Exact integer xray where a float sum would fail: one ray of 1000 uint16 voxels near 65535. Its
// sum, 65532003, is far past 2^24; a float accumulator gives 65532424, identically for fr_ray,
// full_scan and fr_slice, so comparing the kernels with each other cannot see it: the exact value
// and the verifier's mass check can.
TEST(Effects, XraySumIsExactPastFloatPrecision) {
  Volume volume({1, 1, 1000}, DType::u16);
  auto* data = volume.data<std::uint16_t>();
  std::int64_t mass = 0;
  for (int i = 0; i < 1000; ++i) {
    data[i] = static_cast<std::uint16_t>(65535 - i % 7);
    mass += data[i];
  }
  ASSERT_EQ(mass, 65532003);
  ASSERT_NE(static_cast<std::int64_t>(static_cast<float>(mass)), mass) << "float could hold it";
  for (const IVec3& d : {IVec3{0, 0, 1}, IVec3{0, 0, -1}, IVec3{0, 1, 1000}}) {
    const View view(volume.dims(), d);
    for (const char* name : {"fr_ray", "full_scan", "fr_slice"}) {
      const KernelInfo& kernel = find_kernel(name);
      RenderParams params;
      params.projection = Projection::xray;
      VisitCounts visits(volume.voxel_count());
      const RayImage timed = cast_rays(kernel, volume, view, params);
      const RayImage rays = cast_rays(kernel, volume, view, params, nullptr, &visits);
      for (const RayImage* image : {&timed, &rays}) {
        const char* path = image == &timed ? "timed path" : "verification path";
        ASSERT_FALSE(image->sum.empty()) << name;
        EXPECT_EQ(std::accumulate(image->sum.begin(), image->sum.end(), std::int64_t{0}), mass)
            << name << " " << path << " " << view.describe();
        if (d[1] == 0) {
          ASSERT_EQ(image->sum.size(), 1u) << "one ray carries the whole column";
          EXPECT_EQ(image->sum[0], 65532003) << name << " " << path << " " << view.describe();
        }
      }
      // The verifier's mass check sees it too.
      const Screen screen = make_screen(view, 4);
      const KernelInput in{volume, view, screen, params};
      VisitReport report;
      EXPECT_EQ(verify_projection(kernel, in, {}, rays, visits, report), "") << name;
    }
  }
}

TEST(Effects, DdaXrayMassDiscrepancy) {
  // A DDA X-ray sums each voxel once per visit: its mass is sum(visits(p) * v(p)). Per-pixel rays
  // repeat voxels (and may leave holes), so that mass is not the volume's; it is what replaying
  // every pixel's ray through the kernel's trace and summing the voxels it walked gives, and its
  // visits are the kernel's visit counter.
  const KernelInfo& dda = find_kernel("dda");
  const Volume volume = random_volume({32, 29, 27}, 0.3, 11);
  const IVec3 dirs[] = {{1024, 377, 151}, {-700, 1024, 512}, {300, -211, -1024}};
  for (const IVec3& d : dirs) {
    const View view(volume.dims(), d);
    const Screen screen = make_screen(view);
    RenderParams params;
    params.early_termination = false;
    const KernelInput in{volume, view, screen, params};
    VisitCounts visits(volume.voxel_count());
    const Frame frame = render_frame(dda, in, {}, &visits, default_effects(Projection::first_hit));
    const auto* data = volume.data<std::uint8_t>();
    std::int64_t dda_mass = 0, holes = 0, repeats = 0;
    std::uint64_t visit_sum = 0;
    for (std::size_t i = 0; i < visits.size(); ++i) {
      dda_mass += static_cast<std::int64_t>(visits[i]) * data[i];
      visit_sum += visits[i];
      holes += visits[i] == 0 ? 1 : 0;
      repeats += visits[i] >= 2 ? 1 : 0;
    }
    std::int64_t traced_mass = 0;
    for (int y = 0; y < screen.height; ++y) {
      for (int x = 0; x < screen.width; ++x) {
        RayTrace tr;
        dda.trace(in, screen.pixel_center(x, y), view.unit_direction(), tr);
        for (const IVec3& p : tr.voxels) traced_mass += data[volume.index(p)];
      }
    }
    const std::int64_t mass = volume_sum(volume);
    const std::string where = view.describe();
    EXPECT_EQ(visit_sum, frame.counters.voxels_tested) << where;
    EXPECT_EQ(traced_mass, dda_mass) << where;
    // The screen has one pixel per voxel across the volume's diagonal, so its rays are denser
    // than the voxels along the faces they cross: they repeat voxels and over-count the mass.
    EXPECT_GT(repeats, 0) << where;
    EXPECT_GT(dda_mass, mass) << where << ": holes " << holes << ", repeats " << repeats;
    EXPECT_LT(dda_mass, 4 * mass) << where << where;
  }
}

// The FR kernels that walk rays front to back in ray order (fr_ray) or slice order (fr_slice).
class FrProjections : public ::testing::TestWithParam<const char*> {
 protected:
  const KernelInfo& kernel() const { return find_kernel(GetParam()); }
};
INSTANTIATE_TEST_SUITE_P(FrKernels, FrProjections, ::testing::Values("fr_ray", "fr_slice"),
                         [](const auto& info) { return std::string(info.param); });

TEST_P(FrProjections, MipEqualsFullScanBitForBit) {
  const std::vector<VerifyCase> cases = verify_cases(120, 4242);
  for (const VerifyCase& vc : cases) {
    const Volume volume = random_volume(capped(vc.dims), 0.2, vc.seed);
    const View view(volume.dims(), vc.direction);
    RenderParams params;
    params.projection = Projection::mip;
    Counters c_ray, c_scan;
    const RayImage a = cast_rays(kernel(), volume, view, params, &c_ray);
    const RayImage b = cast_rays(find_kernel("full_scan"), volume, view, params, &c_scan);
    ASSERT_TRUE(a == b) << "dir (" << vc.direction[0] << "," << vc.direction[1] << ","
                        << vc.direction[2] << ") seed " << vc.seed;
    ASSERT_EQ(c_ray.rays_hit, c_scan.rays_hit);
    ASSERT_EQ(c_ray.voxels_tested, volume.voxel_count()) << "mip tests every voxel once";
    // The maximum of each ray against a brute-force scan of the ray's voxels.
    for (std::int64_t k1 = view.k1_min(); k1 <= view.k1_max(); ++k1) {
      for (std::int64_t k2 = view.k2_min(); k2 <= view.k2_max(); ++k2) {
        const RaySpan span = view.ray_span(k1, k2);
        const std::size_t i = a.at(k1, k2);
        if (span.empty()) {
          ASSERT_EQ(a.depth[i], -1);
          continue;
        }
        float best = -1;
        std::int64_t best_x = -1;
        for (std::int64_t x = span.entry; x <= span.exit; ++x) {
          const float v =
              static_cast<float>(volume.value(view.denormalize(view.voxel_at(k1, k2, x))));
          if (v > best) {
            best = v;
            best_x = x;
          }
        }
        ASSERT_EQ(a.value[i], best);
        ASSERT_EQ(a.hit_x[i], best_x);
        ASSERT_EQ(a.depth[i], view.naive_depth(view.voxel_at(k1, k2, best_x)));
      }
    }
  }
}

TEST_P(FrProjections, AttenuatedXrayMatchesItsDefinition) {
  const Volume volume = random_volume({23, 30, 19}, 0.3, 5);
  const IVec3 dirs[] = {{1024, 300, -77}, {-5, 1024, 1024}, {0, 0, -1}};
  for (const IVec3& d : dirs) {
    const View view(volume.dims(), d);
    RenderParams params;
    params.projection = Projection::xray;
    params.attenuation = 0.05;
    const RayImage rays = cast_rays(kernel(), volume, view, params);
    ASSERT_TRUE(rays.sum.empty());
    const RayImage scan = cast_rays(find_kernel("full_scan"), volume, view, params);
    // Per voxel: v * exp(-mu t), t = (w x + a1 y + a2 z) / |d| in the normalized frame.
    const double len = std::sqrt(
        static_cast<double>(view.w() * view.w() + view.a1() * view.a1() + view.a2() * view.a2()));
    double expected = 0;
    const Dims& n = volume.dims();
    for (std::int64_t z = 0; z < n[2]; ++z) {
      for (std::int64_t y = 0; y < n[1]; ++y) {
        for (std::int64_t x = 0; x < n[0]; ++x) {
          const IVec3 q = view.normalize({x, y, z});
          const double t =
              static_cast<double>(view.w() * q[0] + view.a1() * q[1] + view.a2() * q[2]) / len;
          expected += volume.value({x, y, z}) * std::exp(-0.05 * t);
        }
      }
    }
    const double got = std::accumulate(rays.accum.begin(), rays.accum.end(), 0.0);
    EXPECT_NEAR(got, expected, 1e-9 * expected);
    for (std::size_t i = 0; i < rays.accum.size(); ++i) {
      ASSERT_NEAR(rays.accum[i], scan.accum[i], 1e-9 * (1 + std::abs(rays.accum[i])));
    }
  }
}

TEST_P(FrProjections, CompositeEarlyTerminationIsWithinTheThresholdBound) {
  const Volume volume = random_volume({40, 36, 33}, 0.3, 99);
  RenderParams params;
  params.projection = Projection::composite;
  params.transfer = default_transfer_function(255);
  for (const IVec3& d : {IVec3{1024, 411, 97}, IVec3{-300, -1024, 555}, IVec3{1, 1, 1}}) {
    const View view(volume.dims(), d);
    for (double threshold : {0.5, 0.9, 0.99}) {
      RenderParams early = params, full = params;
      early.opacity_threshold = threshold;
      full.opacity_threshold = 2.0;  // never reached: every voxel composited
      Counters ce, cf;
      const RayImage a = cast_rays(kernel(), volume, view, early, &ce);
      const RayImage b = cast_rays(kernel(), volume, view, full, &cf);
      const RayImage s = cast_rays(find_kernel("full_scan"), volume, view, early);
      EXPECT_LT(ce.voxels_tested, cf.voxels_tested) << "early termination must save visits";
      std::size_t stopped = 0;
      for (std::size_t i = 0; i < a.rgba.size() / 4; ++i) {
        const double remaining = 1.0 - a.rgba[4 * i + 3];
        if (a.rgba[4 * i + 3] >= threshold) ++stopped;
        for (int ch = 0; ch < 4; ++ch) {
          const double diff = b.rgba[4 * i + ch] - a.rgba[4 * i + ch];
          ASSERT_GE(diff, -1e-12) << "compositing only adds";
          ASSERT_LE(diff, remaining + 1e-12) << "ray slot " << i << " channel " << ch;
          if (a.rgba[4 * i + 3] >= threshold) {
            ASSERT_LE(diff, 1.0 - threshold + 1e-12);
          }
          ASSERT_NEAR(s.rgba[4 * i + ch], a.rgba[4 * i + ch], 1e-12)
              << "full_scan composites alike";
        }
      }
      EXPECT_GT(stopped, 0u) << "threshold " << threshold << " never reached: test is vacuous";
    }
  }
}

// Early termination at exactly the opacity threshold: with alpha 1/2 per voxel the opacity is
// 0.5, 0.75, 0.875 ... exactly in binary, so at threshold 0.75 a ray stops after its second voxel;
// full_scan, which cannot stop, must ignore the voxels offered after that (A >= T, not A > T).
TEST(Effects, CompositeStopsAtExactlyTheThreshold) {
  Volume volume({1, 1, 8}, DType::u8);
  for (std::size_t i = 0; i < 8; ++i) volume.set(i, 200);
  const View view(volume.dims(), {0, 0, 1});
  RenderParams params;
  params.projection = Projection::composite;
  params.transfer = parse_transfer_function("0:1:1:1:0.5;255:1:1:1:0.5");
  params.opacity_threshold = 0.75;
  for (const char* name : {"fr_ray", "full_scan", "fr_slice"}) {
    const RayImage rays = cast_rays(find_kernel(name), volume, view, params);
    ASSERT_EQ(rays.rgba.size(), 4u) << name;
    EXPECT_EQ(rays.rgba[3], 0.75) << name;
    EXPECT_EQ(rays.rgba[0], 0.75) << name;
  }
}

TEST(Effects, KernelsRefuseProjectionsTheyCannotServe) {
  const Volume volume = random_volume({8, 8, 8}, 0.3, 1);
  const View view(volume.dims(), {3, 2, 1});
  const Screen screen = make_screen(view);
  RenderParams params;
  params.projection = Projection::mip;
  const KernelInput in{volume, view, screen, params};
  for (const char* name : {"dda", "raymarch", "fr_slice"}) {
    const KernelInfo& k = find_kernel(name);
    if (k.projections & projection_bit(Projection::mip)) continue;
    try {
      render_frame(k, in, {});
      FAIL() << name << " accepted mip";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("mip"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(check_effects(default_effects(Projection::first_hit), Projection::xray),
               std::invalid_argument);
  EXPECT_NO_THROW(check_effects(default_effects(Projection::xray), Projection::xray));
  RenderParams bad = params;
  bad.projection = Projection::composite;  // empty transfer function
  EXPECT_THROW(check_kernel_projection(find_kernel("fr_ray"), bad), std::invalid_argument);
}

TEST(Effects, StagesNotRequestedNeverRun) {
  const Dims dims{24, 20, 18};
  const Volume volume = voxelize(make_scene(scene_table().front().name, dims, 3), dims);
  const View view(volume.dims(), {1024, 300, 200});
  const Screen screen = make_screen(view, 32);
  for (const char* name : {"fr_ray", "dda"}) {
    const KernelInfo& kernel = find_kernel(name);
    RenderParams params;
    const KernelInput in{volume, view, screen, params};
    ImageEffects bare;
    bare.normals = NormalMode::none;
    bare.shading = Shading::none;
    StageTimes t;
    const Frame f = render_frame(kernel, in, {}, nullptr, bare, &t);
    EXPECT_FALSE(t.normals_ran || t.shade_ran) << name;
    EXPECT_EQ(t.normals_s, 0.0) << name;
    EXPECT_EQ(t.shade_s, 0.0) << name;
    EXPECT_EQ(t.warp_ran, kernel.space == IndexSpace::rays) << name;
    EXPECT_FALSE(stages_json(t).contains("normals") || stages_json(t).contains("shade")) << name;
    EXPECT_GT(std::count(f.screen.shade.begin(), f.screen.shade.end(), 1.0f), 0) << "hit mask";
    render_frame(kernel, in, {}, nullptr, default_effects(Projection::first_hit), &t);
    EXPECT_EQ(t.normals_ran, !kernel.computes_normals) << name;
    EXPECT_TRUE(t.shade_ran) << name;
    // Lambert is fused into the pass that feeds it (the warp; a pixel kernel's normals) and timed
    // with it.
    EXPECT_TRUE(t.shade_fused) << name;
    EXPECT_TRUE(
        stages_json(t).contains(kernel.space == IndexSpace::rays ? "warp+shade" : "normals+shade"))
        << stages_json(t).dump();
  }
  // mip: no normals even though none were refused; the grey map runs as a pass of its own.
  RenderParams params;
  params.projection = Projection::mip;
  const KernelInput in{volume, view, screen, params};
  StageTimes t;
  const Frame f =
      render_frame(find_kernel("fr_ray"), in, {}, nullptr, default_effects(Projection::mip), &t);
  EXPECT_TRUE(t.warp_ran && t.shade_ran && !t.normals_ran && !t.shade_fused);
  EXPECT_TRUE(stages_json(t).contains("warp") && stages_json(t).contains("shade"));
  EXPECT_FLOAT_EQ(*std::max_element(f.screen.shade.begin(), f.screen.shade.end()), 1.0f);
}

TEST(Effects, TransferFunctionIsLinearBetweenPoints) {
  const TransferFunction tf = parse_transfer_function("0:0:0:0:0;100:1:0.5:0:0.8");
  const auto mid = tf(25);
  EXPECT_DOUBLE_EQ(mid[0], 0.25);
  EXPECT_DOUBLE_EQ(mid[1], 0.125);
  EXPECT_DOUBLE_EQ(mid[3], 0.2);
  EXPECT_DOUBLE_EQ(tf(500)[3], 0.8);
  EXPECT_DOUBLE_EQ(tf(-3)[0], 0.0);
  EXPECT_THROW(parse_transfer_function("0:0:0:0"), std::invalid_argument);
  EXPECT_THROW(parse_transfer_function("5:0:0:0:0;1:1:1:1:1"), std::invalid_argument);
  EXPECT_THROW(parse_transfer_function("0:0:0:0:1.5"), std::invalid_argument);
}

}  // namespace
}  // namespace drc
