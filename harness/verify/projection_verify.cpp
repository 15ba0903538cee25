#include "harness/verify/projection_verify.hpp"

#include <fmt/format.h>

namespace drc {

namespace {

// First ray slot where the projection's buffers differ, or "" (first-hit fields via
// compare_ray_images, then the projection's own buffers).
std::string compare_projection(const RayImage& expected, const RayImage& actual, Projection p,
                               const std::string& where) {
  std::string bad = compare_ray_images(expected, actual, where);
  if (!bad.empty()) return bad;
  auto locate = [&](std::size_t i, std::size_t per) {
    const auto ray = static_cast<std::int64_t>(i / per);
    return fmt::format("{}: ray (k1 {}, k2 {})", where, expected.k1_min + ray / expected.cols,
                       expected.k2_min + ray % expected.cols);
  };
  auto same = [&](const auto& a, const auto& b, std::size_t per, const char* what) -> std::string {
    if (a.size() != b.size())
      return fmt::format("{}: {} buffer sizes {} != {}", where, what, a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!(a[i] == b[i]))
        return fmt::format("{} {} {} != reference {}", locate(i, per), what, b[i], a[i]);
    }
    return {};
  };
  if (p == Projection::xray) {
    bad = same(expected.sum, actual.sum, 1, "sum");
    if (bad.empty()) bad = same(expected.accum, actual.accum, 1, "attenuated sum");
  } else if (p == Projection::composite) {
    bad = same(expected.rgba, actual.rgba, 4, "rgba");
  }
  return bad;
}

}  // namespace

std::string projection_checks(const RenderParams& params) {
  switch (params.projection) {
    case Projection::mip:
      return "ray image == the reference kernel's (another scan order of the same rays); every "
             "voxel tested exactly once";
    case Projection::xray:
      return params.attenuation == 0.0
                 ? "ray image == the reference kernel's; every voxel tested exactly once; integer "
                   "volumes: image sum == volume sum"
                 : "ray image == the reference kernel's; every voxel tested exactly once";
    case Projection::composite:
      return "ray image == the reference kernel's; no voxel tested twice";
    case Projection::first_hit:
      break;
  }
  return "first_hit: see verify_fr";
}

std::string verify_projection(const KernelInfo& kernel, const KernelInput& in,
                              const ParallelOptions& parallel, const RayImage& image,
                              const VisitCounts& visits, VisitReport& report) {
  report = visit_histogram(visits);
  const Projection p = in.params.projection;
  const std::uint64_t voxels = in.volume.voxel_count();
  if (p == Projection::mip || p == Projection::xray) {
    if (report.histogram[1] != voxels) {
      return fmt::format("{} {}: {} of {} voxels tested exactly once (0: {}, 2: {}, 3+: {})",
                         kernel.name, projection_name(p), report.histogram[1], voxels,
                         report.histogram[0], report.histogram[2], report.histogram[3]);
    }
  } else if (report.histogram[2] + report.histogram[3] != 0) {
    return fmt::format("{} {}: {} voxels tested more than once", kernel.name, projection_name(p),
                       report.histogram[2] + report.histogram[3]);
  }
  if (p == Projection::xray && !image.sum.empty()) {
    std::int64_t image_sum = 0, volume_sum = 0;
    for (const std::int64_t s : image.sum) image_sum += s;
    with_voxels(in.volume, [&](const auto* v) {
      for (std::uint64_t i = 0; i < voxels; ++i) volume_sum += static_cast<std::int64_t>(v[i]);
    });
    if (image_sum != volume_sum) {
      return fmt::format("{} xray: image sum {} != volume sum {} (mass not conserved)", kernel.name,
                         image_sum, volume_sum);
    }
  }
  const KernelInfo& reference = reference_kernel(kernel);
  const KernelInput ref_in{in.volume, in.view, in.screen, in.params, nullptr};
  const Frame expected = render_frame(reference, ref_in, parallel, nullptr,
                                      ImageEffects{NormalMode::none, Warp::nearest, Shading::none});
  return compare_projection(
      expected.rays, image, p,
      fmt::format("{} {} vs {}", kernel.name, projection_name(p), reference.name));
}

}  // namespace drc
