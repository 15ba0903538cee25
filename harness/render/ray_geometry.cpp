#include "harness/render/ray_geometry.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#if defined(__AVX512F__)
#include <immintrin.h>
#endif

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

namespace {

// voxel_depth_row for one assignment of the normalized coordinates q to the original axes' terms
// (axis a's term is read at q[Fa]): compile-time, so that the loop picks no q at run time.
template <int F0, int F1, int F2>
void voxel_depth_row_as(std::int64_t k1, std::int64_t k2_first, std::size_t n,
                        const std::int32_t* __restrict hit_x, const std::int64_t* __restrict f1,
                        const std::int64_t* __restrict f2, const double* __restrict t0,
                        const double* __restrict t1, const double* __restrict t2, double radius,
                        float* __restrict depth) {
  for (std::size_t c = 0; c < n; ++c) {
    const std::int32_t x = hit_x[c];
    const bool hit = x >= 0;
    const std::int64_t xi = hit ? x : 0;
    // A miss reads the tables at q = 0 (always in range) and writes -1.
    const std::int64_t q[3] = {xi, hit ? f1[xi] - k1 : 0,
                               hit ? f2[xi] - (k2_first + static_cast<std::int64_t>(c)) : 0};
    const double d = ((t0[q[F0]] + t1[q[F1]]) + t2[q[F2]]) + radius;
    depth[c] = hit ? static_cast<float>(d) : -1.0f;
  }
}

}  // namespace

