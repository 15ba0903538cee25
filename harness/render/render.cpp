#include "harness/render/render.hpp"

#include <fmt/format.h>
#include <oneapi/tbb/blocked_range2d.h>
#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/partitioner.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "harness/core/projection.hpp"

namespace drc {

namespace {
StageInvocations g_stage_invocations;
}  // namespace

const StageInvocations& stage_invocations() {
  return g_stage_invocations;
}
void reset_stage_invocations() {
  g_stage_invocations.normals = 0;
  g_stage_invocations.warp = 0;
  g_stage_invocations.shade = 0;
}

void check_kernel_projection(const KernelInfo& kernel, const RenderParams& params) {
  if ((kernel.projections & projection_bit(params.projection)) == 0) {
    std::string served;
    for (Projection p :
         {Projection::first_hit, Projection::mip, Projection::xray, Projection::composite}) {
      if (kernel.projections & projection_bit(p))
        served += (served.empty() ? "" : ", ") + std::string(projection_name(p));
    }
    throw std::invalid_argument(fmt::format("kernel {} cannot compute projection {}: it serves {}",
                                            kernel.name, projection_name(params.projection),
                                            served));
  }
  if (params.projection == Projection::xray && !(params.attenuation >= 0.0)) {
    throw std::invalid_argument("xray attenuation must be >= 0");
  }
  if (params.projection == Projection::composite) {
    params.transfer.check();
    if (!(params.opacity_threshold > 0.0)) {
      throw std::invalid_argument("opacity threshold must be > 0 (> 1: no early termination)");
    }
  }
}

Partitioner parse_partitioner(const std::string& s) {
  if (s == "auto") return Partitioner::automatic;
  if (s == "simple") return Partitioner::simple;
  if (s == "static") return Partitioner::fixed;
  throw std::invalid_argument(
      fmt::format("unknown partitioner '{}': expected auto, simple or static", s));
}

const char* partitioner_name(Partitioner p) {
  switch (p) {
    case Partitioner::automatic:
      return "auto";
    case Partitioner::simple:
      return "simple";
    case Partitioner::fixed:
      return "static";
  }
  return "?";
}

ThreadLimit::ThreadLimit(int n) {
  if (n > 0) {
    control_ = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                     static_cast<std::size_t>(n));
  }
}
ThreadLimit::~ThreadLimit() = default;

