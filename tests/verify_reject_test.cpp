// The verifiers' rejection paths: every other test shows the verifiers correct kernels, so a
// verifier that accepts everything would pass them all. Here each verifier gets a correct output
// (fr_ray's, accepted: the positive control) with one planted defect, and must refuse it:
//
// - verify_fr, visit-all: one empty voxel visited twice, one object voxel visited twice, one voxel
//   never visited, one voxel both tested and skipped;
// - verify_fr, first hit: a voxel behind its ray's hit visited, a voxel in front of it missed, the
//   hit voxel skipped instead of tested, a voxel tested twice;
// - verify_fr, the image: one ray's depth, hit_x or value off by one;
// - verify_projection: an xray image with one ray's sum off (mass not conserved), two sums off in
//   opposite directions (mass conserved, image wrong), a mip voxel tested twice, a composite voxel
//   tested twice.
// The mutants of tools/mutants.py that weaken these checks die here.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "harness/render/render.hpp"
#include "harness/scenes/scene.hpp"
#include "harness/verify/projection_verify.hpp"
#include "harness/verify/verify.hpp"
#include "harness/verify/verify_sweep.hpp"

namespace drc {
namespace {

struct CastRun {
  RayImage rays;
  VisitCounts visits{0};
};

// fr_ray's output on the verification path (per-voxel visit counts).
CastRun run_fr_ray(const Volume& volume, const View& view, const RenderParams& params) {
  const KernelInfo& kernel = find_kernel("fr_ray");
  const Screen screen = make_screen(view, 4);
  const KernelInput in{volume, view, screen, params};
  CastRun out{RayImage{}, VisitCounts(volume.voxel_count())};
  Frame frame;
  prepare_frame(kernel, in, frame);
  FrameBuffers buffers{&frame.rays, &frame.screen, &out.visits};
  cast(kernel, in, {}, buffers, frame.counters);
  out.rays = std::move(frame.rays);
  return out;
}

// Where each voxel stands on its ray: its depth and its ray's hit depth (-1: the ray misses).
struct Place {
  std::int64_t depth;
  std::int32_t hit_depth;
};
Place place_of(const View& view, const RayImage& image, const IVec3& p) {
  const IVec3 q = view.normalize(p);
  const auto [k1, k2] = view.ray_of(q);
  return {view.naive_depth(q), image.depth[image.at(k1, k2)]};
}

// The first voxel (x fastest) for which pred(p, place, value) holds; the test fails without one.
template <class Pred>
IVec3 find_voxel(const Volume& volume, const View& view, const RayImage& image, Pred&& pred) {
  const Dims& n = volume.dims();
  for (std::int64_t z = 0; z < n[2]; ++z)
    for (std::int64_t y = 0; y < n[1]; ++y)
      for (std::int64_t x = 0; x < n[0]; ++x) {
        const IVec3 p{x, y, z};
        if (pred(place_of(view, image, p), volume.value(p))) return p;
      }
  ADD_FAILURE() << "no voxel with the property: the test is vacuous";
  return {0, 0, 0};
}

// A copy of `visits` without the tests of voxel `skip_index`.
VisitCounts without(const VisitCounts& visits, std::size_t skip_index) {
  VisitCounts out(visits.size());
  for (std::size_t i = 0; i < visits.size(); ++i) {
    if (i == skip_index) continue;
    for (unsigned k = 0; k < visits[i]; ++k) out.add(i);
    for (unsigned k = 0; k < visits.skipped(i); ++k) out.skip(i);
  }
  return out;
}

class VerifyRejects : public ::testing::Test {
 protected:
  VerifyRejects()
      : volume_(random_volume({13, 11, 9}, 0.25, 5)), view_(volume_.dims(), {7, -3, 2}) {
    params_.threshold = 128;
  }
  VisitReport verify(const RayImage& image, const VisitCounts& visits, bool early) const {
    RenderParams p = params_;
    p.early_termination = early;
    return verify_fr(volume_, view_, p, image, visits, "fr_ray");
  }
  CastRun run(bool early) const {
    RenderParams p = params_;
    p.early_termination = early;
    return run_fr_ray(volume_, view_, p);
  }
  std::size_t index(const IVec3& p) const { return volume_.index(p); }

