#include "harness/render/ray_geometry.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>

namespace drc {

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

double fr_entry_depth(const View& view, std::int64_t k1, std::int64_t k2, std::int64_t hit_x) {
  const IVec3 q = view.voxel_at(k1, k2, hit_x);
  const auto w = static_cast<double>(view.w());
  const double a[3] = {w, static_cast<double>(view.a1()), static_cast<double>(view.a2())};
  // The real line: normalized (s, a1 s / w + b1, a2 s / w + b2), b = c / w - 1/2 - k, whose
  // rounding is the ray (y = floor(a1 s / w + c / w) - k1 at integer s).
  const double off = static_cast<double>(view.c()) / w - 0.5;
  const double b[3] = {0.0, off - static_cast<double>(k1), off - static_cast<double>(k2)};
  double s = static_cast<double>(q[0]) - 0.5;  // the entry into the voxel's x slab
  for (int i = 1; i < 3; ++i) {
    if (a[i] == 0) continue;
    s = std::max(s, (static_cast<double>(q[i]) - 0.5 - b[i]) * w / a[i]);
  }
  const double qn[3] = {s, a[1] * s / w + b[1], a[2] * s / w + b[2]};
  Vec3 p{};
  const auto& ax = view.axes();
  for (int i = 0; i < 3; ++i) {
    const int axis = ax[i];
    p[axis] = view.signs()[axis] > 0 ? qn[i] : static_cast<double>(view.dims()[axis] - 1) - qn[i];
  }
  return view.continuous_depth(p);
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
  const auto [k1, k2] = ray_coordinates(view, p);
  return {static_cast<std::int64_t>(std::llround(k1)), static_cast<std::int64_t>(std::llround(k2))};
}

void HitPoints::reset(const View& view) {
  if (built_ && view.dims() == view_.dims() && view.direction() == view_.direction() &&
      view.spacing() == view_.spacing())
    return;
  view_ = view;
  built_ = true;
  const auto X = static_cast<std::size_t>(view.X());
  const std::int64_t w = view.w(), a1 = view.a1(), a2 = view.a2();
  // Every term of zbuffer_point's numerator, bounded: w q0, a1 q1, a2 q2 (the hit voxel is inside
  // the volume), a1 k1, a2 k2 (the ray rectangle). Their sum bounds N; N w must stay below 2^53.
  auto k_top = [](std::int64_t lo, std::int64_t hi) {
    return static_cast<double>(std::max(std::llabs(lo), std::llabs(hi)));
  };
  const double terms = static_cast<double>(w) * static_cast<double>(view.X()) +
                       std::fabs(static_cast<double>(a1)) *
                           (static_cast<double>(view.Y()) + k_top(view.k1_min(), view.k1_max())) +
                       std::fabs(static_cast<double>(a2)) *
                           (static_cast<double>(view.Z()) + k_top(view.k2_min(), view.k2_max()));
  const auto wd = static_cast<double>(w), a1d = static_cast<double>(a1),
             a2d = static_cast<double>(a2);
  const double len2 = wd * wd + a1d * a1d + a2d * a2d;
  exact_ = terms * wd < 0x1p52 && len2 < 0x1p52;
  s_.resize(X);
  t1_.resize(X);
  t2_.resize(X);
  f1_.resize(X);
  f2_.resize(X);
  for (std::size_t x = 0; x < X; ++x) {
    const auto xi = static_cast<std::int64_t>(x);
    f1_[x] = view.F1(xi);
    f2_[x] = view.F2(xi);
    if (!exact_) continue;
    const std::int64_t n = w * xi + a1 * f1_[x] + a2 * f2_[x];
    const double s = static_cast<double>(n) * wd / len2;
    s_[x] = s;
    t1_[x] = a1d * s / wd;
    t2_[x] = a2d * s / wd;
  }
  for (int i = 0; i < 3; ++i) {
    const int a = view.axes()[i];
    axis_[i] = a;
    flip_[i] = view.signs()[a] < 0;
    last_[i] = view.dims()[a] - 1;
    top_[i] = static_cast<double>(last_[i]);
  }
  centre_ = view.volume_center();
  spacing_ = view.spacing();
  u_ = view.world_direction();
  radius_ = view.bounding_radius();
  for (int i = 0; i < 3; ++i) {
    const int a = axis_[i];
    from_[a] = i;
    auto& t = term_[a];
    t.resize(static_cast<std::size_t>(last_[i] + 1));
    for (std::int64_t q = 0; q <= last_[i]; ++q) {
      const std::int64_t p = flip_[i] ? last_[i] - q : q;
      t[static_cast<std::size_t>(q)] = (static_cast<double>(p) - centre_[a]) * spacing_[a] * u_[a];
    }
  }
}

void HitPoints::voxel_depth_row(std::int64_t k1, std::int64_t k2_first, std::size_t n,
                                const std::int32_t* __restrict hit_x,
                                float* __restrict depth) const {
  const std::int64_t* __restrict f1 = f1_.data();
  const std::int64_t* __restrict f2 = f2_.data();
  const double* __restrict t0 = term_[0].data();
  const double* __restrict t1 = term_[1].data();
  const double* __restrict t2 = term_[2].data();
  const int from0 = from_[0], from1 = from_[1], from2 = from_[2];
  const double radius = radius_;
  for (std::size_t c = 0; c < n; ++c) {
    const std::int32_t x = hit_x[c];
    const bool hit = x >= 0;
    const std::int64_t xi = hit ? x : 0;
    // A miss reads the tables at q = 0 (always in range) and writes -1.
    const std::int64_t q[3] = {xi, hit ? f1[xi] - k1 : 0,
                               hit ? f2[xi] - (k2_first + static_cast<std::int64_t>(c)) : 0};
    auto pick = [&](int from) { return from == 0 ? q[0] : from == 1 ? q[1] : q[2]; };
    const double d = ((t0[pick(from0)] + t1[pick(from1)]) + t2[pick(from2)]) + radius;
    depth[c] = hit ? static_cast<float>(d) : -1.0f;
  }
}

PixelRayMap::PixelRayMap(const View& view, const Screen& screen) : view_(view), screen_(screen) {
  const auto k00 = ray_coordinates(view, screen.pixel_center(0, 0));
  // The linear part of ray_coordinates applied to one pixel step along e1 and along e2 (world
  // steps, taken to the grid by S^-1 as pixel_center does).
  auto linear = [&](const Vec3& world) {
    const Vec3 e = view.to_grid(world);
    const auto& ax = view.axes();
    const auto& sg = view.signs();
    double q[3];
    for (int i = 0; i < 3; ++i) q[i] = sg[ax[i]] > 0 ? e[ax[i]] : -e[ax[i]];
    const double w = static_cast<double>(view.w());
    return std::array<double, 2>{static_cast<double>(view.a1()) * q[0] / w - q[1],
                                 static_cast<double>(view.a2()) * q[0] / w - q[2]};
  };
  const Vec3 step_x{screen.pitch * screen.e1[0], screen.pitch * screen.e1[1],
                    screen.pitch * screen.e1[2]};
  const Vec3 step_y{screen.pitch * screen.e2[0], screen.pitch * screen.e2[1],
                    screen.pitch * screen.e2[2]};
  const auto dx = linear(step_x), dy = linear(step_y);
  for (int j = 0; j < 2; ++j) {
    k0_[j] = k00[j];
    dx_[j] = dx[j];
    dy_[j] = dy[j];
  }
  // Both the reference and the stepped map round a few dozen times on magnitudes below `top`
  // (screen coordinates, the volume's extent, ray coordinates): each is within ~2^-46 top of the
  // exact affine map. A margin of 2^-30 top leaves a factor 2^16 to spare.
  double top = static_cast<double>(std::max({view.dims()[0], view.dims()[1], view.dims()[2]}));
  const Vec3& sp = view.spacing();
  const double min_spacing = std::min({sp[0], sp[1], sp[2]});
  for (int i = 0; i < 3; ++i) top += std::fabs(screen.origin[i] / sp[i]);
  top += (static_cast<double>(screen.width) + screen.height) * screen.pitch / min_spacing;
  top += std::fabs(k0_[0]) + std::fabs(k0_[1]);
  eps_ = std::ldexp(top + 1.0, -30);
}

int PixelRayMap::nearest_slots(int y, const RayImage& rays, std::int32_t* slot) const {
  if (rays.rows * rays.cols >= std::numeric_limits<std::int32_t>::max()) {
    throw std::length_error("nearest_slots: a ray image of 2^31 rays or more");
  }
  const double b1 = k0_[0] + y * dy_[0], b2 = k0_[1] + y * dy_[1];
  const double dx1 = dx_[0], dx2 = dx_[1];
  const int width = screen_.width;
  const std::int64_t k1_min = rays.k1_min, k2_min = rays.k2_min;
  const auto rows = static_cast<std::uint64_t>(rays.rows),
             cols = static_cast<std::uint64_t>(rays.cols);
  auto slot_of = [&](std::int64_t k1, std::int64_t k2) -> std::int32_t {
    const auto r = static_cast<std::uint64_t>(k1 - k1_min),
               c = static_cast<std::uint64_t>(k2 - k2_min);
    return ((r < rows) & (c < cols)) != 0 ? static_cast<std::int32_t>(r * cols + c) : -1;
  };
  // The nearest integer by the 1.5 * 2^52 shift: k + M rounds k to an integer in the low bits of
  // the sum's mantissa (|k| < 2^51), (k + M) - M is that integer as a double and the sum's bits
  // less M's bits are it as an integer. One add and two subtractions instead of a conversion to
  // int64 and back (std::llround, std::floor and the conversions keep GCC's loop scalar or slow).
  // Ties round to even here where the reference rounds half up: a tie is within eps of a half, so
  // it is among the pixels redone below. A pixel within eps of a half is marked with slot -2 and
  // redone by nearest_ray (llround rounds half away from zero). Branch-free (bitwise tests,
  // selects), so that the compiler vectorizes the row.
  constexpr double kShift = 6755399441055744.0;  // 1.5 * 2^52
  const std::int64_t shift_bits = std::bit_cast<std::int64_t>(kShift);
  const double near_half = 0.5 - eps_;
  int close_count = 0;
  for (int x = 0; x < width; ++x) {
    const double c1 = b1 + x * dx1, c2 = b2 + x * dx2;
    const double s1 = c1 + kShift, s2 = c2 + kShift;
    const double r1 = c1 - (s1 - kShift), r2 = c2 - (s2 - kShift);  // in [-1/2, 1/2]
    const std::int64_t i1 = std::bit_cast<std::int64_t>(s1) - shift_bits,
                       i2 = std::bit_cast<std::int64_t>(s2) - shift_bits;
    // One compare of the larger |r|: fewer mask operations than four compares of r1 and r2.
    const bool close = std::max(std::fabs(r1), std::fabs(r2)) > near_half;
    close_count += close;
    slot[x] = close ? -2 : slot_of(i1, i2);
  }
  if (close_count > 0) {
    for (int x = 0; x < width; ++x) {
      if (slot[x] != -2) continue;
      const auto k = nearest_ray(view_, screen_.pixel_center(x, y));
      slot[x] = slot_of(k[0], k[1]);
    }
  }
  return close_count;
}

}  // namespace drc