int active_threads() {
  return static_cast<int>(
      tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
}

void prepare_frame(const KernelInfo& kernel, const View& view, const Screen& screen, Frame& frame) {
  if (kernel.space == IndexSpace::rays) frame.rays.reset(view);
  frame.screen.reset(screen.width, screen.height);
  frame.counters = {};
}

void prepare_frame(const KernelInfo& kernel, const KernelInput& in, Frame& frame) {
  prepare_frame(kernel, in.view, in.screen, frame);
  if (kernel.space == IndexSpace::rays && in.params.projection != Projection::first_hit) {
    const bool exact = in.params.projection == Projection::xray &&
                       in.volume.dtype() != DType::f32 && in.params.attenuation == 0.0;
    frame.rays.reset(in.view, static_cast<int>(in.params.projection), exact);
  }
}

void cast(const KernelInfo& kernel, const KernelInput& in, const ParallelOptions& parallel,
          FrameBuffers& buffers, Counters& counters) {
  if (parallel.grain < 1) throw std::invalid_argument("grain must be >= 1");
  check_kernel_projection(kernel, in.params);
  std::int64_t r0, r1, c0, c1;
  if (kernel.space == IndexSpace::rays) {
    r0 = in.view.k1_min();
    r1 = in.view.k1_max() + 1;
    c0 = in.view.k2_min();
    c1 = in.view.k2_max() + 1;
  } else {
    r0 = 0;
    r1 = in.screen.height;
    c0 = 0;
    c1 = in.screen.width;
  }
  if (kernel.whole_frame) {
    counters = {};
    kernel.run(in, Tile{r0, r1, c0, c1}, buffers, counters);
    return;
  }
  using Range = tbb::blocked_range2d<std::int64_t>;
  const Range range(r0, r1, static_cast<std::size_t>(parallel.grain), c0, c1,
                    static_cast<std::size_t>(parallel.grain));
  tbb::enumerable_thread_specific<Counters> per_thread;
  auto body = [&](const Range& r) {
    const Tile tile{r.rows().begin(), r.rows().end(), r.cols().begin(), r.cols().end()};
    kernel.run(in, tile, buffers, per_thread.local());
  };
  switch (parallel.partitioner) {
    case Partitioner::automatic:
      tbb::parallel_for(range, body, tbb::auto_partitioner());
      break;
    case Partitioner::simple:
      tbb::parallel_for(range, body, tbb::simple_partitioner());
      break;
    case Partitioner::fixed:
      tbb::parallel_for(range, body, tbb::static_partitioner());
      break;
  }
  counters = {};
  for (const Counters& c : per_thread) counters += c;
}

namespace {

Vec3 sub(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

// Unit normal facing the viewer from two tangent differences; -u if they are degenerate.
Vec3 facing_normal(const Vec3& da, const Vec3& db, const Vec3& u) {
  Vec3 n = cross(da, db);
  const double len = std::sqrt(dot(n, n));
  if (!(len > 1e-12)) return {-u[0], -u[1], -u[2]};
  for (double& v : n) v /= len;
  if (dot(n, u) > 0) n = {-n[0], -n[1], -n[2]};
  return n;
}

// Unit normal facing the viewer from an (unnormalized) gradient of a field that grows inward.
Vec3 facing_normal_from(const Vec3& g, const Vec3& u) {
  const double len = std::sqrt(dot(g, g));
  Vec3 n{-g[0] / len, -g[1] / len, -g[2] / len};
  if (dot(n, u) > 0) n = {-n[0], -n[1], -n[2]};
  return n;
}

// Tangent along one grid axis by a forward difference, backward at a hole or border; zero if
// neither neighbour has a surface point.
template <class PointAt>
Vec3 tangent(PointAt&& point_at, std::int64_t r, std::int64_t c, std::int64_t dr, std::int64_t dc) {
  Vec3 here{}, there{};
  if (!point_at(r, c, here)) return {0, 0, 0};
  if (point_at(r + dr, c + dc, there)) return sub(there, here);
  if (point_at(r - dr, c - dc, there)) return sub(here, there);
  return {0, 0, 0};
}

void shade_lambert(ScreenImage& s, const Vec3& u) {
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

}  // namespace

Vec3 zbuffer_point(const View& view, std::int64_t k1, std::int64_t k2, std::int64_t hit_x) {
  const IVec3 q = view.voxel_at(k1, k2, hit_x);
  const auto w = static_cast<double>(view.w()), a1 = static_cast<double>(view.a1()),
             a2 = static_cast<double>(view.a2());
  const double len2 = w * w + a1 * a1 + a2 * a2;
  // Parameter s of the point of the real line (s, a1 s / w - k1, a2 s / w - k2) that lies on the
  // hit voxel's plane normal to |d|.
  const double dq = w * static_cast<double>(q[0]) + a1 * static_cast<double>(q[1]) +
                    a2 * static_cast<double>(q[2]);
  const double s = (dq + a1 * static_cast<double>(k1) + a2 * static_cast<double>(k2)) * w / len2;
  const double qn[3] = {s, a1 * s / w - static_cast<double>(k1),
                        a2 * s / w - static_cast<double>(k2)};
  Vec3 p{};
  const auto& ax = view.axes();
  for (int i = 0; i < 3; ++i) {
    const int a = ax[i];
    p[a] = view.signs()[a] > 0 ? qn[i] : static_cast<double>(view.dims()[a] - 1) - qn[i];
  }
  return p;
}

std::array<double, 2> ray_coordinates(const View& view, const Vec3& p) {
  const auto& ax = view.axes();
  const auto& sg = view.signs();
  const Dims& n = view.dims();
  double q[3];
  for (int i = 0; i < 3; ++i) {
    const int a = ax[i];
    q[i] = sg[a] > 0 ? p[a] : static_cast<double>(n[a] - 1) - p[a];
  }
  const double w = static_cast<double>(view.w());
  return {static_cast<double>(view.a1()) * q[0] / w - q[1],
          static_cast<double>(view.a2()) * q[0] / w - q[2]};
}

std::array<std::int64_t, 2> nearest_ray(const View& view, const Vec3& p) {
  const auto& ax = view.axes();
  const auto& sg = view.signs();
  const Dims& n = view.dims();
  double q[3];
  for (int i = 0; i < 3; ++i) {
    const int a = ax[i];
    q[i] = sg[a] > 0 ? p[a] : static_cast<double>(n[a] - 1) - p[a];
  }
  const double w = static_cast<double>(view.w());
  const double k1 = static_cast<double>(view.a1()) * q[0] / w - q[1];
  const double k2 = static_cast<double>(view.a2()) * q[0] / w - q[2];
  return {static_cast<std::int64_t>(std::llround(k1)), static_cast<std::int64_t>(std::llround(k2))};
}

namespace {

// Central-difference gradient of the voxel values at p (one-sided at the borders).
Vec3 volume_gradient(const Volume& v, const IVec3& p) {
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

IVec3 nearest_voxel(const Volume& v, const Vec3& p) {
  IVec3 q{};
  for (int a = 0; a < 3; ++a) {
    q[a] = std::clamp<std::int64_t>(std::llround(p[a]), 0, v.dims()[a] - 1);
  }
  return q;
}

// Normal from a tangent pair, or from the volume gradient (falls back to the tangents where the
// gradient vanishes).
template <class PointAt>
Vec3 estimate_normal(NormalMode mode, PointAt&& point_at, std::int64_t r, std::int64_t c,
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

double elapsed_s(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Grey map of a projection: shade = value / max value over the screen (0 where nothing).
void shade_grey(ScreenImage& s) {
  float top = 0.0f;
  for (float v : s.value) top = std::max(top, v);
  const float scale = top > 0 ? 1.0f / top : 0.0f;
  for (std::size_t i = 0; i < s.value.size(); ++i) s.shade[i] = std::max(0.0f, s.value[i]) * scale;
}

// The projection value of ray slot ri (mip: the maximum; xray: the sum; composite: opacity A).
double projection_value(const RayImage& img, Projection p, std::size_t ri) {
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
void warp_projection(const View& view, const Screen& screen, const RayImage& img, Projection p,
                     Warp warp, ScreenImage& s) {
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

}  // namespace

void finish_screen(const KernelInfo& kernel, const KernelInput& in, Frame& frame,
                   const ImageEffects& effects, StageTimes* times) {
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
      ++g_stage_invocations.warp;
      warp_projection(view, screen, img, in.params.projection, effects.warp, s);
      local.warp_s = elapsed_s(t0);
      local.warp_ran = true;
    } else if (effects.normals != NormalMode::none) {
      ++g_stage_invocations.normals;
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
      ++g_stage_invocations.warp;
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
    ++g_stage_invocations.normals;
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
    ++g_stage_invocations.shade;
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

void complete_params(RenderParams& params, const Volume& volume) {
  if (params.projection != Projection::composite || !params.transfer.points.empty()) return;
  double top = 0;
  with_voxels(volume, [&](const auto* v) {
    for (std::uint64_t i = 0; i < volume.voxel_count(); ++i)
      top = std::max(top, static_cast<double>(v[i]));
  });
  params.transfer = default_transfer_function(top);
}

std::vector<float> ray_projection_values(const RayImage& rays, Projection p) {
  std::vector<float> out(rays.depth.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i] = p == Projection::first_hit ? static_cast<float>(rays.depth[i])
                                        : static_cast<float>(projection_value(rays, p, i));
  }
  return out;
}

std::shared_ptr<const void> prepare_kernel(const KernelInfo& kernel, const Volume& volume,
                                           const View& view, const RenderParams& params) {
  return kernel.prepare ? kernel.prepare(volume, view, params) : nullptr;
}

Frame render_frame(const KernelInfo& kernel, const KernelInput& in, const ParallelOptions& parallel,
                   VisitCounts* visits, const ImageEffects& effects, StageTimes* times) {
  std::shared_ptr<const void> prepared;
  KernelInput input = in;
  if (input.prepared == nullptr && kernel.prepare != nullptr) {
    prepared = prepare_kernel(kernel, in.volume, in.view, in.params);
    input.prepared = prepared.get();
  }
  check_kernel_projection(kernel, input.params);
  Frame frame;
  prepare_frame(kernel, input, frame);
  FrameBuffers buffers{&frame.rays, &frame.screen, visits};
  cast(kernel, input, parallel, buffers, frame.counters);
  finish_screen(kernel, input, frame, effects, times);
  return frame;
}

}  // namespace drc