  Volume volume_;
  View view_;
  RenderParams params_;
};

TEST_F(VerifyRejects, VisitAllVoxelVisitedTwice) {
  const CastRun r = run(false);
  const VisitReport good = verify(r.rays, r.visits, false);
  ASSERT_TRUE(good.ok()) << good.first_bad;
  ASSERT_TRUE(good.exactly_once);
  // The case: a correct image and one empty voxel visited twice.
  const IVec3 empty = find_voxel(volume_, view_, r.rays, [&](Place, double v) { return v < 128; });
  VisitCounts twice = r.visits;
  twice.add(index(empty));
  const VisitReport bad = verify(r.rays, twice, false);
  EXPECT_FALSE(bad.ok());
  EXPECT_FALSE(bad.exactly_once);
  EXPECT_TRUE(bad.image_exact);
  EXPECT_EQ(bad.histogram[2], 1u);
  EXPECT_NE(bad.first_bad.find(fmt::format("voxel ({},{},{})", empty[0], empty[1], empty[2])),
            std::string::npos)
      << bad.first_bad;
  // An object voxel visited twice.
  const IVec3 object =
      find_voxel(volume_, view_, r.rays, [&](Place, double v) { return v >= 128; });
  VisitCounts twice_object = r.visits;
  twice_object.add(index(object));
  EXPECT_FALSE(verify(r.rays, twice_object, false).ok());
  // Tested and skipped: a visit is a test or a skip, never both.
  VisitCounts both = r.visits;
  both.skip(index(empty));
  EXPECT_FALSE(verify(r.rays, both, false).ok());
}

TEST_F(VerifyRejects, VisitAllVoxelNeverVisited) {
  const CastRun r = run(false);
  const IVec3 empty = find_voxel(volume_, view_, r.rays, [&](Place, double v) { return v < 128; });
  const VisitReport bad = verify(r.rays, without(r.visits, index(empty)), false);
  EXPECT_FALSE(bad.ok());
  EXPECT_FALSE(bad.exactly_once);
  EXPECT_EQ(bad.histogram[0], 1u);
}

TEST_F(VerifyRejects, FirstHitFrontSetDefects) {
  const CastRun r = run(true);
  const VisitReport good = verify(r.rays, r.visits, true);
  ASSERT_TRUE(good.ok()) << good.first_bad;
  ASSERT_TRUE(good.front_set_exact);
  // A voxel behind its ray's hit, visited.
  const IVec3 behind = find_voxel(volume_, view_, r.rays, [](Place pl, double) {
    return pl.hit_depth >= 0 && pl.depth > pl.hit_depth;
  });
  ASSERT_EQ(r.visits[index(behind)], 0u);
  VisitCounts extra = r.visits;
  extra.add(index(behind));
  VisitReport bad = verify(r.rays, extra, true);
  EXPECT_FALSE(bad.ok());
  EXPECT_FALSE(bad.front_set_exact);
  // ... or skipped: a skip behind the hit is a visit too.
  VisitCounts extra_skip = r.visits;
  extra_skip.skip(index(behind));
  EXPECT_FALSE(verify(r.rays, extra_skip, true).ok());
  // A voxel in front of its ray's hit, never visited.
  const IVec3 front = find_voxel(volume_, view_, r.rays, [](Place pl, double) {
    return pl.hit_depth >= 0 && pl.depth < pl.hit_depth;
  });
  bad = verify(r.rays, without(r.visits, index(front)), true);
  EXPECT_FALSE(bad.ok());
  EXPECT_FALSE(bad.front_set_exact);
  // A voxel on a ray that misses, never visited.
  const IVec3 missing =
      find_voxel(volume_, view_, r.rays, [](Place pl, double) { return pl.hit_depth < 0; });
  EXPECT_FALSE(verify(r.rays, without(r.visits, index(missing)), true).ok());
  // A voxel tested twice.
  VisitCounts twice = r.visits;
  twice.add(index(front));
  EXPECT_FALSE(verify(r.rays, twice, true).ok());
  // The hit voxel skipped instead of tested.
  const IVec3 hit =
      find_voxel(volume_, view_, r.rays, [](Place pl, double) { return pl.depth == pl.hit_depth; });
  VisitCounts skipped_hit = without(r.visits, index(hit));
  skipped_hit.skip(index(hit));
  bad = verify(r.rays, skipped_hit, true);
  EXPECT_FALSE(bad.ok());
  EXPECT_NE(bad.first_bad.find("its ray's hit"), std::string::npos) << bad.first_bad;
}

TEST_F(VerifyRejects, WrongRayImage) {
  for (const bool early : {false, true}) {
    const CastRun r = run(early);
    std::size_t slot = 0;
    while (slot < r.rays.depth.size() && r.rays.depth[slot] < 0) ++slot;
    ASSERT_LT(slot, r.rays.depth.size()) << "no ray hits: the test is vacuous";
    RayImage depth = r.rays, hit_x = r.rays, value = r.rays;
    depth.depth[slot] += 1;
    hit_x.hit_x[slot] += 1;
    value.value[slot] += 1;
    for (const RayImage* bad : {&depth, &hit_x, &value}) {
      const VisitReport report = verify(*bad, r.visits, early);
      EXPECT_FALSE(report.ok()) << (early ? "first hit" : "visit-all");
      EXPECT_FALSE(report.image_exact);
      EXPECT_NE(compare_ray_images(r.rays, *bad), "");
    }
    EXPECT_EQ(compare_ray_images(r.rays, r.rays), "");
  }
  // A ray image of another rectangle.
  const CastRun r = run(true);
  const RayImage other = run_fr_ray(volume_, View(volume_.dims(), {7, -3, 3}), params_).rays;
  EXPECT_NE(compare_ray_images(r.rays, other).find("rectangles differ"), std::string::npos);
}

// verify_projection against fr_ray's own projection images, then with one defect each.
class ProjectionRejects : public ::testing::Test {
 protected:
  ProjectionRejects()
      : volume_(random_volume({12, 10, 9}, 0.3, 8)),
        view_(volume_.dims(), {-4, 9, 2}),
        screen_(make_screen(view_, 4)) {}
  std::string check(Projection p, const std::function<void(RayImage&, VisitCounts&)>& defect) {
    RenderParams params;
    params.projection = p;
    complete_params(params, volume_);
    const CastRun r = run_fr_ray(volume_, view_, params);
    RayImage image = r.rays;
    VisitCounts visits = r.visits;
    defect(image, visits);
    const KernelInput in{volume_, view_, screen_, params};
    VisitReport report;
    return verify_projection(find_kernel("fr_ray"), in, {}, image, visits, report);
  }
  std::size_t first_nonzero_sum(Projection p) {
    RenderParams params;
    params.projection = p;
    const CastRun r = run_fr_ray(volume_, view_, params);
    std::size_t i = 0;
    while (i < r.rays.sum.size() && r.rays.sum[i] == 0) ++i;
    return i;
  }

