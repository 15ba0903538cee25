#include "harness/render.hpp"

#include <cmath>
#include <fmt/format.h>
#include <oneapi/tbb/blocked_range2d.h>
#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/partitioner.h>
#include <stdexcept>

namespace drc {

Partitioner parse_partitioner(const std::string& s) {
  if (s == "auto") return Partitioner::automatic;
  if (s == "simple") return Partitioner::simple;
  if (s == "static") return Partitioner::fixed;
  throw std::invalid_argument(
      fmt::format("unknown partitioner '{}': expected auto, simple or static", s));
}

const char* partitioner_name(Partitioner p) {
  switch (p) {
    case Partitioner::automatic: return "auto";
    case Partitioner::simple: return "simple";
    case Partitioner::fixed: return "static";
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

void cast(const KernelInfo& kernel, const KernelInput& in, const ParallelOptions& parallel,
          FrameBuffers& buffers, Counters& counters) {
  if (parallel.grain < 1) throw std::invalid_argument("grain must be >= 1");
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
  using Range = tbb::blocked_range2d<std::int64_t>;
  const Range range(r0, r1, static_cast<std::size_t>(parallel.grain), c0, c1,
                    static_cast<std::size_t>(parallel.grain));
  tbb::enumerable_thread_specific<Counters> per_thread;
  auto body = [&](const Range& r) {
    const Tile tile{r.rows().begin(), r.rows().end(), r.cols().begin(), r.cols().end()};
    kernel.run(in, tile, buffers, per_thread.local());
  };
  switch (parallel.partitioner) {
    case Partitioner::automatic: tbb::parallel_for(range, body, tbb::auto_partitioner()); break;
    case Partitioner::simple: tbb::parallel_for(range, body, tbb::simple_partitioner()); break;
    case Partitioner::fixed: tbb::parallel_for(range, body, tbb::static_partitioner()); break;
  }
  counters = {};
  for (const Counters& c : per_thread) counters += c;
}

namespace {

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Unit normal facing the viewer from two tangent differences; -u if they are degenerate.
Vec3 facing_normal(const Vec3& da, const Vec3& db, const Vec3& u) {
  Vec3 n = cross(da, db);
  const double len = std::sqrt(dot(n, n));
  if (!(len > 1e-12)) return {-u[0], -u[1], -u[2]};
  for (double& v : n) v /= len;
  if (dot(n, u) > 0) n = {-n[0], -n[1], -n[2]};
  return n;
}

// Tangent along one grid axis by a forward difference, backward at a hole or border; zero if
// neither neighbour has a surface point.
template <class PointAt>
Vec3 tangent(PointAt&& point_at, std::int64_t r, std::int64_t c, std::int64_t dr,
             std::int64_t dc) {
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
  const double qn[3] = {s, a1 * s / w - static_cast<double>(k1), a2 * s / w - static_cast<double>(k2)};
  Vec3 p{};
  const auto& ax = view.axes();
  for (int i = 0; i < 3; ++i) {
    const int a = ax[i];
    p[a] = view.signs()[a] > 0 ? qn[i] : static_cast<double>(view.dims()[a] - 1) - qn[i];
  }
  return p;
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

void finish_screen(const KernelInfo& kernel, const KernelInput& in, Frame& frame) {
  const View& view = in.view;
  const Screen& screen = in.screen;
  ScreenImage& s = frame.screen;
  const Vec3 u = view.unit_direction();
  if (kernel.space == IndexSpace::rays) {
    const RayImage& img = frame.rays;
    auto point_at = [&](std::int64_t r, std::int64_t c, Vec3& out) {
      if (r < 0 || r >= img.rows || c < 0 || c >= img.cols) return false;
      const std::size_t i = static_cast<std::size_t>(r * img.cols + c);
      if (img.depth[i] < 0) return false;
      out = zbuffer_point(view, r + img.k1_min, c + img.k2_min, img.hit_x[i]);
      return true;
    };
    for (int y = 0; y < screen.height; ++y) {
      for (int x = 0; x < screen.width; ++x) {
        const Vec3 p = screen.pixel_center(x, y);
        const auto [k1, k2] = nearest_ray(view, p);
        const std::int64_t r = k1 - img.k1_min, c = k2 - img.k2_min;
        Vec3 hitp{};
        if (!point_at(r, c, hitp)) continue;
        const std::size_t i = s.at(x, y);
        const std::size_t ri = static_cast<std::size_t>(r * img.cols + c);
        const IVec3 voxel = view.denormalize(view.voxel_at(k1, k2, img.hit_x[ri]));
        hitp = {static_cast<double>(voxel[0]), static_cast<double>(voxel[1]),
                static_cast<double>(voxel[2])};
        s.hit[i] = 1;
        s.depth[i] = static_cast<float>(view.continuous_depth(hitp));
        s.value[i] = img.value[ri];
        const Vec3 n =
            facing_normal(tangent(point_at, r, c, 1, 0), tangent(point_at, r, c, 0, 1), u);
        for (int a = 0; a < 3; ++a) s.normal[3 * i + a] = static_cast<float>(n[a]);
      }
    }
  } else if (!kernel.computes_normals) {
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
        const Vec3 n = facing_normal(tangent(point_at, y, x, 0, 1), tangent(point_at, y, x, 1, 0), u);
        for (int a = 0; a < 3; ++a) s.normal[3 * i + a] = static_cast<float>(n[a]);
      }
    }
  }
  shade_lambert(s, u);
}

std::shared_ptr<const void> prepare_kernel(const KernelInfo& kernel, const Volume& volume,
                                           const View& view, const RenderParams& params) {
  return kernel.prepare ? kernel.prepare(volume, view, params) : nullptr;
}

Frame render_frame(const KernelInfo& kernel, const KernelInput& in, const ParallelOptions& parallel,
                   VisitCounts* visits) {
  std::shared_ptr<const void> prepared;
  KernelInput input = in;
  if (input.prepared == nullptr && kernel.prepare != nullptr) {
    prepared = prepare_kernel(kernel, in.volume, in.view, in.params);
    input.prepared = prepared.get();
  }
  Frame frame;
  prepare_frame(kernel, input.view, input.screen, frame);
  FrameBuffers buffers{&frame.rays, &frame.screen, visits};
  cast(kernel, input, parallel, buffers, frame.counters);
  finish_screen(kernel, input, frame);
  return frame;
}

}  // namespace drc
