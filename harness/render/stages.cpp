#include "harness/render/stages.hpp"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_reduce.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "harness/render/ray_geometry.hpp"

namespace drc {

namespace {

// One grid row of surface points (z-buffer points of rays, or hit points of pixels).
struct PointRow {
  std::vector<Vec3> p;
  std::vector<std::uint8_t> ok;  // the ray or pixel has a surface point
  void size(std::int64_t n) {
    p.resize(static_cast<std::size_t>(n));
    ok.resize(static_cast<std::size_t>(n));
  }
};

// Per-thread rows: three point rows for the normals, and the nearest rays of a screen row.
struct ThreadRows {
  PointRow rows[3];
  std::vector<double> tangent[6];  // the two tangents of one row's cells, for facing_normals
  std::vector<float> normal[3];    // one row's normals (pixel grids)
  std::vector<std::int32_t> slot;  // one screen row's nearest rays
  std::vector<float> depth;        // one ray row's depths (the payload packs them)
};

}  // namespace

// Per-ray payload of a first-hit ray image, one slot per ray plus a sentinel slot (the last) that
// holds a miss, so the nearest warp gathers without a test: slots outside the rectangle read it.
struct RayPayload {
  std::vector<float> nx, ny, nz;  // unit normal (0 where the ray misses or normals did not run)
  // Per ray the continuous depth of the hit voxel (-1: a miss) in the low 32 bits and the hit
  // voxel's value (0: a miss) in the high 32 bits, as float bits: the warp gathers both with one
  // 64-bit load. The depth is also the hit: a hit's point lies in the volume's bounding box,
  // whose sphere is the depth's origin, so its depth is at least 0 less rounding; `hits(d)` tells
  // them apart without a gather of its own.
  std::vector<std::uint64_t> depth_value;
  static std::uint64_t pack(float depth, float value) {
    return std::uint64_t{std::bit_cast<std::uint32_t>(depth)} |
           std::uint64_t{std::bit_cast<std::uint32_t>(value)} << 32;
  }
  static float depth_of(std::uint64_t dv) {
    return std::bit_cast<float>(static_cast<std::uint32_t>(dv));
  }
  static float value_of(std::uint64_t dv) {
    return std::bit_cast<float>(static_cast<std::uint32_t>(dv >> 32));
  }
  static bool hits(float d) { return d > -0.5f; }
  void size(std::size_t rays) {
    for (auto* v : {&nx, &ny, &nz}) v->resize(rays + 1);
    depth_value.resize(rays + 1);
  }
};

struct StageBuffers::Impl {
  HitPoints points;
  RayPayload ray;
  tbb::enumerable_thread_specific<ThreadRows> rows;
  std::atomic<std::uint64_t> fallbacks{0};
  // The rays that hold every hit of the last first-hit payload (empty: no hit), its only rays
  // written. The nearest warp maps and gathers only the pixels near them, from their slots.
  RayWindow hits{0, -1, 0, -1};
  // The screen normals the last pass left at zero (its buffer's address and size; none: null): a
  // nearest first-hit warp without normals then writes no normals, 12 of a pixel's 25 bytes of
  // stores, where it would write zeros over zeros. Every pass that may leave a normal non-zero
  // (or a screen written by anyone else: another buffer) forgets it.
  const float* zero_normals = nullptr;
  std::size_t zero_normals_size = 0;
  // The screen of the last nearest first-hit warp (its hit buffer's address and size; none: null)
  // and, per row, the pixels [first, second) it gathered there: it wrote every other pixel of the
  // row as a miss. A miss has the same bits whatever the effects (hit 0, depth -1, value 0, shade
  // 0, normal 0), so the next such warp into the same screen writes again only the misses among
  // the pixels gathered before. Every other pass forgets it (as zero_normals).
  const std::uint8_t* miss_screen = nullptr;
  std::size_t miss_screen_size = 0;
  std::vector<std::pair<int, int>> gathered;
};

StageBuffers::StageBuffers() = default;
StageBuffers::~StageBuffers() = default;
StageBuffers::StageBuffers(const StageBuffers&) {}
StageBuffers& StageBuffers::operator=(const StageBuffers&) {
  return *this;
}
StageBuffers::StageBuffers(StageBuffers&&) noexcept = default;
StageBuffers& StageBuffers::operator=(StageBuffers&&) noexcept = default;
StageBuffers::Impl& StageBuffers::impl() {
  if (!impl_) impl_ = std::make_unique<Impl>();
  return *impl_;
}
std::uint64_t StageBuffers::nearest_fallbacks() const {
  return impl_ ? impl_->fallbacks.load() : 0;
}

namespace {

constexpr std::size_t kRowGrain = 8;  // screen or ray-grid rows per task
// Rays per chunk of a payload row whose voxel depths are skipped when none of them hits.
constexpr std::size_t kMissChunk = 64;
const std::uint64_t kMiss = RayPayload::pack(-1.0f, 0.0f);

Vec3 sub(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

// Unit normal facing the viewer from an (unnormalized) gradient of a field that grows inward.
Vec3 facing_normal_from(const Vec3& g, const Vec3& u) {
  const double len = std::sqrt(dot(g, g));
  Vec3 n{-g[0] / len, -g[1] / len, -g[2] / len};
  if (dot(n, u) > 0) n = {-n[0], -n[1], -n[2]};
  return n;
}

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

// The world gradient of a grid gradient: d/dworld_a = d/dgrid_a / spacing_a (unchanged, bit for
// bit, with unit spacing).
Vec3 world_gradient(const View& view, Vec3 g) {
  if (view.unit_spacing()) return g;
  for (int a = 0; a < 3; ++a) g[a] /= view.spacing()[a];
  return g;
}

IVec3 nearest_voxel(const Volume& v, const Vec3& p) {
  IVec3 q{};
  for (int a = 0; a < 3; ++a) {
    q[a] = std::clamp<std::int64_t>(std::llround(p[a]), 0, v.dims()[a] - 1);
  }
  return q;
}

float lambert_shade(const float* n, const Vec3& u) {
  const double lambert = -(n[0] * u[0] + n[1] * u[1] + n[2] * u[2]);
  return static_cast<float>(0.12 + 0.88 * std::max(0.0, lambert));
}

double elapsed_s(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// --- Normals over a grid of surface points ---------------------------------------------------

// Tangent across rows (prev, next) or along the row (c - 1, c + 1): a forward difference,
// backward at a hole or border, zero if neither neighbour has a point; `central` takes the
// central difference where both have one.
Vec3 tangent_across(const PointRow& prev, const PointRow& cur, const PointRow& next, std::size_t c,
                    bool central) {
  if (central && next.ok[c] && prev.ok[c]) return sub(next.p[c], prev.p[c]);
  if (next.ok[c]) return sub(next.p[c], cur.p[c]);
  if (prev.ok[c]) return sub(cur.p[c], prev.p[c]);
  return {0, 0, 0};
}
Vec3 tangent_along(const PointRow& cur, std::size_t c, std::size_t cols, bool central) {
  const bool right = c + 1 < cols && cur.ok[c + 1], left = c > 0 && cur.ok[c - 1];
  if (central && right && left) return sub(cur.p[c + 1], cur.p[c - 1]);
  if (right) return sub(cur.p[c + 1], cur.p[c]);
  if (left) return sub(cur.p[c], cur.p[c - 1]);
  return {0, 0, 0};
}

// The normals of a grid (rows x cols) of surface points, in parallel over blocks of rows: each
// block fills its rows' points once (with one row of halo either side) and differentiates them.
// `fill(r, row)` fills row r's points; `gradient(r, c, point, g)` gives the volume gradient
// (gradient mode); `store(r, c, hit, n)` receives each cell (n only where hit). `rows_first`: the
// tangent pair is (across rows, along the row), else (along, across).
// facing_normal over n cells at once, branch-free so that it vectorizes: the same operations in the
// same order on every cell (a degenerate cell divides by 1 and is replaced by -u afterwards, so no
// lane traps under feenableexcept).
// (harness/CMakeLists.txt builds this file with -fno-math-errno: a sqrt that may set errno keeps
// the loop scalar; the result is the same correctly rounded sqrt.)
void facing_normals(std::size_t n, const double* ax, const double* ay, const double* az,
                    const double* bx, const double* by, const double* bz, const Vec3& u, float* ox,
                    float* oy, float* oz) {
  const double u0 = u[0], u1 = u[1], u2 = u[2];
  for (std::size_t c = 0; c < n; ++c) {
    double n0 = ay[c] * bz[c] - az[c] * by[c];
    double n1 = az[c] * bx[c] - ax[c] * bz[c];
    double n2 = ax[c] * by[c] - ay[c] * bx[c];
    const double len = std::sqrt(n0 * n0 + n1 * n1 + n2 * n2);
    const bool degenerate = !(len > 1e-12);
    const double l = degenerate ? 1.0 : len;
    n0 /= l;
    n1 /= l;
    n2 /= l;
    const bool away = n0 * u0 + n1 * u1 + n2 * u2 > 0;
    n0 = degenerate ? -u0 : (away ? -n0 : n0);
    n1 = degenerate ? -u1 : (away ? -n1 : n1);
    n2 = degenerate ? -u2 : (away ? -n2 : n2);
    ox[c] = static_cast<float>(n0);
    oy[c] = static_cast<float>(n1);
    oz[c] = static_cast<float>(n2);
  }
}

template <class Fill, class Gradient, class Store>
void grid_normals(std::int64_t rows, std::int64_t cols, NormalMode mode, bool rows_first,
                  const Vec3& u, tbb::enumerable_thread_specific<ThreadRows>& scratch, Fill&& fill,
                  Gradient&& gradient, Store&& store) {
  const bool central = mode == NormalMode::zbuffer_central;
  const auto ncols = static_cast<std::size_t>(cols);
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, rows, kRowGrain), [&](const auto& range) {
    ThreadRows& t = scratch.local();
    for (PointRow& row : t.rows) row.size(cols);
    for (auto& v : t.tangent) v.resize(ncols);
    for (auto& v : t.normal) v.resize(ncols);
    PointRow* prev = &t.rows[0];
    PointRow* cur = &t.rows[1];
    PointRow* next = &t.rows[2];
    auto load = [&](std::int64_t r, PointRow& row) {
      if (r < 0 || r >= rows) {
        std::fill(row.ok.begin(), row.ok.end(), std::uint8_t{0});
      } else {
        fill(r, row);
      }
    };
    load(range.begin() - 1, *prev);
    load(range.begin(), *cur);
    load(range.begin() + 1, *next);
    // The first tangent of facing_normal's pair, then the second.
    double* a[3] = {t.tangent[0].data(), t.tangent[1].data(), t.tangent[2].data()};
    double* b[3] = {t.tangent[3].data(), t.tangent[4].data(), t.tangent[5].data()};
    for (std::int64_t r = range.begin(); r < range.end(); ++r) {
      for (std::size_t c = 0; c < ncols; ++c) {
        Vec3 across{0, 0, 0}, along{0, 0, 0};
        if (cur->ok[c]) {
          across = tangent_across(*prev, *cur, *next, c, central);
          along = tangent_along(*cur, c, ncols, central);
        }
        const Vec3& first = rows_first ? across : along;
        const Vec3& second = rows_first ? along : across;
        for (int k = 0; k < 3; ++k) {
          a[k][c] = first[k];
          b[k][c] = second[k];
        }
      }
      store(r, a, b, t);
      if (mode == NormalMode::gradient) {
        // Where the volume gradient does not vanish it replaces the tangents' normal.
        for (std::size_t c = 0; c < ncols; ++c) {
          if (!cur->ok[c]) continue;
          Vec3 g{};
          gradient(r, c, cur->p[c], g);
          if (dot(g, g) > 0) store.one(r, c, facing_normal_from(g, u));
        }
      }
      store.done(r);
      std::swap(prev, cur);
      std::swap(cur, next);
      if (r + 1 < range.end()) load(r + 2, *next);
    }
  });
}

// Per-ray normals of a first-hit ray image into the ray payload (0 where a ray misses).
void ray_normals(const KernelInput& in, const RayImage& img, NormalMode mode,
                 StageBuffers::Impl& b) {
  const HitPoints& points = b.points;
  const Vec3 u = in.view.world_direction();  // normals and shading are world quantities
  RayPayload& out = b.ray;
  out.size(img.depth.size());
  auto fill = [&](std::int64_t r, PointRow& row) {
    const std::int64_t k1 = r + img.k1_min;
    const std::size_t base = static_cast<std::size_t>(r * img.cols);
    for (std::int64_t c = 0; c < img.cols; ++c) {
      const std::size_t i = base + static_cast<std::size_t>(c);
      const bool hit = img.depth[i] >= 0;
      row.ok[static_cast<std::size_t>(c)] = hit;
      if (hit)
        row.p[static_cast<std::size_t>(c)] =
            in.view.to_world(points.point(k1, c + img.k2_min, img.hit_x[i]));
    }
  };
  auto gradient = [&](std::int64_t r, std::size_t c, const Vec3&, Vec3& g) {
    const std::size_t i = static_cast<std::size_t>(r * img.cols) + c;
    g = world_gradient(
        in.view, volume_gradient(in.volume, points.voxel(r + img.k1_min,
                                                         static_cast<std::int64_t>(c) + img.k2_min,
                                                         img.hit_x[i])));
  };
  struct Store {
    const RayImage& img;
    RayPayload& out;
    const Vec3& u;
    void operator()(std::int64_t r, double* const a[3], double* const b[3], ThreadRows&) const {
      const std::size_t base = static_cast<std::size_t>(r * img.cols),
                        n = static_cast<std::size_t>(img.cols);
      float *ox = out.nx.data() + base, *oy = out.ny.data() + base, *oz = out.nz.data() + base;
      facing_normals(n, a[0], a[1], a[2], b[0], b[1], b[2], u, ox, oy, oz);
      const std::int32_t* depth = img.depth.data() + base;
      for (std::size_t c = 0; c < n; ++c) {
        const bool hit = depth[c] >= 0;
        ox[c] = hit ? ox[c] : 0.0f;
        oy[c] = hit ? oy[c] : 0.0f;
        oz[c] = hit ? oz[c] : 0.0f;
      }
    }
    void one(std::int64_t r, std::size_t c, const Vec3& n) const {
      const std::size_t i = static_cast<std::size_t>(r * img.cols) + c;
      out.nx[i] = static_cast<float>(n[0]);
      out.ny[i] = static_cast<float>(n[1]);
      out.nz[i] = static_cast<float>(n[2]);
    }
    void done(std::int64_t) const {}
  } store{img, out, u};
  grid_normals(img.rows, img.cols, mode, true, u, b.rows, fill, gradient, store);
}

// Normals of a pixel-space kernel's screen from its depth (and Lambert shading if `lambert`).
void pixel_normals(const KernelInput& in, ScreenImage& s, NormalMode mode, bool lambert,
                   StageBuffers::Impl& b) {
  const Vec3 u = in.view.world_direction();  // normals and shading are world quantities
  const Screen& screen = in.screen;
  auto fill = [&](std::int64_t y, PointRow& row) {
    for (int x = 0; x < s.width; ++x) {
      const std::size_t i = s.at(x, static_cast<int>(y));
      row.ok[static_cast<std::size_t>(x)] = s.hit[i];
      if (!s.hit[i]) continue;
      const Vec3 p = screen.world_center(static_cast<double>(x), static_cast<double>(y));
      Vec3& out = row.p[static_cast<std::size_t>(x)];
      for (int a = 0; a < 3; ++a) out[a] = p[a] + s.depth[i] * u[a];
    }
  };
  auto gradient = [&](std::int64_t, std::size_t, const Vec3& p, Vec3& g) {
    g = world_gradient(in.view,
                       volume_gradient(in.volume, nearest_voxel(in.volume, in.view.to_grid(p))));
  };
  struct Store {
    ScreenImage& s;
    const Vec3& u;
    bool lambert;
    void operator()(std::int64_t y, double* const a[3], double* const b[3], ThreadRows& t) const {
      const auto w = static_cast<std::size_t>(s.width);
      float *nx = t.normal[0].data(), *ny = t.normal[1].data(), *nz = t.normal[2].data();
      facing_normals(w, a[0], a[1], a[2], b[0], b[1], b[2], u, nx, ny, nz);
      const std::size_t base = static_cast<std::size_t>(y) * w;
      for (std::size_t x = 0; x < w; ++x) {
        if (!s.hit[base + x]) continue;  // a miss keeps what the kernel wrote
        float* o = &s.normal[3 * (base + x)];
        o[0] = nx[x];
        o[1] = ny[x];
        o[2] = nz[x];
      }
    }
    void one(std::int64_t y, std::size_t x, const Vec3& n) const {
      float* o =
          &s.normal[3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(s.width) + x)];
      for (int k = 0; k < 3; ++k) o[k] = static_cast<float>(n[k]);
    }
    void done(std::int64_t y) const {
      if (!lambert) return;
      const auto w = static_cast<std::size_t>(s.width);
      for (std::size_t i = static_cast<std::size_t>(y) * w, end = i + w; i < end; ++i)
        s.shade[i] = s.hit[i] ? lambert_shade(&s.normal[3 * i], u) : 0.0f;
    }
  } store{s, u, lambert};
  grid_normals(s.height, s.width, mode, false, u, b.rows, fill, gradient, store);
}

// --- The warp: one traversal of the screen, two payloads --------------------------------------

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

void clear_pixel(ScreenImage& s, std::size_t i) {
  s.hit[i] = 0;
  s.depth[i] = -1.0f;
  s.value[i] = 0.0f;
  s.shade[i] = 0.0f;
  for (int a = 0; a < 3; ++a) s.normal[3 * i + a] = 0.0f;
}

// Rays [c0, c1) of a payload row: a hit is a ray with a discrete depth.
void pack_row(std::size_t c0, std::size_t c1, const std::int32_t* __restrict ray_depth,
              const float* __restrict depth, const float* __restrict value,
              std::uint64_t* __restrict out_dv) {
  for (std::size_t c = c0; c < c1; ++c) {
    const bool h = ray_depth[c] >= 0;
    out_dv[c] = RayPayload::pack(h ? depth[c] : -1.0f, h ? value[c] : 0.0f);
  }
}

// Whether any of the rays [c0, c1) of a row hits, as a max of their discrete depths (a bool |=
// reduction stays scalar).
bool chunk_hits(const std::int32_t* ray_depth, std::size_t c0, std::size_t c1) {
  std::int32_t deepest = -1;
  for (std::size_t c = c0; c < c1; ++c) deepest = std::max(deepest, ray_depth[c]);
  return deepest >= 0;
}

// The rays holding every hit of a first-hit ray image, in parallel over rows: per chunk of
// kMissChunk rays chunk_hits, and where a chunk hits beyond the window so far, its first or last
// hit. Rows and columns of the rectangle here; empty: r_lo > r_hi.
RayWindow hit_window(const RayImage& img) {
  constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::max();
  const RayWindow none{kNone, -1, kNone, -1};
  const RayWindow w = tbb::parallel_reduce(
      tbb::blocked_range<std::int64_t>(0, img.rows, kRowGrain), none,
      [&](const auto& range, RayWindow t) {
        const auto cols = static_cast<std::size_t>(img.cols);
        for (std::int64_t r = range.begin(); r < range.end(); ++r) {
          const std::int32_t* ray_depth = img.depth.data() + static_cast<std::size_t>(r) * cols;
          for (std::size_t c0 = 0; c0 < cols; c0 += kMissChunk) {
            const std::size_t c1 = std::min(cols, c0 + kMissChunk);
            if (!chunk_hits(ray_depth, c0, c1)) continue;
            t.k1_lo = std::min(t.k1_lo, r);
            t.k1_hi = std::max(t.k1_hi, r);
            if (static_cast<std::int64_t>(c0) < t.k2_lo) {
              std::size_t c = c0;
              while (ray_depth[c] < 0) ++c;
              t.k2_lo = std::min(t.k2_lo, static_cast<std::int64_t>(c));
            }
            if (static_cast<std::int64_t>(c1) - 1 > t.k2_hi) {
              std::size_t c = c1 - 1;
              while (ray_depth[c] < 0) --c;
              t.k2_hi = std::max(t.k2_hi, static_cast<std::int64_t>(c));
            }
          }
        }
        return t;
      },
      [](const RayWindow& x, const RayWindow& y) {
        return RayWindow{std::min(x.k1_lo, y.k1_lo), std::max(x.k1_hi, y.k1_hi),
                         std::min(x.k2_lo, y.k2_lo), std::max(x.k2_hi, y.k2_hi)};
      });
  if (w.k1_hi < 0) return {0, -1, 0, -1};
  return {w.k1_lo + img.k1_min, w.k1_hi + img.k1_min, w.k2_lo + img.k2_min, w.k2_hi + img.k2_min};
}

// The per-ray part of a first-hit payload: depth, value and hit of the rays in b.hits, the
// window of the hits (normals: ray_normals), and the sentinel slot, in parallel over ray rows.
// The nearest warp reads no other ray's (its slots are the window's), so the rest is not
// written.
void fill_ray_payload(const RayImage& img, StageBuffers::Impl& b, bool entry) {
  RayPayload& out = b.ray;
  const HitPoints& points = b.points;
  const std::size_t n = img.depth.size();
  out.size(n);
  b.hits = hit_window(img);
  out.depth_value[n] = RayPayload::pack(-1.0f, 0.0f);
  out.nx[n] = out.ny[n] = out.nz[n] = 0.0f;
  if (b.hits.k1_lo > b.hits.k1_hi) return;
  const std::int64_t r_lo = b.hits.k1_lo - img.k1_min, r_hi = b.hits.k1_hi - img.k1_min;
  const auto c_lo = static_cast<std::size_t>(b.hits.k2_lo - img.k2_min),
             c_hi = static_cast<std::size_t>(b.hits.k2_hi - img.k2_min);
  tbb::parallel_for(
      tbb::blocked_range<std::int64_t>(r_lo, r_hi + 1, kRowGrain), [&](const auto& range) {
        for (std::int64_t r = range.begin(); r < range.end(); ++r) {
          const std::int64_t k1 = r + img.k1_min;
          const std::size_t base = static_cast<std::size_t>(r * img.cols);
          const auto cols = static_cast<std::size_t>(img.cols);
          const std::int32_t* __restrict hit_x = img.hit_x.data() + base;
          const std::int32_t* __restrict ray_depth = img.depth.data() + base;
          const float* __restrict value = img.value.data() + base;
          ThreadRows& t = b.rows.local();
          t.depth.resize(cols);
          float* __restrict depth = t.depth.data();
          std::uint64_t* __restrict out_dv = out.depth_value.data() + base;
          if (entry) {
            for (std::size_t c = c_lo; c <= c_hi; ++c) {
              const auto k2 = static_cast<std::int64_t>(c) + img.k2_min;
              depth[c] =
                  hit_x[c] < 0 ? -1.0f : static_cast<float>(points.entry_depth(k1, k2, hit_x[c]));
            }
            pack_row(c_lo, c_hi + 1, ray_depth, depth, value, out_dv);
            continue;
          }
          // Voxel depths in chunks of kMissChunk rays: a chunk without a hit (most of a ray
          // rectangle's corners: its rays miss the object or the volume) is written as misses
          // without its depths.
          for (std::size_t c0 = c_lo; c0 <= c_hi; c0 += kMissChunk) {
            const std::size_t c1 = std::min(c_hi + 1, c0 + kMissChunk);
            if (!chunk_hits(ray_depth, c0, c1)) {
              for (std::size_t c = c0; c < c1; ++c) out_dv[c] = kMiss;
              continue;
            }
            points.voxel_depth_row(k1, img.k2_min + static_cast<std::int64_t>(c0), c1 - c0,
                                   hit_x + c0, depth + c0);
            pack_row(c0, c1, ray_depth, depth, value, out_dv);
          }
        }
      });
}

// One screen row of the nearest warp of a first-hit image: a gather of each pixel's ray payload
// (the sentinel for pixels outside the rectangle), with the Lambert shade of the gathered normal.
// Without normals it writes zero normals, or none where the row holds zeros already
// (kWriteNormals false). The row loop takes every buffer as a restrict-qualified parameter (each
// is its own vector), so that it vectorizes into gathers.
template <bool kNormals, bool kLambert, bool kWriteNormals = true>
void gather_row(std::size_t width, const std::int32_t* __restrict slot, std::int32_t sentinel,
                const std::uint64_t* __restrict p_dv, const float* __restrict p_nx,
                const float* __restrict p_ny, const float* __restrict p_nz, double u0, double u1,
                double u2, std::uint8_t* __restrict hit, float* __restrict depth,
                float* __restrict value, float* __restrict shade, float* __restrict normal) {
  for (std::size_t x = 0; x < width; ++x) {
    const std::int32_t sx = slot[x];
    const std::int32_t si = sx < 0 ? sentinel : sx;
    const std::uint64_t dv = p_dv[si];
    const float d = RayPayload::depth_of(dv);
    const bool h = RayPayload::hits(d);
    hit[x] = h ? 1 : 0;
    depth[x] = d;
    value[x] = RayPayload::value_of(dv);
    const float n0 = kNormals ? p_nx[si] : 0.0f, n1 = kNormals ? p_ny[si] : 0.0f,
                n2 = kNormals ? p_nz[si] : 0.0f;
    if (kNormals || kWriteNormals) {
      normal[3 * x] = n0;
      normal[3 * x + 1] = n1;
      normal[3 * x + 2] = n2;
    }
    if (kLambert) {
      const double lambert = -(n0 * u0 + n1 * u1 + n2 * u2);
      const float lit = static_cast<float>(0.12 + 0.88 * (0.0 < lambert ? lambert : 0.0));
      shade[x] = h ? lit : 0.0f;
    } else {
      shade[x] = h ? 1.0f : 0.0f;  // the hit mask
    }
  }
}

// Pixels [i, i + width) of the screen, from their slots.
template <bool kNormals, bool kLambert, bool kWriteNormals = true>
void gather_first_hit(const RayPayload& p, const std::int32_t* slot, std::size_t width,
                      std::size_t sentinel, const Vec3& u, ScreenImage& s, std::size_t i) {
  gather_row<kNormals, kLambert, kWriteNormals>(
      width, slot, static_cast<std::int32_t>(sentinel), p.depth_value.data(), p.nx.data(),
      p.ny.data(), p.nz.data(), u[0], u[1], u[2], s.hit.data() + i, s.depth.data() + i,
      s.value.data() + i, s.shade.data() + i, s.normal.data() + 3 * i);
}

// First hit: depth, value, the ray's normal (if the normals ran) and the hit mask or the Lambert
// shade. Bilinear: weights over the hitting rays among the four; a pixel hits if they hold at least
// half the weight, its normal is the normalized weighted sum (-u where that vanishes).
struct FirstHitPayload {
  const RayImage& img;
  const HitPoints& points;
  const RayPayload& ray;
  bool normals;  // the normals ran
  bool lambert;
  bool entry;         // ImageEffects::fr_depth == entry
  bool zero_normals;  // the screen's normals are all zero already (and stay so: normals off)
  Vec3 u;
  ScreenImage& s;
  StageBuffers::Impl& b;  // the payload's hit rectangle, the rows gathered before
  bool known_misses;      // b.gathered holds the last nearest warp's rows of this screen