  Volume volume_;
  View view_;
  Screen screen_;
};

TEST_F(ProjectionRejects, CorrectImagesPass) {
  for (const Projection p : {Projection::mip, Projection::xray, Projection::composite}) {
    EXPECT_EQ(check(p, [](RayImage&, VisitCounts&) {}), "") << projection_name(p);
  }
}

TEST_F(ProjectionRejects, XrayMassAndImage) {
  const std::size_t i = first_nonzero_sum(Projection::xray);
  // One sum off: the mass is not conserved.
  EXPECT_NE(check(Projection::xray, [&](RayImage& im, VisitCounts&) { im.sum[i] += 1; })
                .find("mass not conserved"),
            std::string::npos);
  // Two sums off in opposite directions: the mass is, the image is not.
  const std::string swapped = check(Projection::xray, [&](RayImage& im, VisitCounts&) {
    std::size_t j = i + 1;
    while (im.sum[j] == 0) ++j;
    im.sum[i] += 1;
    im.sum[j] -= 1;
  });
  EXPECT_NE(swapped.find("sum"), std::string::npos) << swapped;
  EXPECT_EQ(swapped.find("mass"), std::string::npos) << swapped;
}

TEST_F(ProjectionRejects, VisitDefects) {
  // mip and xray read every voxel exactly once: a repeat or a hole is refused.
  for (const Projection p : {Projection::mip, Projection::xray}) {
    EXPECT_NE(check(p, [](RayImage&, VisitCounts& v) { v.add(3); }).find("exactly once"),
              std::string::npos)
        << projection_name(p);
    EXPECT_NE(check(p, [](RayImage&, VisitCounts& v) { v = without(v, 3); }).find("exactly once"),
              std::string::npos)
        << projection_name(p);
  }
  // composite tests no voxel twice.
  EXPECT_NE(check(Projection::composite,
                  [](RayImage&, VisitCounts& v) {
                    for (std::size_t i = 0; i < v.size(); ++i) {
                      if (v[i] == 1) {
                        v.add(i);
                        return;
                      }
                    }
                  })
                .find("more than once"),
            std::string::npos);
  // mip: one ray's maximum off.
  EXPECT_NE(check(Projection::mip,
                  [](RayImage& im, VisitCounts&) {
                    for (std::size_t i = 0; i < im.value.size(); ++i) {
                      if (im.depth[i] >= 0) {
                        im.value[i] += 1;
                        return;
                      }
                    }
                  }),
            "");
  // composite: one ray's opacity off.
  EXPECT_NE(check(Projection::composite,
                  [](RayImage& im, VisitCounts&) {
                    for (std::size_t i = 0; i < im.rgba.size(); i += 4) {
                      if (im.rgba[i + 3] > 0) {
                        im.rgba[i + 3] *= 0.5;
                        return;
                      }
                    }
                  })
                .find("rgba"),
            std::string::npos);
}

}  // namespace
}  // namespace drc