void HitPoints::voxel_depth_row(std::int64_t k1, std::int64_t k2_first, std::size_t n,
                                const std::int32_t* __restrict hit_x,
                                float* __restrict depth) const {
  const auto row = [&](auto&& f) {
    f(k1, k2_first, n, hit_x, f1_.data(), f2_.data(), term_[0].data(), term_[1].data(),
      term_[2].data(), radius_, depth);
  };
  // from_ is a permutation of {0, 1, 2}.
  switch (from_[0] * 3 + from_[1]) {
    case 0 * 3 + 1:
      return row(voxel_depth_row_as<0, 1, 2>);
    case 0 * 3 + 2:
      return row(voxel_depth_row_as<0, 2, 1>);
    case 1 * 3 + 0:
      return row(voxel_depth_row_as<1, 0, 2>);
    case 1 * 3 + 2:
      return row(voxel_depth_row_as<1, 2, 0>);
    case 2 * 3 + 0:
      return row(voxel_depth_row_as<2, 0, 1>);
    default:
      return row(voxel_depth_row_as<2, 1, 0>);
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
  // The float pass of nearest_slots: lane j of the block of 16 pixels from x0 is n + fl(f +
  // fl(j fl(dx))), n the nearest integer to the block's start b + x0 dx (in double) and f =
  // fl(b + x0 dx - n), |f| <= 1/2. Against the double map's value of the same pixel it errs by at
  // most 2^-25 (f) + 15 |dx| 2^-24 (dx in float) + 2^-24 |j dx| (the product) + 2^-24 (1/2 +
  // 15 |dx|) (the sum), plus four roundings of the two maps in double (2^-53 of their magnitude
  // m each): below 2^-24 (1 + 46 |dx|) + 2^-50 m. A pixel outside that bound of 1/2 - eps_ rounds
  // in float as in double; 2^-40 more covers the rounding of the double map's own 1/2 - eps_.
  const double d = std::max(std::fabs(dx_[0]), std::fabs(dx_[1]));
  if (d < 16) {
    const double m = std::fabs(k0_[0]) + std::fabs(k0_[1]) + screen.width * d +
                     screen.height * std::max(std::fabs(dy_[0]), std::fabs(dy_[1])) + 1.0;
    const double limit =
        0.5 - eps_ - std::ldexp(1.0 + 46.0 * d, -24) - std::ldexp(m, -50) - std::ldexp(1.0, -40);
    float f = static_cast<float>(limit);
    if (static_cast<double>(f) > limit) f = std::nextafter(f, 0.0f);
    float_near_half_ = f;
  }
}

namespace {

// M = 1.5 * 2^52, the shift of DoubleRow::slot's rounding (and of the float pass's block starts),
// and its bits.
constexpr double kShift = 6755399441055744.0;
const std::int64_t kShiftBits = std::bit_cast<std::int64_t>(kShift);

// The stepped map of one row in double (PixelRayMap::nearest_slots_double), pixel by pixel.
struct DoubleRow {
  double b1, b2, dx1, dx2, near_half;
  std::int64_t k1_min, k2_min;
  std::uint64_t rows, cols;
  // The slots kept: rows [r_lo, r_lo + r_n) and columns [c_lo, c_lo + c_n) of the rectangle.
  std::uint64_t r_lo, r_n, c_lo, c_n;

  std::int32_t slot_of(std::int64_t k1, std::int64_t k2) const {
    const auto r = static_cast<std::uint64_t>(k1 - k1_min),
               c = static_cast<std::uint64_t>(k2 - k2_min);
    return ((r - r_lo < r_n) & (c - c_lo < c_n)) != 0 ? static_cast<std::int32_t>(r * cols + c)
                                                      : -1;
  }
  // The nearest integer by the 1.5 * 2^52 shift: k + M rounds k to an integer in the low bits of
  // the sum's mantissa (|k| < 2^51), (k + M) - M is that integer as a double and the sum's bits
  // less M's bits are it as an integer. One add and two subtractions instead of a conversion to
  // int64 and back (std::llround, std::floor and the conversions keep GCC's loop scalar or slow).
  // Ties round to even here where the reference rounds half up: a tie is within eps of a half, so
  // it is among the pixels redone by nearest_ray, marked -2 (llround rounds half away from zero).
  // Branch-free (bitwise tests, selects), so that the compiler vectorizes a row of them.
  std::int32_t slot(int x) const {
    const double c1 = b1 + x * dx1, c2 = b2 + x * dx2;
    const double s1 = c1 + kShift, s2 = c2 + kShift;
    const double r1 = c1 - (s1 - kShift), r2 = c2 - (s2 - kShift);  // in [-1/2, 1/2]
    const std::int64_t i1 = std::bit_cast<std::int64_t>(s1) - kShiftBits,
                       i2 = std::bit_cast<std::int64_t>(s2) - kShiftBits;
    // One compare of the larger |r|: fewer mask operations than four compares of r1 and r2.
    const bool close = std::max(std::fabs(r1), std::fabs(r2)) > near_half;
    return close ? -2 : slot_of(i1, i2);
  }
};

#if defined(__AVX512F__)
// The float pass over pixels [x_begin, x_end) of a row: 16 pixels per step, each block relative to
// the nearest integer n of its first pixel's coordinates (in double), so that the float lanes hold
// only f + j dx (|f| <= 1/2, j < 16) and the bound of the PixelRayMap constructor holds. A pixel
// within 1/2 - near_half of a half is marked -3 and mapped again in double. Returns whether any was
// marked.
bool float_slots(const DoubleRow& d, int x_begin, int x_end, float near_half, std::int32_t* slot) {
  // Block origins beyond 2^29 of the rectangle are clamped: rows and cols are at most 2^28 and a
  // block's lanes lie within 1 + 15 * 16 of its origin, so its lanes stay outside (and in int32).
  constexpr std::int64_t kFar = std::int64_t{1} << 29;
  // All lanes, zero-masked: GCC 12's unmasked forms of these intrinsics warn (an undefined
  // vector initialized from itself).
  constexpr __mmask16 kAll = 0xFFFF;
  const __m512 lanes = _mm512_set_ps(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
  const __m512 p1 = _mm512_mul_ps(lanes, _mm512_set1_ps(static_cast<float>(d.dx1)));
  const __m512 p2 = _mm512_mul_ps(lanes, _mm512_set1_ps(static_cast<float>(d.dx2)));
  const __m512 nh = _mm512_set1_ps(near_half);
  const __m512i cols = _mm512_set1_epi32(static_cast<int>(d.cols));
  const __m512i r_lo = _mm512_set1_epi32(static_cast<int>(d.r_lo)),
                r_n = _mm512_set1_epi32(static_cast<int>(d.r_n)),
                c_lo = _mm512_set1_epi32(static_cast<int>(d.c_lo)),
                c_n = _mm512_set1_epi32(static_cast<int>(d.c_n));
  const __m512i miss = _mm512_set1_epi32(-1), again = _mm512_set1_epi32(-3);
  // Per group of 8 blocks (128 pixels), in double: each block's nearest integers (as offsets
  // into the rectangle, clamped) and fractions.
  const __m512d starts = _mm512_set_pd(112, 96, 80, 64, 48, 32, 16, 0);
  const __m512d shift = _mm512_set1_pd(kShift);
  const __m512i far_lo = _mm512_set1_epi64(-kFar), far_hi = _mm512_set1_epi64(kFar);
  constexpr __mmask8 kAll8 = 0xFF;
  alignas(32) float f1[8], f2[8];
  alignas(32) std::int32_t o1[8], o2[8];
  auto block_starts = [&](__m512d x0, double b, double dx, std::int64_t k_min, float* f,
                          std::int32_t* o) {
    const __m512d base = _mm512_add_pd(_mm512_set1_pd(b), _mm512_mul_pd(x0, _mm512_set1_pd(dx)));
    const __m512d sum = _mm512_add_pd(base, shift);
    _mm256_store_ps(f,
                    _mm512_maskz_cvtpd_ps(kAll8, _mm512_sub_pd(base, _mm512_sub_pd(sum, shift))));
    const __m512i n =
        _mm512_sub_epi64(_mm512_castpd_si512(sum), _mm512_set1_epi64(kShiftBits + k_min));
    _mm256_store_si256(reinterpret_cast<__m256i*>(o),
                       _mm512_maskz_cvtepi64_epi32(
                           kAll8, _mm512_maskz_min_epi64(
                                      kAll8, _mm512_maskz_max_epi64(kAll8, n, far_lo), far_hi)));
  };
  __mmask16 marked = 0;
  for (int g = x_begin; g < x_end; g += 128) {
    const __m512d x0 = _mm512_add_pd(_mm512_set1_pd(g), starts);
    block_starts(x0, d.b1, d.dx1, d.k1_min, f1, o1);
    block_starts(x0, d.b2, d.dx2, d.k2_min, f2, o2);
    const int blocks = std::min(8, (x_end - g + 15) / 16);
    for (int j = 0; j < blocks; ++j) {
      const int x = g + 16 * j;
      const __m512 t1 = _mm512_add_ps(_mm512_set1_ps(f1[j]), p1);
      const __m512 t2 = _mm512_add_ps(_mm512_set1_ps(f2[j]), p2);
      const __m512 q1 =
          _mm512_maskz_roundscale_ps(kAll, t1, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
      const __m512 q2 =
          _mm512_maskz_roundscale_ps(kAll, t2, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
      const __m512 far = _mm512_maskz_max_ps(kAll, _mm512_abs_ps(_mm512_sub_ps(t1, q1)),
                                             _mm512_abs_ps(_mm512_sub_ps(t2, q2)));
      const __mmask16 close = _mm512_cmp_ps_mask(far, nh, _CMP_GT_OQ);
      const __m512i r =
          _mm512_add_epi32(_mm512_maskz_cvtps_epi32(kAll, q1), _mm512_set1_epi32(o1[j]));
      const __m512i c =
          _mm512_add_epi32(_mm512_maskz_cvtps_epi32(kAll, q2), _mm512_set1_epi32(o2[j]));
      const __mmask16 in = _mm512_cmplt_epu32_mask(_mm512_sub_epi32(r, r_lo), r_n) &
                           _mm512_cmplt_epu32_mask(_mm512_sub_epi32(c, c_lo), c_n);
      __m512i s = _mm512_mask_add_epi32(miss, in, _mm512_mullo_epi32(r, cols), c);
      s = _mm512_mask_mov_epi32(s, close, again);
      const int left = x_end - x;
      const auto keep = static_cast<__mmask16>(left >= 16 ? 0xFFFF : (1u << left) - 1);
      _mm512_mask_storeu_epi32(slot + x, keep, s);
      marked |= close & keep;
    }
  }
  return marked != 0;
}
#endif

}  // namespace

int PixelRayMap::nearest_slots_double(int y, const RayImage& rays, std::int32_t* slot) const {
  return nearest_slots(y, rays, slot, 0, screen_.width, whole_window(rays), false);
}

int PixelRayMap::nearest_slots(int y, const RayImage& rays, std::int32_t* slot) const {
  return nearest_slots(y, rays, slot, 0, screen_.width, whole_window(rays), float_near_half_ > 0);
}

int PixelRayMap::nearest_slots(int y, const RayImage& rays, std::int32_t* slot, int x0, int x1,
                               const RayWindow& within) const {
  return nearest_slots(y, rays, slot, x0, x1, within, float_near_half_ > 0);
}

std::pair<int, int> PixelRayMap::pixels_near(int y, const RayWindow& rays) const {
  const double width = screen_.width;
  double lo = 0, hi = width;  // the pixels x in [lo, hi] kept so far
  const std::int64_t k_lo[2] = {rays.k1_lo, rays.k2_lo}, k_hi[2] = {rays.k1_hi, rays.k2_hi};
  for (int j = 0; j < 2; ++j) {
    // k(x) = b + x dx must stay within [k_lo - 1, k_hi + 1]: a pixel whose nearest ray is in
    // [k_lo, k_hi] has exact coordinates within 1/2 of it and stepped ones within eps() < 1/2.
    const double b = k0_[j] + y * dy_[j], dx = dx_[j];
    const double l = static_cast<double>(k_lo[j]) - 1.0 - b,
                 h = static_cast<double>(k_hi[j]) + 1.0 - b;
    if (std::fabs(dx) * width < 1e-9) {  // k does not move along the row
      if (l > 0 || h < 0) return {0, 0};
      continue;
    }
    const double xa = (dx > 0 ? l : h) / dx, xb = (dx > 0 ? h : l) / dx;
    lo = std::max(lo, xa);
    hi = std::min(hi, xb);
  }
  if (!(lo <= hi)) return {0, 0};
  // One pixel more on each side covers the rounding of the divisions and of the row's steps.
  const int x0 = static_cast<int>(std::max(0.0, std::floor(lo) - 1.0));
  const int x1 = static_cast<int>(std::min(width, std::ceil(hi) + 2.0));
  return {x0, std::max(x0, x1)};
}

int PixelRayMap::nearest_slots(int y, const RayImage& rays, std::int32_t* slot, int x0, int x1,
                               const RayWindow& within, bool float_pass) const {
  if (rays.rows * rays.cols >= std::numeric_limits<std::int32_t>::max()) {
    throw std::length_error("nearest_slots: a ray image of 2^31 rays or more");
  }
  // The window as rows and columns of the rectangle (empty: no slot kept).
  const std::int64_t r_lo = std::max<std::int64_t>(within.k1_lo - rays.k1_min, 0),
                     r_hi = std::min<std::int64_t>(within.k1_hi - rays.k1_min, rays.rows - 1),
                     c_lo = std::max<std::int64_t>(within.k2_lo - rays.k2_min, 0),
                     c_hi = std::min<std::int64_t>(within.k2_hi - rays.k2_min, rays.cols - 1);
  const bool none = r_lo > r_hi || c_lo > c_hi;
  const DoubleRow d{k0_[0] + y * dy_[0],
                    k0_[1] + y * dy_[1],
                    dx_[0],
                    dx_[1],
                    0.5 - eps_,
                    rays.k1_min,
                    rays.k2_min,
                    static_cast<std::uint64_t>(rays.rows),
                    static_cast<std::uint64_t>(rays.cols),
                    static_cast<std::uint64_t>(none ? 0 : r_lo),
                    static_cast<std::uint64_t>(none ? 0 : r_hi - r_lo + 1),
                    static_cast<std::uint64_t>(none ? 0 : c_lo),
                    static_cast<std::uint64_t>(none ? 0 : c_hi - c_lo + 1)};
  bool marked = false;  // some pixels are marked -2 (nearest_ray) or -3 (the double map)
#if defined(__AVX512F__)
  if (float_pass && rays.rows <= kMaxImageEntries && rays.cols <= kMaxImageEntries) {
    marked = float_slots(d, x0, x1, float_near_half_, slot);
  } else {
    float_pass = false;
  }
#else
  float_pass = false;
#endif
  if (!float_pass) {
    int close = 0;
    for (int x = x0; x < x1; ++x) {
      const std::int32_t v = d.slot(x);
      slot[x] = v;
      close += v == -2;
    }
    marked = close > 0;
  }
  int redone = 0;
  for (int x = x0; marked && x < x1; ++x) {
    if (slot[x] == -3) slot[x] = d.slot(x);
    if (slot[x] != -2) continue;
    const auto k = nearest_ray(view_, screen_.pixel_center(x, y));
    slot[x] = d.slot_of(k[0], k[1]);
    ++redone;
  }
  return redone;
}

}  // namespace drc
