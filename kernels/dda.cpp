// dda, dda_f64 — the standard floating-point voxel traversal, one real ray per screen pixel.
//
// Computes: for every pixel (x, y) of the screen, the real ray from screen.pixel_center(x, y)
//   along the view's unit direction u, in float (dda) or double (dda_f64). Voxel p is the unit
//   cube centred on integer p, [p - 1/2, p + 1/2]^3; the volume box is [-1/2, n_i - 1/2]. The ray
//   is clipped to the box by slabs, then walks voxel to voxel, each step to the face neighbour
//   across the nearest boundary plane, and stops at the first voxel >= threshold. Depth is the
//   entry distance t into that voxel (the pixel centre lies on the screen's near plane, so t is
//   View::continuous_depth). Normals: finish_screen differentiates the screen depth.
// Source: Amanatides & Woo, "A Fast Voxel Traversal Algorithm for Ray Tracing", Eurographics
//   1987; fr-lines.md §6 (visits, holes and repeats).
// Guarantees: 6-connected walk, inside the index range, ends by t (the box exit t, never an index
//   comparison) within a hard bound of n0 + n1 + n2 + 3 voxels (a monotone 6-connected path holds
//   at most n0 + n1 + n2 - 2). Robust set-up: a zero or negative-zero component is disabled (its
//   slab is a containment test, it is never divided by, its next boundary is +inf); denormal
//   components are divided by (never multiplied by an overflowed reciprocal, so no 0 * inf NaN),
//   and a quotient past the float range is +inf without FE_OVERFLOW (harness/core/fp_div.hpp).
//   The next boundary t is recomputed each step as (boundary - o) / u, correctly rounded, with the
//   same expression as the box exit, so there is no drift and the exit test agrees with the index
//   range bit for bit; entry voxels are fixed up so every next boundary lies past t_enter. At an
//   exact edge or corner crossing the walk steps one axis at a time (lowest axis first), entering
//   the voxel beside the edge and leaving it at the same t. No exactly-once property: parallel
//   pixel rays leave voxels unvisited (holes) and visit others twice or more (repeats).
// Cost: per pixel O(1) set-up (6 divisions); per voxel one load, one threshold test, a 3-way
//   minimum and one division. Memory access follows the ray (strided).
#include <algorithm>
#include <cmath>
#include <limits>

#include "harness/core/fp_div.hpp"
#include "harness/core/ray_trace.hpp"
#include "kernels/kernels.hpp"