  /// The pixels of row y that may hit: those near the rays of the hit rectangle.
  std::pair<int, int> pixels_that_may_hit(const PixelRayMap& map, int y) const {
    if (b.hits.k1_lo > b.hits.k1_hi) return {0, 0};
    return map.pixels_near(y, b.hits);
  }
  /// The rays whose payload the nearest warp reads.
  RayWindow window() const { return b.hits; }
  /// Pixels [x0, x1) of the row from `row`, from their slots (slot[x]).
  void nearest_row(std::size_t row, int x0, int x1, const std::int32_t* slot) const {
    if (x0 >= x1) return;
    const std::size_t sentinel = img.depth.size(), i = row + static_cast<std::size_t>(x0);
    const auto n = static_cast<std::size_t>(x1 - x0);
    const std::int32_t* sl = slot + x0;
    if (normals && lambert) return gather_first_hit<true, true>(ray, sl, n, sentinel, u, s, i);
    if (normals) return gather_first_hit<true, false>(ray, sl, n, sentinel, u, s, i);
    if (lambert && zero_normals)
      return gather_first_hit<false, true, false>(ray, sl, n, sentinel, u, s, i);
    if (lambert) return gather_first_hit<false, true>(ray, sl, n, sentinel, u, s, i);
    if (zero_normals) return gather_first_hit<false, false, false>(ray, sl, n, sentinel, u, s, i);
    gather_first_hit<false, false>(ray, sl, n, sentinel, u, s, i);
  }
  /// The pixels of row y (from `row`) outside [x0, x1), which miss, unless they were misses of
  /// the last nearest warp into this screen already.
  void misses(int y, std::size_t row, int x0, int x1) const {
    std::pair<int, int>& before = b.gathered[static_cast<std::size_t>(y)];
    const int b0 = known_misses ? before.first : 0, b1 = known_misses ? before.second : s.width;
    if (x0 < x1) {
      miss_range(row, b0, std::min(x0, b1));
      miss_range(row, std::max(x1, b0), b1);
      before = {x0, x1};
    } else {
      miss_range(row, b0, b1);
      before = {0, 0};
    }
  }
  /// Pixels [x0, x1) of the row from `row`, which miss: what a gather of a miss writes.
  void miss_range(std::size_t row, int x0, int x1) const {
    if (x0 >= x1) return;
    const std::size_t i0 = row + static_cast<std::size_t>(x0),
                      i1 = row + static_cast<std::size_t>(x1);
    std::fill(s.hit.begin() + i0, s.hit.begin() + i1, std::uint8_t{0});
    std::fill(s.depth.begin() + i0, s.depth.begin() + i1, -1.0f);
    std::fill(s.value.begin() + i0, s.value.begin() + i1, 0.0f);
    std::fill(s.shade.begin() + i0, s.shade.begin() + i1, 0.0f);
    if (normals || !zero_normals)
      std::fill(s.normal.begin() + 3 * i0, s.normal.begin() + 3 * i1, 0.0f);
  }
  void bilinear(std::size_t i, const std::int64_t slot[4], const std::int64_t k1[4],
                const std::int64_t k2[4], const double wt[4]) const {
    double wsum = 0, depth = 0, value = 0;
    Vec3 n{0, 0, 0};
    for (int j = 0; j < 4; ++j) {
      if (slot[j] < 0 || img.depth[static_cast<std::size_t>(slot[j])] < 0) continue;
      const auto ri = static_cast<std::size_t>(slot[j]);
      wsum += wt[j];
      depth += wt[j] * (entry ? points.entry_depth(k1[j], k2[j], img.hit_x[ri])
                              : points.voxel_depth(k1[j], k2[j], img.hit_x[ri]));
      value += wt[j] * img.value[ri];
      if (normals) {
        n[0] += wt[j] * ray.nx[ri];
        n[1] += wt[j] * ray.ny[ri];
        n[2] += wt[j] * ray.nz[ri];
      }
    }
    if (wsum < 0.5) {
      clear_pixel(s, i);
      return;
    }
    s.hit[i] = 1;
    s.depth[i] = static_cast<float>(depth / wsum);
    s.value[i] = static_cast<float>(value / wsum);
    const double len = std::sqrt(dot(n, n));
    const Vec3 nn = len > 0 ? Vec3{n[0] / len, n[1] / len, n[2] / len} : Vec3{-u[0], -u[1], -u[2]};
    float* o = &s.normal[3 * i];
    for (int a = 0; a < 3; ++a) o[a] = static_cast<float>(nn[a]);
    s.shade[i] = lambert ? lambert_shade(o, u) : 1.0f;
  }
};

// mip, xray, composite: the projection value (and colour); rays outside the rectangle or missing
// the volume count as 0, so the bilinear image is continuous. hit = value > 0; shade = the hit
// mask (alpha for composite).
struct ProjectionPayload {
  const RayImage& img;
  Projection projection;
  ScreenImage& s;

