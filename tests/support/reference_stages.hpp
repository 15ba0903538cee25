// The image stages as they were written before harness/render/stages.cpp (commit 7946d5b's
// finish_screen, kept verbatim but for the stage spy): per pixel from scratch, serial, in doubles,
// with llround and the reference geometry of harness/render/ray_geometry.hpp. It is the oracle of
// tests/image_stages_test.cpp (the stages must equal it bit for bit: nearest warp, every normal
// mode and shading) and the "before" of bench/stages_bench.cpp. Not linked into drc.
#pragma once
#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "harness/core/projection.hpp"
#include "harness/render/render.hpp"

namespace drc::reference {

// NOLINTBEGIN
namespace detail {

inline Vec3 sub(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

// Unit normal facing the viewer from two tangent differences; -u if they are degenerate.
inline Vec3 facing_normal(const Vec3& da, const Vec3& db, const Vec3& u) {
  Vec3 n = cross(da, db);
  const double len = std::sqrt(dot(n, n));
  if (!(len > 1e-12)) return {-u[0], -u[1], -u[2]};
  for (double& v : n) v /= len;
  if (dot(n, u) > 0) n = {-n[0], -n[1], -n[2]};
  return n;
}

// Unit normal facing the viewer from an (unnormalized) gradient of a field that grows inward.
inline Vec3 facing_normal_from(const Vec3& g, const Vec3& u) {
  const double len = std::sqrt(dot(g, g));
  Vec3 n{-g[0] / len, -g[1] / len, -g[2] / len};
  if (dot(n, u) > 0) n = {-n[0], -n[1], -n[2]};
  return n;
}

// Tangent along one grid axis by a forward difference, backward at a hole or border; zero if
// neither neighbour has a surface point.
template <class PointAt>
inline Vec3 tangent(PointAt&& point_at, std::int64_t r, std::int64_t c, std::int64_t dr,
                    std::int64_t dc) {
  Vec3 here{}, there{};
  if (!point_at(r, c, here)) return {0, 0, 0};
  if (point_at(r + dr, c + dc, there)) return sub(there, here);
  if (point_at(r - dr, c - dc, there)) return sub(here, there);
  return {0, 0, 0};
}

inline void shade_lambert(ScreenImage& s, const Vec3& u) {
  const std::size_t n = s.hit.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (!s.hit[i]) {
      s.shade[i] = 0.0f;
      continue;
    }
    const double lambert =
        -(s.normal[3 * i] * u[0] + s.normal[3 * i + 1] * u[1] + s.normal[3 * i + 2] * u[2]);
    s.shade[i] = static_cast<float>(0.12 + 0.88 * std::max(0.0, lambert));
  }
}

// Central-difference gradient of the voxel values at p (one-sided at the borders).
inline Vec3 volume_gradient(const Volume& v, const IVec3& p) {
  const Dims& n = v.dims();
  Vec3 g{};
  for (int a = 0; a < 3; ++a) {
    IVec3 lo = p, hi = p;
    lo[a] = std::max<std::int64_t>(0, p[a] - 1);
    hi[a] = std::min<std::int64_t>(n[a] - 1, p[a] + 1);
    const double span = static_cast<double>(hi[a] - lo[a]);
    g[a] = span > 0 ? (v.value(hi) - v.value(lo)) / span : 0.0;
  }
  return g;
}

inline IVec3 nearest_voxel(const Volume& v, const Vec3& p) {
  IVec3 q{};
  for (int a = 0; a < 3; ++a) {
    q[a] = std::clamp<std::int64_t>(std::llround(p[a]), 0, v.dims()[a] - 1);
  }
  return q;
}

// Normal from a tangent pair, or from the volume gradient (falls back to the tangents where the
// gradient vanishes).
template <class PointAt>
inline Vec3 estimate_normal(NormalMode mode, PointAt&& point_at, std::int64_t r, std::int64_t c,
                            const Volume& volume, const IVec3& voxel, const Vec3& u) {
  if (mode == NormalMode::gradient) {
    const Vec3 g = volume_gradient(volume, voxel);
    if (dot(g, g) > 0) return facing_normal_from(g, u);
  }
  if (mode == NormalMode::zbuffer_central) {
    auto central = [&](std::int64_t dr, std::int64_t dc) {
      Vec3 a{}, b{};
      if (point_at(r + dr, c + dc, a) && point_at(r - dr, c - dc, b)) return sub(a, b);
      return tangent(point_at, r, c, dr, dc);
    };
    return facing_normal(central(1, 0), central(0, 1), u);
  }
  return facing_normal(tangent(point_at, r, c, 1, 0), tangent(point_at, r, c, 0, 1), u);
}

inline double elapsed_s(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Grey map of a projection: shade = value / max value over the screen (0 where nothing).
inline void shade_grey(ScreenImage& s) {
  float top = 0.0f;
  for (float v : s.value) top = std::max(top, v);
  const float scale = top > 0 ? 1.0f / top : 0.0f;
  for (std::size_t i = 0; i < s.value.size(); ++i) s.shade[i] = std::max(0.0f, s.value[i]) * scale;
}

// The projection value of ray slot ri (mip: the maximum; xray: the sum; composite: opacity A).
inline double projection_value(const RayImage& img, Projection p, std::size_t ri) {
  switch (p) {
    case Projection::first_hit:
    case Projection::mip:
      return img.depth[ri] >= 0 ? img.value[ri] : 0.0;
    case Projection::xray:
      return img.sum.empty() ? img.accum[ri] : static_cast<double>(img.sum[ri]);
    case Projection::composite:
      return img.rgba[4 * ri + 3];
  }
  return 0.0;
}

// Warp of a projection onto the screen: nearest ray, or bilinear over the four surrounding rays
// (rays outside the rectangle or missing the volume count as 0, so the image is continuous).
// Writes value (and rgb for composite); hit = value > 0; shade = hit mask (alpha for composite).
inline void warp_projection(const View& view, const Screen& screen, const RayImage& img,
                            Projection p, Warp warp, ScreenImage& s) {
  const bool colour = p == Projection::composite;
  if (colour) s.rgb.assign(3 * s.value.size(), 0.0f);
  auto in_rect = [&](std::int64_t k1, std::int64_t k2, std::size_t& ri) {
    const std::int64_t r = k1 - img.k1_min, c = k2 - img.k2_min;
    if (r < 0 || r >= img.rows || c < 0 || c >= img.cols) return false;
    ri = static_cast<std::size_t>(r * img.cols + c);
    return true;
  };
  for (int y = 0; y < screen.height; ++y) {
    for (int x = 0; x < screen.width; ++x) {
      const Vec3 pc = screen.pixel_center(x, y);
      const std::size_t i = s.at(x, y);
      double value = 0, rgb[3] = {0, 0, 0};
      if (warp == Warp::nearest) {
        const auto [k1, k2] = nearest_ray(view, pc);
        std::size_t ri = 0;
        if (!in_rect(k1, k2, ri)) continue;
        value = projection_value(img, p, ri);
        if (colour) {
          for (int a = 0; a < 3; ++a) rgb[a] = img.rgba[4 * ri + a];
        }
      } else {
        const auto [k1f, k2f] = ray_coordinates(view, pc);
        const double f1 = std::floor(k1f), f2 = std::floor(k2f);
        const double w1 = k1f - f1, w2 = k2f - f2;
        for (int d1 = 0; d1 < 2; ++d1) {
          for (int d2 = 0; d2 < 2; ++d2) {
            std::size_t ri = 0;
            if (!in_rect(static_cast<std::int64_t>(f1) + d1, static_cast<std::int64_t>(f2) + d2,
                         ri))
              continue;
            const double wt = (d1 ? w1 : 1 - w1) * (d2 ? w2 : 1 - w2);
            value += wt * projection_value(img, p, ri);
            if (colour) {
              for (int a = 0; a < 3; ++a) rgb[a] += wt * img.rgba[4 * ri + a];
            }
          }
        }
      }
      s.value[i] = static_cast<float>(value);
      s.hit[i] = value > 0 ? 1 : 0;
      s.shade[i] = colour ? static_cast<float>(value) : (value > 0 ? 1.0f : 0.0f);
      if (colour) {
        for (int a = 0; a < 3; ++a)
          s.rgb[3 * i + a] = static_cast<float>(std::clamp(rgb[a], 0.0, 1.0));
      }
    }
  }
}

}  // namespace detail

inline void finish_screen(const KernelInfo& kernel, const KernelInput& in, Frame& frame,
                          const ImageEffects& effects, StageTimes* times = nullptr) {
  using namespace detail;
  using Clock = std::chrono::steady_clock;
  const View& view = in.view;
  const Screen& screen = in.screen;
  ScreenImage& s = frame.screen;
  const Vec3 u = view.unit_direction();
  StageTimes local;
  if (kernel.space == IndexSpace::rays) {
    const RayImage& img = frame.rays;
    // Stage 1, on the ray grid: z-buffer points and (if asked) normals per hitting ray.
    auto t0 = Clock::now();
    auto point_at = [&](std::int64_t r, std::int64_t c, Vec3& out) {
      if (r < 0 || r >= img.rows || c < 0 || c >= img.cols) return false;
      const std::size_t i = static_cast<std::size_t>(r * img.cols + c);
      if (img.depth[i] < 0) return false;
      out = zbuffer_point(view, r + img.k1_min, c + img.k2_min, img.hit_x[i]);
      return true;
    };
    std::vector<float> ray_normal;
    if (in.params.projection != Projection::first_hit) {
      // No surface: no normals stage; the warp carries the projection value (and colour).
      t0 = Clock::now();
      warp_projection(view, screen, img, in.params.projection, effects.warp, s);
      local.warp_s = elapsed_s(t0);
      local.warp_ran = true;
    } else if (effects.normals != NormalMode::none) {
      local.normals_ran = true;
      ray_normal.assign(3 * img.depth.size(), 0.0f);
      for (std::int64_t r = 0; r < img.rows; ++r) {
        for (std::int64_t c = 0; c < img.cols; ++c) {
          const std::size_t i = static_cast<std::size_t>(r * img.cols + c);
          if (img.depth[i] < 0) continue;
          const IVec3 voxel =
              view.denormalize(view.voxel_at(r + img.k1_min, c + img.k2_min, img.hit_x[i]));
          const Vec3 n = estimate_normal(effects.normals, point_at, r, c, in.volume, voxel, u);
          for (int a = 0; a < 3; ++a) ray_normal[3 * i + a] = static_cast<float>(n[a]);
        }
      }
      local.normals_s = elapsed_s(t0);
    }
    // Stage 2: the geometric correction onto the screen.
    t0 = Clock::now();
    if (in.params.projection == Projection::first_hit) {
      local.warp_ran = true;
      auto ray_depth = [&](std::size_t ri, std::int64_t k1, std::int64_t k2) {
        const IVec3 voxel = view.denormalize(view.voxel_at(k1, k2, img.hit_x[ri]));
        return view.continuous_depth({static_cast<double>(voxel[0]), static_cast<double>(voxel[1]),
                                      static_cast<double>(voxel[2])});
      };
      for (int y = 0; y < screen.height; ++y) {
        for (int x = 0; x < screen.width; ++x) {
          const Vec3 p = screen.pixel_center(x, y);
          const std::size_t i = s.at(x, y);
          if (effects.warp == Warp::nearest) {
            const auto [k1, k2] = nearest_ray(view, p);
            const std::int64_t r = k1 - img.k1_min, c = k2 - img.k2_min;
            if (r < 0 || r >= img.rows || c < 0 || c >= img.cols) continue;
            const std::size_t ri = static_cast<std::size_t>(r * img.cols + c);
            if (img.depth[ri] < 0) continue;
            s.hit[i] = 1;
            s.shade[i] = 1.0f;
            s.depth[i] = static_cast<float>(ray_depth(ri, k1, k2));
            s.value[i] = img.value[ri];
            if (!ray_normal.empty()) {
              for (int a = 0; a < 3; ++a) s.normal[3 * i + a] = ray_normal[3 * ri + a];
            }
            continue;
          }
          const auto [k1f, k2f] = ray_coordinates(view, p);
          const double f1 = std::floor(k1f), f2 = std::floor(k2f);
          const double w1 = k1f - f1, w2 = k2f - f2;
          double wsum = 0, depth = 0, value = 0;
          Vec3 n{0, 0, 0};
          for (int d1 = 0; d1 < 2; ++d1) {
            for (int d2 = 0; d2 < 2; ++d2) {
              const auto k1 = static_cast<std::int64_t>(f1) + d1,
                         k2 = static_cast<std::int64_t>(f2) + d2;
              const std::int64_t r = k1 - img.k1_min, c = k2 - img.k2_min;
              if (r < 0 || r >= img.rows || c < 0 || c >= img.cols) continue;
              const std::size_t ri = static_cast<std::size_t>(r * img.cols + c);
              if (img.depth[ri] < 0) continue;
              const double wt = (d1 ? w1 : 1 - w1) * (d2 ? w2 : 1 - w2);
              wsum += wt;
              depth += wt * ray_depth(ri, k1, k2);
              value += wt * img.value[ri];
              if (!ray_normal.empty()) {
                for (int a = 0; a < 3; ++a) n[a] += wt * ray_normal[3 * ri + a];
              }
            }
          }
          if (wsum < 0.5) continue;
          s.hit[i] = 1;
          s.shade[i] = 1.0f;
          s.depth[i] = static_cast<float>(depth / wsum);
          s.value[i] = static_cast<float>(value / wsum);
          const double len = std::sqrt(dot(n, n));
          const Vec3 nn =
              len > 0 ? Vec3{n[0] / len, n[1] / len, n[2] / len} : Vec3{-u[0], -u[1], -u[2]};
          for (int a = 0; a < 3; ++a) s.normal[3 * i + a] = static_cast<float>(nn[a]);
        }
      }
      local.warp_s = elapsed_s(t0);
    }
  } else if (!kernel.computes_normals && effects.normals != NormalMode::none) {
    local.normals_ran = true;
    const auto t0 = Clock::now();
    auto point_at = [&](std::int64_t r, std::int64_t c, Vec3& out) {
      if (r < 0 || r >= s.height || c < 0 || c >= s.width) return false;
      const std::size_t i = s.at(static_cast<int>(c), static_cast<int>(r));
      if (!s.hit[i]) return false;
      const Vec3 p = screen.pixel_center(static_cast<double>(c), static_cast<double>(r));
      for (int a = 0; a < 3; ++a) out[a] = p[a] + s.depth[i] * u[a];
      return true;
    };
    for (int y = 0; y < s.height; ++y) {
      for (int x = 0; x < s.width; ++x) {
        const std::size_t i = s.at(x, y);
        if (!s.hit[i]) continue;
        Vec3 hitp{};
        point_at(y, x, hitp);
        // Pixel grid: rows are y, columns x; the tangent pair is (d/dx, d/dy).
        auto swapped = [&](std::int64_t r, std::int64_t c, Vec3& out) {
          return point_at(c, r, out);
        };
        const Vec3 n = estimate_normal(effects.normals, swapped, x, y, in.volume,
                                       nearest_voxel(in.volume, hitp), u);
        for (int a = 0; a < 3; ++a) s.normal[3 * i + a] = static_cast<float>(n[a]);
      }
    }
    local.normals_s = elapsed_s(t0);
  }
  // Stage 3: shading, only if asked; without it shade is the hit mask (the warp wrote it for
  // ray-space kernels; pixel-space kernels filled hit themselves).
  if (effects.shading != Shading::none) {
    local.shade_ran = true;
    const auto t0 = Clock::now();
    if (effects.shading == Shading::lambert) {
      shade_lambert(s, u);
    } else {
      shade_grey(s);
    }
    local.shade_s = elapsed_s(t0);
  } else if (kernel.space == IndexSpace::pixels) {
    for (std::size_t i = 0; i < s.hit.size(); ++i) s.shade[i] = s.hit[i] ? 1.0f : 0.0f;
  }
  if (times != nullptr) *times = local;
}

// NOLINTEND

}  // namespace drc::reference
