// Per-ray accumulators of the projections (harness/core/kernel.hpp Projection), shared by the FR
// kernels so that every kernel computes each projection with the same arithmetic.
//
// Each accumulator holds one ray's state. A kernel that walks a ray (fr_ray) keeps it in
// registers and stores it once; a kernel whose rays interleave (full_scan) loads it from the ray
// image, adds one voxel and stores it back. Both feed a ray's voxels front to back (increasing
// normalized x; full_scan's scan order also does, see its header), so both give the same
// per-ray result. The projection is a template parameter: no per-voxel branch on the mode.
//
// `numerator` is the depth numerator w x + a1 y + a2 z + c of the voxel (normalized frame,
// >= 0): its discrete depth is numerator / w (fr-lines.md §3) and its continuous depth
// t = (numerator - c) / |d|.
#pragma once
#include <cmath>
#include <cstdint>
#include <type_traits>

#include "harness/core/frame.hpp"
#include "harness/core/kernel.hpp"

namespace drc {

/// Shared per-frame constants of the accumulators.
struct ProjectionSetup {
  std::int64_t w = 1, c = 0;
  double inv_length = 1.0;   // 1 / |d|
  double attenuation = 0.0;  // xray mu
  double opacity_threshold = 0.99;
  const TransferFunction* transfer = nullptr;

  ProjectionSetup(const View& view, const RenderParams& p)
      : w(view.w()),
        c(view.c()),
        attenuation(p.attenuation),
        opacity_threshold(p.opacity_threshold),
        transfer(&p.transfer) {
    const auto wd = static_cast<double>(view.w()), a1 = static_cast<double>(view.a1()),
               a2 = static_cast<double>(view.a2());
    inv_length = 1.0 / std::sqrt(wd * wd + a1 * a1 + a2 * a2);
  }
};

/// True when the xray sum of T is kept exactly in int64 (integer voxels, no attenuation).
template <class T>
bool exact_xray(const RenderParams& p) {
  return std::is_integral_v<T> && p.attenuation == 0.0;
}

/// mip: the maximum (as float, the ray image's value type) and its first occurrence.
template <class T>
struct MipRay {
  bool any = false;
  float best = 0.0f;
  std::int64_t numerator = 0, x = 0;

  void load(const RayImage& im, std::size_t s, const ProjectionSetup&) {
    any = im.depth[s] >= 0;
    best = im.value[s];
    changed = false;
  }
  bool add(T v, std::int64_t num, std::int64_t xx, const ProjectionSetup&) {
    const auto f = static_cast<float>(v);
    if (!any || f > best) {
      any = true;
      best = f;
      numerator = num;
      x = xx;
      changed = true;
    }
    return false;
  }
  void store(RayImage& im, std::size_t s, const ProjectionSetup& setup) {
    if (!changed) return;
    im.depth[s] = static_cast<std::int32_t>(numerator / setup.w);
    im.hit_x[s] = static_cast<std::int32_t>(x);
    im.value[s] = best;
    changed = false;
  }
  bool hit() const { return any; }
  bool changed = false;
};

/// xray: the plain sum in int64 (Exact) or the attenuated sum in double.
template <class T, bool Exact>
struct XrayRay {
  std::conditional_t<Exact, std::int64_t, double> total = 0;

  void load(const RayImage& im, std::size_t s, const ProjectionSetup&) {
    if constexpr (Exact) {
      total = im.sum[s];
    } else {
      total = im.accum[s];
    }
  }
  bool add(T v, std::int64_t num, std::int64_t, const ProjectionSetup& setup) {
    if constexpr (Exact) {
      total += static_cast<std::int64_t>(v);
    } else if (setup.attenuation == 0.0) {
      total += static_cast<double>(v);
    } else {
      const double t = static_cast<double>(num - setup.c) * setup.inv_length;
      total += static_cast<double>(v) * std::exp(-setup.attenuation * t);
    }
    return false;
  }
  void store(RayImage& im, std::size_t s, const ProjectionSetup&) {
    if constexpr (Exact) {
      im.sum[s] = total;
    } else {
      im.accum[s] = total;
    }
  }
  bool hit() const { return total != 0; }
};

/// composite: front-to-back emission-absorption with premultiplied colour.
template <class T>
struct CompositeRay {
  double r = 0, g = 0, b = 0, a = 0;

  void load(const RayImage& im, std::size_t s, const ProjectionSetup&) {
    r = im.rgba[4 * s];
    g = im.rgba[4 * s + 1];
    b = im.rgba[4 * s + 2];
    a = im.rgba[4 * s + 3];
  }
  // Returns true once the ray is opaque enough to stop (A >= opacity_threshold); a voxel offered
  // after that is ignored, so a kernel that cannot stop (full_scan) gives the same result.
  bool add(T v, std::int64_t, std::int64_t, const ProjectionSetup& setup) {
    if (a >= setup.opacity_threshold) return true;
    const std::array<double, 4> c = (*setup.transfer)(static_cast<double>(v));
    const double k = (1.0 - a) * c[3];
    r += k * c[0];
    g += k * c[1];
    b += k * c[2];
    a += k;
    return a >= setup.opacity_threshold;
  }
  void store(RayImage& im, std::size_t s, const ProjectionSetup&) {
    im.rgba[4 * s] = r;
    im.rgba[4 * s + 1] = g;
    im.rgba[4 * s + 2] = b;
    im.rgba[4 * s + 3] = a;
  }
  bool hit() const { return a > 0; }
};

/// Whether ray slot i "hit" for the counters, as the accumulators' hit() say.
inline bool projected_hit(const RayImage& im, std::size_t i) {
  if (!im.sum.empty()) return im.sum[i] != 0;
  if (!im.accum.empty()) return im.accum[i] != 0;
  if (!im.rgba.empty()) return im.rgba[4 * i + 3] > 0;
  return im.depth[i] >= 0;
}

/// Calls f(accumulator-type tag) with the accumulator of params.projection (not first_hit).
template <class T, class F>
void with_projection(const RenderParams& p, F&& f) {
  switch (p.projection) {
    case Projection::mip:
      f(MipRay<T>{});
      return;
    case Projection::xray:
      if (exact_xray<T>(p)) {
        f(XrayRay<T, true>{});
      } else {
        f(XrayRay<T, false>{});
      }
      return;
    case Projection::composite:
      f(CompositeRay<T>{});
      return;
    case Projection::first_hit:
      break;
  }
}

}  // namespace drc