  void write(std::size_t i, double value, const double rgb[3]) const {
    const bool colour = projection == Projection::composite;
    s.hit[i] = value > 0 ? 1 : 0;
    s.depth[i] = -1.0f;
    s.value[i] = static_cast<float>(value);
    s.shade[i] = colour ? static_cast<float>(value) : (value > 0 ? 1.0f : 0.0f);
    for (int a = 0; a < 3; ++a) s.normal[3 * i + a] = 0.0f;
    if (colour) {
      for (int a = 0; a < 3; ++a)
        s.rgb[3 * i + a] = static_cast<float>(std::clamp(rgb[a], 0.0, 1.0));
    }
  }
  std::pair<int, int> pixels_that_may_hit(const PixelRayMap&, int) const { return {0, s.width}; }
  RayWindow window() const { return whole_window(img); }
  void nearest_row(std::size_t row, int x0, int x1, const std::int32_t* slot) const {
    for (int x = x0; x < x1; ++x) nearest(row + static_cast<std::size_t>(x), slot[x]);
  }
  void misses(int, std::size_t, int, int) const {}
  void nearest(std::size_t i, std::int64_t slot) const {
    double rgb[3] = {0, 0, 0};
    if (slot < 0) {
      write(i, 0.0, rgb);
      return;
    }
    const auto ri = static_cast<std::size_t>(slot);
    if (projection == Projection::composite) {
      for (int a = 0; a < 3; ++a) rgb[a] = img.rgba[4 * ri + a];
    }
    write(i, projection_value(img, projection, ri), rgb);
  }
  void bilinear(std::size_t i, const std::int64_t slot[4], const std::int64_t*, const std::int64_t*,
                const double wt[4]) const {
    double value = 0, rgb[3] = {0, 0, 0};
    for (int j = 0; j < 4; ++j) {
      if (slot[j] < 0) continue;
      const auto ri = static_cast<std::size_t>(slot[j]);
      value += wt[j] * projection_value(img, projection, ri);
      if (projection == Projection::composite) {
        for (int a = 0; a < 3; ++a) rgb[a] += wt[j] * img.rgba[4 * ri + a];
      }
    }
    write(i, value, rgb);
  }
};

// The geometric correction: every pixel of the screen gets its payload from the nearest ray or
// from the four rays around its ray coordinates, in parallel over screen rows.
template <class Payload>
void warp(const View& view, const Screen& screen, const RayImage& img, Warp mode,
          const Payload& payload, StageBuffers::Impl& b) {
  const PixelRayMap map(view, screen);
  const int width = screen.width;
  const std::int64_t rows = img.rows, cols = img.cols;
  auto slot_of = [&](std::int64_t k1, std::int64_t k2) -> std::int64_t {
    const std::int64_t r = k1 - img.k1_min, c = k2 - img.k2_min;
    return (r >= 0 && r < rows && c >= 0 && c < cols) ? r * cols + c : -1;
  };
  b.fallbacks = 0;
  tbb::parallel_for(tbb::blocked_range<int>(0, screen.height, kRowGrain), [&](const auto& range) {
    ThreadRows& t = b.rows.local();
    const auto w = static_cast<std::size_t>(width);
    t.slot.resize(w);
    for (int y = range.begin(); y < range.end(); ++y) {
      const std::size_t row = static_cast<std::size_t>(y) * w;
      if (mode == Warp::nearest) {
        // Only the pixels that may hit are mapped and gathered; the others are misses.
        const auto [x0, x1] = payload.pixels_that_may_hit(map, y);
        if (x0 < x1) {
          const int redone = map.nearest_slots(y, img, t.slot.data(), x0, x1, payload.window());
          if (redone > 0) b.fallbacks += static_cast<std::uint64_t>(redone);
          payload.nearest_row(row, x0, x1, t.slot.data());
        }
        payload.misses(y, row, x0, x1);
        continue;
      }
      for (int x = 0; x < width; ++x) {
        const double k1f = map.k1(x, y), k2f = map.k2(x, y);
        const double f1 = std::floor(k1f), f2 = std::floor(k2f);
        const double w1 = k1f - f1, w2 = k2f - f2;
        std::int64_t slot[4], k1[4], k2[4];
        double wt[4];
        for (int j = 0; j < 4; ++j) {
          const int d1 = j >> 1, d2 = j & 1;
          k1[j] = static_cast<std::int64_t>(f1) + d1;
          k2[j] = static_cast<std::int64_t>(f2) + d2;
          slot[j] = slot_of(k1[j], k2[j]);
          wt[j] = (d1 ? w1 : 1 - w1) * (d2 ? w2 : 1 - w2);
        }
        payload.bilinear(row + static_cast<std::size_t>(x), slot, k1, k2, wt);
      }
    }
  });
}

// --- Shading ----------------------------------------------------------------------------------

template <class Body>
void for_pixels(const ScreenImage& s, Body&& body) {
  tbb::parallel_for(tbb::blocked_range<int>(0, s.height, kRowGrain), [&](const auto& range) {
    const std::size_t w = static_cast<std::size_t>(s.width);
    for (std::size_t i = static_cast<std::size_t>(range.begin()) * w,
                     end = static_cast<std::size_t>(range.end()) * w;
         i < end; ++i)
      body(i);
  });
}

void shade_lambert(ScreenImage& s, const Vec3& u) {
  for_pixels(
      s, [&](std::size_t i) { s.shade[i] = s.hit[i] ? lambert_shade(&s.normal[3 * i], u) : 0.0f; });
}

// Ambient + diffuse + Blinn-Phong specular with a headlight: light and eye both along -u, so the
// half vector is -u and n.h = n.l.
void shade_phong(ScreenImage& s, const Vec3& u) {
  constexpr double kAmbient = 0.1, kDiffuse = 0.7, kSpecular = 0.3;
  for_pixels(s, [&](std::size_t i) {
    if (!s.hit[i]) {
      s.shade[i] = 0.0f;
      return;
    }
    const float* n = &s.normal[3 * i];
    const double nl = std::max(0.0, -(n[0] * u[0] + n[1] * u[1] + n[2] * u[2]));
    double spec = nl * nl;  // (n.h)^32 by five squarings
    spec *= spec;
    spec *= spec;
    spec *= spec;
    spec *= spec;
    s.shade[i] = static_cast<float>(std::min(1.0, kAmbient + kDiffuse * nl + kSpecular * spec));
  });
}

// Grey map of a projection: shade = value / max value over the screen (0 where nothing).
void shade_grey(ScreenImage& s) {
  const float top = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, s.value.size(), 4096), 0.0f,
      [&](const auto& r, float m) {
        for (std::size_t i = r.begin(); i < r.end(); ++i) m = std::max(m, s.value[i]);
        return m;
      },
      [](float a, float b) { return std::max(a, b); });
  const float scale = top > 0 ? 1.0f / top : 0.0f;
  for_pixels(s, [&](std::size_t i) { s.shade[i] = std::max(0.0f, s.value[i]) * scale; });
}

}  // namespace

