#include "harness/verify/verify.hpp"

#include <fmt/format.h>

#include <bit>

namespace drc {

RayImage reference_ray_image(const Volume& volume, const View& view, double threshold) {
  RayImage ref;
  ref.reset(view);
  with_voxels(volume, [&](const auto* voxels) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(voxels)>>;
    const ThresholdTest<T> is_object(threshold);
    const Dims& n = volume.dims();
    for (std::int64_t p2 = 0; p2 < n[2]; ++p2) {
      for (std::int64_t p1 = 0; p1 < n[1]; ++p1) {
        for (std::int64_t p0 = 0; p0 < n[0]; ++p0) {
          const T v = voxels[volume.index(p0, p1, p2)];
          if (!is_object(v)) continue;
          const IVec3 q = view.normalize({p0, p1, p2});
          const auto [k1, k2] = view.ray_of(q);
          const std::size_t slot = ref.at(k1, k2);
          const auto depth = static_cast<std::int32_t>(view.naive_depth(q));
          if (ref.depth[slot] < 0 || depth < ref.depth[slot]) {
            ref.depth[slot] = depth;
            ref.hit_x[slot] = static_cast<std::int32_t>(q[0]);
            ref.value[slot] = static_cast<float>(v);
          }
        }
      }
    }
  });
  return ref;
}

std::string compare_ray_images(const RayImage& expected, const RayImage& actual,
                               const std::string& where) {
  const std::string prefix = where.empty() ? std::string() : where + ": ";
  if (expected.k1_min != actual.k1_min || expected.k2_min != actual.k2_min ||
      expected.rows != actual.rows || expected.cols != actual.cols ||
      actual.depth.size() != expected.depth.size() ||
      actual.hit_x.size() != expected.depth.size() ||
      actual.value.size() != expected.depth.size()) {
    return fmt::format(
        "{}ray rectangles differ: k1 from {} x {} rows, k2 from {} x {} cols "
        "expected; k1 from {} x {}, k2 from {} x {} found",
        prefix, expected.k1_min, expected.rows, expected.k2_min, expected.cols, actual.k1_min,
        actual.rows, actual.k2_min, actual.cols);
  }
  for (std::size_t i = 0; i < expected.depth.size(); ++i) {
    if (expected.depth[i] != actual.depth[i] || expected.hit_x[i] != actual.hit_x[i] ||
        std::bit_cast<std::uint32_t>(expected.value[i]) !=
            std::bit_cast<std::uint32_t>(actual.value[i])) {
      const auto k1 = expected.k1_min + static_cast<std::int64_t>(i) / expected.cols;
      const auto k2 = expected.k2_min + static_cast<std::int64_t>(i) % expected.cols;
      return fmt::format(
          "{}ray ({},{}): depth {} hit_x {} value {} expected depth {} hit_x {} "
          "value {}",
          prefix, k1, k2, actual.depth[i], actual.hit_x[i], actual.value[i], expected.depth[i],
          expected.hit_x[i], expected.value[i]);
    }
  }
  return {};
}

namespace {
// Unknown names (tests, tools) are held to the mode they ran in.
bool kernel_honours_early_termination(const std::string& name) {
  for (const KernelInfo& k : kernel_table()) {
    if (k.name == name) return k.honours_early_termination;
  }
  return true;
}
}  // namespace

bool VisitReport::ok() const {
  if (!checked_fr) return true;
  return image_exact && (exactly_once || front_set_exact) && first_bad.empty();
}

VisitReport visit_histogram(const VisitCounts& visits) {
  VisitReport r;
  for (std::size_t i = 0; i < visits.size(); ++i) {
    ++r.histogram[std::min<std::size_t>(visits[i], 3)];
    ++r.decided_histogram[std::min<std::size_t>(visits[i] + visits.skipped(i), 3)];
    r.skipped += visits.skipped(i);
    r.skipped_twice += visits.skipped(i) + visits[i] > 1 && visits.skipped(i) > 0 ? 1 : 0;
  }
  return r;
}

VisitReport verify_fr(const Volume& volume, const View& view, const RenderParams& params,
                      const RayImage& image, const VisitCounts& visits,
                      const std::string& kernel_name) {
  if (params.early_termination && !kernel_honours_early_termination(kernel_name)) {
    RenderParams visit_all = params;  // its contract in every mode: every voxel exactly once
    visit_all.early_termination = false;
    return verify_fr(volume, view, visit_all, image, visits, kernel_name);
  }
  VisitReport r = visit_histogram(visits);
  r.checked_fr = true;
  r.visit_all = !params.early_termination;
  const Dims& n = volume.dims();
  const IVec3& d = view.direction();
  const std::string where =
      fmt::format("kernel {} dir ({},{},{}) dims {}x{}x{} threshold {}", kernel_name, d[0], d[1],
                  d[2], n[0], n[1], n[2], params.threshold);
  const RayImage ref = reference_ray_image(volume, view, params.threshold);
  r.image_exact = true;
  for (std::size_t i = 0; i < ref.depth.size(); ++i) {
    if (ref.depth[i] != image.depth[i] || ref.hit_x[i] != image.hit_x[i] ||
        ref.value[i] != image.value[i]) {
      r.image_exact = false;
      const auto k1 = ref.k1_min + static_cast<std::int64_t>(i) / ref.cols;
      const auto k2 = ref.k2_min + static_cast<std::int64_t>(i) % ref.cols;
      r.first_bad = fmt::format("{}: ray ({},{}) depth {} expected {}", where, k1, k2,
                                image.depth[i], ref.depth[i]);
      break;
    }
  }
  // Which voxels must have been visited: all (visit-all), or those not behind their ray's hit.
  // A visit is a test or a skip (empty-space skipping proves a voxel empty without a test); the
  // hit voxel itself must have been tested.
  bool once = true, front = true;
  for (std::int64_t p2 = 0; p2 < n[2] && (once || front); ++p2) {
    for (std::int64_t p1 = 0; p1 < n[1]; ++p1) {
      for (std::int64_t p0 = 0; p0 < n[0]; ++p0) {
        const std::size_t vi = volume.index(p0, p1, p2);
        const IVec3 q = view.normalize({p0, p1, p2});
        const auto [k1, k2] = view.ray_of(q);
        const std::int32_t hit_depth = ref.depth[ref.at(k1, k2)];
        const std::int64_t depth = view.naive_depth(q);
        const bool expected = !params.early_termination || hit_depth < 0 || depth <= hit_depth;
        const unsigned tested = visits[vi], skipped = visits.skipped(vi);
        const unsigned count = tested + skipped;
        once = once && count == 1;
        const bool hit_untested = depth == hit_depth && tested != 1;
        const bool good = count == (expected ? 1u : 0u) && !hit_untested;
        if (!good && (front || once)) {
          front = false;
          if (r.first_bad.empty()) {
            r.first_bad = fmt::format(
                "{}: voxel ({},{},{}) on ray ({},{}) tested {} and skipped {} "
                "times, expected {}{}",
                where, p0, p1, p2, k1, k2, tested, skipped, expected ? 1 : 0,
                hit_untested ? " test (its ray's hit)" : "");
          }
        }
        if (hit_untested) once = false;
      }
    }
  }
  r.exactly_once = !params.early_termination && once;
  r.front_set_exact = params.early_termination && front;
  if (!params.early_termination && !once && r.first_bad.empty()) {
    r.first_bad = fmt::format("{}: not every voxel visited exactly once", where);
  }
  return r;
}

}  // namespace drc
