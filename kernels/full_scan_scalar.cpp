// full_scan_scalar — the paper's "volume" baseline as the paper made it: a scalar scan of the
// whole discrete data space with per-voxel ray and depth arithmetic.
//
// Computes: every voxel p of the volume, in memory order (original x fastest), once: its
//   normalized coordinates q (fr-lines.md §1), its ray (k1, k2) = (F1(x) - y, F2(x) - z) and its
//   naive depth floor((w x + a1 y + a2 z + c) / w) (§2-3), each from scratch (three 64-bit floor
//   divisions per voxel, no incremental walk, no table), then one test of its value; an object
//   voxel of smaller depth than its ray's current one replaces it (depth, major coordinate x,
//   value). rays.crossing is the O(1) span test of every ray of the rectangle.
// Source: Salam-Nehlig-Andres 1999 s5 ("volume", "a home made discrete visualization tool based
//   on the scan of the whole discrete 3D data space"); fr-lines.md §2-3. kernels/full_scan.cpp is
//   the same scan made fast (runs along memory with incremental rays, 64-voxel block tests that
//   the compiler vectorizes, tiles in parallel); this file is what the 1999 comparison measured,
//   so the paper table can give fr_ray / full_scan_scalar beside the paper's 0.31 / 0.38.
// Cost: per voxel one load, one compare, three integer divisions and a handful of multiply-adds,
//   plus a scattered read-modify-write of its ray's slot for object voxels; no block test, no
//   vectorization (the scatter and the 64-bit divisions keep GCC from vectorizing the loop).
//   One call renders the whole frame on the calling thread (KernelInfo::whole_frame): the tool
//   of 1999 was sequential, and a voxel's ray is anywhere in the image, so tiles of rays would
//   each rescan the volume.
// Guarantees: integer arithmetic only; every voxel is tested exactly once in every mode
//   (visits.tested = n0 n1 n2); the ray image and the ray counters (rectangle, crossing, hit) equal
//   fr_ray's bit for bit (tests/full_scan_scalar_test.cpp).
#include "kernels/kernels.hpp"

namespace drc {

namespace {

template <class T, bool Verify>
void scan(const KernelInput& in, const T* voxels, FrameBuffers& out, Counters& counters) {
  const View& view = in.view;
  const Dims& n = view.dims();
  const ThresholdTest<T> is_object(in.params.threshold);
  RayImage& image = *out.rays;
  const std::int64_t w = view.w(), a1 = view.a1(), a2 = view.a2(), c = view.c();
  const int M = view.axes()[0], Y = view.axes()[1], Z = view.axes()[2];
  const std::array<int, 3>& sign = view.signs();
  std::uint64_t tested = 0;
  std::int64_t index = 0;
  for (std::int64_t p2 = 0; p2 < n[2]; ++p2) {
    for (std::int64_t p1 = 0; p1 < n[1]; ++p1) {
      for (std::int64_t p0 = 0; p0 < n[0]; ++p0, ++index) {
        const std::int64_t p[3] = {p0, p1, p2};
        std::int64_t q[3];
        for (int a = 0; a < 3; ++a) q[a] = sign[a] > 0 ? p[a] : n[a] - 1 - p[a];
        const std::int64_t x = q[M], y = q[Y], z = q[Z];
        const std::int64_t k1 = floor_div(a1 * x + c, w) - y;
        const std::int64_t k2 = floor_div(a2 * x + c, w) - z;
        const std::int64_t depth = floor_div(w * x + a1 * y + a2 * z + c, w);
        const std::size_t slot = image.at(k1, k2);
        const T v = voxels[index];
        ++tested;
        if constexpr (Verify) out.visits->add(static_cast<std::size_t>(index));
        if (!is_object(v)) continue;
        const auto d = static_cast<std::int32_t>(depth);
        if (image.depth[slot] >= 0 && image.depth[slot] <= d) continue;
        image.depth[slot] = d;
        image.hit_x[slot] = static_cast<std::int32_t>(x);
        image.value[slot] = static_cast<float>(v);
      }
    }
  }
  counters.voxels_tested += tested;
  for (std::int64_t k1 = view.k1_min(); k1 <= view.k1_max(); ++k1) {
    for (std::int64_t k2 = view.k2_min(); k2 <= view.k2_max(); ++k2) {
      ++counters.rays_rectangle;
      counters.rays_crossing += view.ray_span(k1, k2).empty() ? 0 : 1;
      counters.rays_hit += image.hit(image.at(k1, k2)) ? 1 : 0;
    }
  }
}

void run(const KernelInput& in, const Tile& tile, FrameBuffers& out, Counters& counters) {
  (void)tile;  // the whole rectangle (KernelInfo::whole_frame)
  with_voxels(in.volume, [&](const auto* voxels) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(voxels)>>;
    if (out.visits != nullptr) {
      scan<T, true>(in, voxels, out, counters);
    } else {
      scan<T, false>(in, voxels, out, counters);
    }
  });
}

}  // namespace

KernelInfo full_scan_scalar_kernel() {
  KernelInfo k{"full_scan_scalar",
               "the paper's 'volume' as made in 1999: every voxel's ray and depth by per-voxel "
               "arithmetic, scalar, sequential",
               "Salam-Nehlig-Andres 1999 s5 ('volume'); fr-lines.md s2-3",
               /*integer_only=*/true,
               /*exactly_once=*/true,
               IndexSpace::rays,
               /*computes_normals=*/false,
               &run};
  k.honours_early_termination = false;  // it always scans everything
  k.whole_frame = true;
  k.reference = "fr_ray";  // the walk, an independent traversal of the same rays
  return k;
}

}  // namespace drc