void run_image_stages(const KernelInfo& kernel, const KernelInput& in, const RayImage& img,
                      ScreenImage& s, StageBuffers& buffers, const ImageEffects& effects,
                      StageTimes& times) {
  using Clock = std::chrono::steady_clock;
  StageBuffers::Impl& b = buffers.impl();
  const Vec3 u = in.view.world_direction();  // normals and shading are world quantities
  times = {};
  bool shaded = false;  // shading already ran, fused into the pass before it
  const bool zero_normals = b.zero_normals == s.normal.data() && b.zero_normals != nullptr &&
                            b.zero_normals_size == s.normal.size();
  b.zero_normals = nullptr;  // set again below by a pass that leaves every normal zero
  const bool known_misses = b.miss_screen == s.hit.data() && b.miss_screen != nullptr &&
                            b.miss_screen_size == s.hit.size() &&
                            b.gathered.size() == static_cast<std::size_t>(s.height);
  b.miss_screen = nullptr;  // set again below by a nearest first-hit warp
  if (kernel.space == IndexSpace::rays) {
    const bool first_hit = in.params.projection == Projection::first_hit;
    if (first_hit && effects.normals != NormalMode::none) {
      const auto t0 = Clock::now();
      b.points.reset(in.view);
      ray_normals(in, img, effects.normals, b);
      times.normals_s = elapsed_s(t0);
      times.normals_ran = true;
    }
    const auto t0 = Clock::now();
    if (first_hit) {
      b.points.reset(in.view);
      shaded = effects.shading == Shading::lambert;
      s.rgb.clear();
      const bool entry = effects.fr_depth == FrDepth::entry;
      fill_ray_payload(img, b, entry);
      const bool nearest = effects.warp == Warp::nearest;
      b.gathered.resize(static_cast<std::size_t>(s.height));
      const FirstHitPayload payload{
          img, b.points, b.ray, times.normals_ran,      shaded, entry, zero_normals && nearest,
          u,   s,        b,     known_misses && nearest};
      warp(in.view, in.screen, img, effects.warp, payload, b);
      if (!times.normals_ran && nearest) {  // every pixel's normal is 0 now
        b.zero_normals = s.normal.data();
        b.zero_normals_size = s.normal.size();
      }
      if (nearest) {  // b.gathered holds this warp's rows
        b.miss_screen = s.hit.data();
        b.miss_screen_size = s.hit.size();
      }
    } else {
      // No surface: no normals stage; the warp carries the projection value (and colour).
      if (in.params.projection == Projection::composite) {
        s.rgb.resize(3 * s.value.size());
      } else {
        s.rgb.clear();
      }
      warp(in.view, in.screen, img, effects.warp, ProjectionPayload{img, in.params.projection, s},
           b);
    }
    times.warp_s = elapsed_s(t0);
    times.warp_ran = true;
  } else if (!kernel.computes_normals && effects.normals != NormalMode::none) {
    const auto t0 = Clock::now();
    shaded = effects.shading == Shading::lambert;
    pixel_normals(in, s, effects.normals, shaded, b);
    times.normals_s = elapsed_s(t0);
    times.normals_ran = true;
  } else if (kernel.computes_normals && !in.view.unit_spacing()) {
    // The kernel's normals are grid gradients: the world normal is S^-1 n, renormalized.
    const Vec3& sp = in.view.spacing();
    for_pixels(s, [&](std::size_t i) {
      if (!s.hit[i]) return;
      float* o = &s.normal[3 * i];
      const Vec3 n{o[0] / sp[0], o[1] / sp[1], o[2] / sp[2]};
      const double len = std::sqrt(dot(n, n));
      if (!(len > 0)) return;
      for (int a = 0; a < 3; ++a) o[a] = static_cast<float>(n[a] / len);
    });
  }
  // Shading, only if asked; without it shade is the hit mask (the warp wrote it for ray-space
  // kernels; pixel-space kernels filled hit themselves).
  if (effects.shading != Shading::none) {
    times.shade_ran = true;
    times.shade_fused = shaded;
    if (!shaded) {
      const auto t0 = Clock::now();
      if (effects.shading == Shading::lambert) {
        shade_lambert(s, u);
      } else if (effects.shading == Shading::phong) {
        shade_phong(s, u);
      } else {
        shade_grey(s);
      }
      times.shade_s = elapsed_s(t0);
    }
  } else if (kernel.space == IndexSpace::pixels) {
    for_pixels(s, [&](std::size_t i) { s.shade[i] = s.hit[i] ? 1.0f : 0.0f; });
  }
}

std::vector<float> ray_projection_values(const RayImage& rays, Projection p) {
  std::vector<float> out(rays.depth.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i] = p == Projection::first_hit ? static_cast<float>(rays.depth[i])
                                        : static_cast<float>(projection_value(rays, p, i));
  }
  return out;
}

}  // namespace drc