namespace drc {

namespace {

// What one ray produced.
template <class T>
struct DdaResult {
  bool crossed = false, hit = false, bound_reached = false, left_box = false;
  T t_enter = 0, t_exit = 0;
  T depth = -1;
  float value = 0;
  std::int64_t steps = 0;  // voxels visited (each one value test)
};

// Walks one ray. `on_visit(p, index, t, axis)` sees every visited voxel with its entry t and the
// axis stepped to reach it (-1 for the first): a no-op on the timed path, the visit counter in
// --verify, the trace recorder in the pixel verifier. One body for all three.
template <class T, class V, class OnVisit>
DdaResult<T> dda_walk(const Dims& dims, const V* voxels, const ThresholdTest<V>& is_object,
                      bool early, const T (&o)[3], const T (&u)[3], OnVisit&& on_visit) {
  constexpr T kInf = std::numeric_limits<T>::infinity();
  const T half = T(0.5);
  DdaResult<T> r;
  // Slabs: the box is [-1/2, n - 1/2] per axis. Zero components (either sign) never divide.
  T t_enter = 0, t_exit = kInf;
  for (int i = 0; i < 3; ++i) {
    const T lo = -half, hi = static_cast<T>(dims[i]) - half;
    if (u[i] == T(0)) {
      if (!(o[i] >= lo && o[i] <= hi)) return r;
      continue;
    }
    T t0 = overflow_free_div(lo - o[i], u[i]), t1 = overflow_free_div(hi - o[i], u[i]);
    if (u[i] < T(0)) std::swap(t0, t1);
    t_enter = std::max(t_enter, t0);
    t_exit = std::min(t_exit, t1);
  }
  if (!(t_enter < t_exit)) return r;  // misses, grazes an edge or corner, or NaN input
  r.crossed = true;
  r.t_enter = t_enter;
  r.t_exit = t_exit;

  std::int64_t p[3], step[3], stride[3] = {1, dims[0], dims[0] * dims[1]};
  T boundary_offset[3], t_next[3];
  bool may_overflow[3];  // a tiny |u| whose boundary quotients can pass the float range
  for (int i = 0; i < 3; ++i) {
    may_overflow[i] = division_may_overflow(o[i], u[i], static_cast<T>(dims[i]));
    step[i] = u[i] < T(0) ? -1 : 1;
    boundary_offset[i] = u[i] < T(0) ? -half : half;
    const std::int64_t last = dims[i] - 1;
    if (u[i] == T(0)) {
      p[i] = std::clamp(static_cast<std::int64_t>(std::floor(o[i] + half)), std::int64_t{0}, last);
      t_next[i] = kInf;
      continue;
    }
    // The voxel the ray moves into at t_enter (at a boundary: the one ahead).
    const T x = o[i] + t_enter * u[i];
    const T rounded = u[i] > T(0) ? std::floor(x + half) : std::ceil(x - half);
    p[i] = std::clamp(static_cast<std::int64_t>(rounded), std::int64_t{0}, last);
    auto next_t = [&](std::int64_t pi) {
      return overflow_free_div(static_cast<T>(pi) + boundary_offset[i] - o[i], u[i]);
    };
    auto prev_t = [&](std::int64_t pi) {
      return overflow_free_div(static_cast<T>(pi) - boundary_offset[i] - o[i], u[i]);
    };
    // Rounding of x may put p one voxel off: make next boundary > t_enter >= previous boundary.
    while (next_t(p[i]) <= t_enter && p[i] + step[i] >= 0 && p[i] + step[i] <= last)
      p[i] += step[i];
    while (p[i] - step[i] >= 0 && p[i] - step[i] <= last && prev_t(p[i]) > t_enter) p[i] -= step[i];
    t_next[i] = next_t(p[i]);
  }

  const std::int64_t bound = dims[0] + dims[1] + dims[2] + 3;
  std::int64_t index = p[0] + dims[0] * (p[1] + dims[1] * p[2]);
  T t = t_enter;
  int axis = -1;
  for (;;) {
    on_visit(p, index, t, axis);
    ++r.steps;
    const V v = voxels[index];
    if (!r.hit && is_object(v)) {
      r.hit = true;
      r.depth = t;
      r.value = static_cast<float>(v);
      if (early) break;
    }
    if (r.steps >= bound) {
      r.bound_reached = true;
      break;
    }
    int a = 0;  // nearest boundary; ties go to the lowest axis
    if (t_next[1] < t_next[a]) a = 1;
    if (t_next[2] < t_next[a]) a = 2;
    const T tn = t_next[a];
    if (!(tn < t_exit)) break;  // the ray leaves the box: termination by t
    p[a] += step[a];
    if (p[a] < 0 || p[a] >= dims[a]) {  // guard only: the shared exit expression prevents it
      r.left_box = true;
      break;
    }
    index += step[a] * stride[a];
    t = tn;
    const T num = static_cast<T>(p[a]) + boundary_offset[a] - o[a];
    t_next[a] = may_overflow[a] ? overflow_free_div(num, u[a]) : num / u[a];
    axis = a;
  }
  return r;
}

template <class T>
void to_scalar(const Vec3& in, T (&out)[3]) {
  for (int i = 0; i < 3; ++i) out[i] = static_cast<T>(in[i]);
}

template <class T, class V, bool Verify>
void cast_tile(const KernelInput& in, const Tile& tile, const V* voxels, FrameBuffers& out,
               Counters& counters) {
  const ThresholdTest<V> is_object(in.params.threshold);
  const bool early = in.params.early_termination;
  const Dims& dims = in.volume.dims();
  const Screen& screen = in.screen;
  ScreenImage& image = *out.screen;
  T u[3];
  to_scalar(in.view.unit_direction(), u);
  const double depth_scale = in.view.depth_scale();  // grid t to world depth (1: unit spacing)
  VisitCounts* visits = out.visits;
  for (std::int64_t y = tile.r0; y < tile.r1; ++y) {
    for (std::int64_t x = tile.c0; x < tile.c1; ++x) {
      ++counters.rays_rectangle;
      T o[3];
      to_scalar(screen.pixel_center(static_cast<double>(x), static_cast<double>(y)), o);
      const DdaResult<T> r =
          dda_walk(dims, voxels, is_object, early, o, u,
                   [&](const std::int64_t*, [[maybe_unused]] std::int64_t index, T, int) {
                     if constexpr (Verify) {
                       visits->add(static_cast<std::size_t>(index));
                     }
                   });
      counters.rays_crossing += r.crossed ? 1 : 0;
      counters.voxels_tested += static_cast<std::uint64_t>(r.steps);
      if (!r.hit) continue;
      ++counters.rays_hit;
      const std::size_t i = image.at(static_cast<int>(x), static_cast<int>(y));
      image.hit[i] = 1;
      image.depth[i] = static_cast<float>(static_cast<double>(r.depth) * depth_scale);
      image.value[i] = r.value;
    }
  }
}

template <class T>
void run(const KernelInput& in, const Tile& tile, FrameBuffers& out, Counters& counters) {
  with_voxels(in.volume, [&](const auto* voxels) {
    using V = std::remove_cv_t<std::remove_pointer_t<decltype(voxels)>>;
    if (out.visits != nullptr) {
      cast_tile<T, V, true>(in, tile, voxels, out, counters);
    } else {
      cast_tile<T, V, false>(in, tile, voxels, out, counters);
    }
  });
}

template <class T>
void trace(const KernelInput& in, const Vec3& origin, const Vec3& direction, RayTrace& tr) {
  T o[3], u[3];
  to_scalar(origin, o);
  // Any finite non-zero direction: normalized first unless unit already (harness/core/fp_div.hpp),
  // so t is a distance and a direction beyond the float range or all denormal is still a ray.
  to_scalar(unit_or_normalized(direction), u);
  tr = RayTrace{};
  for (int i = 0; i < 3; ++i) {
    // Through a volatile: GCC 12.2 -O2 vectorizes the pair (double)(float)x of two lanes into a
    // plain copy of x, so the trace recorded the unrounded input, not what the walk used.
    const volatile T oi = o[i], ui = u[i];
    tr.origin[i] = static_cast<double>(oi);
    tr.direction[i] = static_cast<double>(ui);
  }
  const Dims& dims = in.volume.dims();
  tr.step_bound = dims[0] + dims[1] + dims[2] + 3;
  tr.six_connected = true;
  with_voxels(in.volume, [&](const auto* voxels) {
    using V = std::remove_cv_t<std::remove_pointer_t<decltype(voxels)>>;
    const ThresholdTest<V> is_object(in.params.threshold);
    const DdaResult<T> r = dda_walk(dims, voxels, is_object, in.params.early_termination, o, u,
                                    [&tr](const std::int64_t* p, std::int64_t, T t, int axis) {
                                      tr.voxels.push_back({p[0], p[1], p[2]});
                                      tr.t.push_back(static_cast<double>(t));
                                      tr.step_axis.push_back(axis);
                                    });
    tr.crossed = r.crossed;
    tr.t_enter = static_cast<double>(r.t_enter);
    tr.t_exit = static_cast<double>(r.t_exit);
    tr.bound_reached = r.bound_reached;
    tr.left_box = r.left_box;
    tr.hit = r.hit;
    tr.depth = static_cast<double>(r.depth);
    tr.value = r.value;
  });
}

template <class T>
KernelInfo make_info(const char* name, const char* summary) {
  KernelInfo k{name,
               summary,
               "Amanatides-Woo 1987; fr-lines.md s6",
               /*integer_only=*/false,
               /*exactly_once=*/false,
               IndexSpace::pixels,
               /*computes_normals=*/false,
               &run<T>};
  k.trace = &trace<T>;
  return k;
}

}  // namespace

KernelInfo dda_kernel() {
  return make_info<float>("dda", "float voxel traversal of one real ray per pixel (A&W)");
}

KernelInfo dda_f64_kernel() {
  return make_info<double>("dda_f64", "double voxel traversal of one real ray per pixel (A&W)");
}

}  // namespace drc
