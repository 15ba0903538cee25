#include "harness/core/view.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "harness/core/fr_walk.hpp"

namespace drc {

namespace {

std::int64_t abs64(std::int64_t v) {
  return v < 0 ? -v : v;
}

}  // namespace

View::View(const Dims& dims, const IVec3& direction, const Vec3& spacing)
    : dims_(dims), d_(direction), spacing_(spacing) {
  check_spacing(spacing);
  for (int i = 0; i < 3; ++i) {
    if (dims[i] <= 0) {
      throw std::invalid_argument(
          fmt::format("dims must be positive, got {}x{}x{}", dims[0], dims[1], dims[2]));
    }
  }
  if (d_[0] == 0 && d_[1] == 0 && d_[2] == 0) {
    throw std::invalid_argument("the view direction is zero: give at least one non-zero component");
  }
  for (int i = 0; i < 3; ++i) {
    if (d_[i] <= -kMaxSetupMagnitude || d_[i] >= kMaxSetupMagnitude) {
      throw std::invalid_argument(fmt::format(
          "direction component {} = {} is beyond the 64-bit set-up limit (|d| < 2^62)", i, d_[i]));
    }
  }
  // Major axis: first index with the largest |d_i| (ties to the lower index).
  int m = 0;
  for (int i = 1; i < 3; ++i) {
    if (abs64(d_[i]) > abs64(d_[m])) m = i;
  }
  axis_[0] = m;
  axis_[1] = m == 0 ? 1 : 0;
  axis_[2] = m == 2 ? 1 : 2;
  for (int i = 0; i < 3; ++i) sign_[i] = d_[i] >= 0 ? 1 : -1;
  for (int i = 0; i < 3; ++i) ext_[i] = dims_[axis_[i]];
  w_ = abs64(d_[axis_[0]]);
  a1_ = abs64(d_[axis_[1]]);
  a2_ = abs64(d_[axis_[2]]);
  c_ = w_ / 2;

  // Every set-up product is bounded by w * (X + 2Y + 2Z + 4): a*x, |k|*w, (k + Y)*w and the depth
  // numerator w*x + a1*y + a2*z + c. Refuse what would not fit comfortably in int64.
  const __int128 bound = static_cast<__int128>(w_) *
                         (static_cast<__int128>(ext_[0]) + 2 * static_cast<__int128>(ext_[1]) +
                          2 * static_cast<__int128>(ext_[2]) + 4);
  if (bound >= static_cast<__int128>(kMaxSetupMagnitude)) {
    throw std::invalid_argument(
        fmt::format("direction ({},{},{}) with dims {}x{}x{} overflows the 64-bit FR set-up: need "
                    "max|d| * (X + 2Y + 2Z + 4) < 2^62; use a smaller --precision or direction",
                    d_[0], d_[1], d_[2], dims_[0], dims_[1], dims_[2]));
  }

  k1_min_ = F1(0) - (ext_[1] - 1);
  k1_max_ = F1(ext_[0] - 1);
  k2_min_ = F2(0) - (ext_[2] - 1);
  k2_max_ = F2(ext_[0] - 1);

  const double len = std::sqrt(static_cast<double>(d_[0]) * static_cast<double>(d_[0]) +
                               static_cast<double>(d_[1]) * static_cast<double>(d_[1]) +
                               static_cast<double>(d_[2]) * static_cast<double>(d_[2]));
  for (int i = 0; i < 3; ++i) unit_[i] = static_cast<double>(d_[i]) / len;
  // World direction S d / |S d|; with unit spacing the same operations on the same numbers, so
  // world_unit_ == unit_ and depth_scale_ == 1 bit for bit.
  const Vec3 sd{static_cast<double>(d_[0]) * spacing_[0], static_cast<double>(d_[1]) * spacing_[1],
                static_cast<double>(d_[2]) * spacing_[2]};
  const double world_len = std::sqrt(sd[0] * sd[0] + sd[1] * sd[1] + sd[2] * sd[2]);
  for (int i = 0; i < 3; ++i) world_unit_[i] = sd[i] / world_len;
  depth_scale_ = world_len / len;
}

RaySpan View::ray_span(std::int64_t k1, std::int64_t k2) const {
  // y = F1(x) - k1 in [0, Y - 1] and z = F2(x) - k2 in [0, Z - 1]: two x intervals (§2).
  const XInterval y = fr_x_interval(a1_, c_, w_, k1, k1 + ext_[1] - 1, ext_[0]);
  const XInterval z = fr_x_interval(a2_, c_, w_, k2, k2 + ext_[2] - 1, ext_[0]);
  return span_of(y, z);
}

IVec3 View::normalize(const IVec3& p) const {
  IVec3 q{};
  for (int i = 0; i < 3; ++i) {
    const int axis = axis_[i];
    q[i] = sign_[axis] > 0 ? p[axis] : dims_[axis] - 1 - p[axis];
  }
  return q;
}

IVec3 View::denormalize(const IVec3& q) const {
  IVec3 p{};
  for (int i = 0; i < 3; ++i) {
    const int axis = axis_[i];
    p[axis] = sign_[axis] > 0 ? q[i] : dims_[axis] - 1 - q[i];
  }
  return p;
}

Vec3 View::volume_center() const {
  return {0.5 * static_cast<double>(dims_[0] - 1), 0.5 * static_cast<double>(dims_[1] - 1),
          0.5 * static_cast<double>(dims_[2] - 1)};
}

double View::continuous_depth(const Vec3& p) const {
  const Vec3 c = volume_center();
  const Vec3& s = spacing_;
  const Vec3& u = world_unit_;
  return (p[0] - c[0]) * s[0] * u[0] + (p[1] - c[1]) * s[1] * u[1] + (p[2] - c[2]) * s[2] * u[2] +
         bounding_radius();
}

double View::bounding_radius() const {
  const double n0 = static_cast<double>(dims_[0]) * spacing_[0],
               n1 = static_cast<double>(dims_[1]) * spacing_[1],
               n2 = static_cast<double>(dims_[2]) * spacing_[2];
  return 0.5 * std::sqrt(n0 * n0 + n1 * n1 + n2 * n2);
}

std::string View::describe() const {
  static constexpr char kAxis[] = {'x', 'y', 'z'};
  std::string text = fmt::format(
      "dims {}x{}x{} dir ({},{},{}) major {} w={} a1={} a2={} c={} k1 [{}, {}] k2 [{}, {}]",
      dims_[0], dims_[1], dims_[2], d_[0], d_[1], d_[2], kAxis[axis_[0]], w_, a1_, a2_, c_, k1_min_,
      k1_max_, k2_min_, k2_max_);
  if (!unit_spacing()) {
    text += fmt::format(" spacing {},{},{}", spacing_[0], spacing_[1], spacing_[2]);
  }
  return text;
}

IVec3 quantize_direction(const Vec3& u, std::int64_t precision) {
  if (precision < 1 || precision > (std::int64_t{1} << 40)) {
    throw std::invalid_argument(fmt::format("precision S must be in [1, 2^40], got {}", precision));
  }
  double m = 0;
  for (double v : u) {
    if (!std::isfinite(v)) throw std::invalid_argument("direction has a non-finite component");
    m = std::max(m, std::fabs(v));
  }
  if (m == 0) throw std::invalid_argument("the view direction is zero");
  IVec3 d{};
  for (int i = 0; i < 3; ++i) {
    d[i] = static_cast<std::int64_t>(std::llround(static_cast<double>(precision) * u[i] / m));
  }
  return d;
}

Vec3 world_to_grid_direction(const Vec3& u, const Vec3& spacing) {
  check_spacing(spacing);
  return {u[0] / spacing[0], u[1] / spacing[1], u[2] / spacing[2]};
}

IVec3 grid_direction(const Vec3& world, const Vec3& spacing, std::int64_t precision) {
  return quantize_direction(world_to_grid_direction(world, spacing), precision);
}

IVec3 grid_direction(const IVec3& world, const Vec3& spacing, std::int64_t precision) {
  check_spacing(spacing);
  if (spacing[0] == spacing[1] && spacing[1] == spacing[2]) return world;
  return grid_direction(Vec3{static_cast<double>(world[0]), static_cast<double>(world[1]),
                             static_cast<double>(world[2])},
                        spacing, precision);
}

void check_spacing(const Vec3& spacing) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(spacing[i]) || !(spacing[i] > 0) || spacing[i] > 1e12 ||
        spacing[i] < 1e-12) {
      throw std::invalid_argument(
          fmt::format("voxel spacing must be finite and in [1e-12, 1e12], got {},{},{}", spacing[0],
                      spacing[1], spacing[2]));
    }
  }
}

Vec3 parse_spacing(const std::string& text) {
  Vec3 s{};
  std::size_t start = 0;
  int n = 0;
  while (start <= text.size() && n < 4) {
    const std::size_t end = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, end - start);
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || n == 3) {
      throw std::invalid_argument(
          fmt::format("bad spacing '{}': expected SX,SY,SZ or one value", text));
    }
    s[n++] = v;
    start = end + 1;
  }
  if (n == 1) s = {s[0], s[0], s[0]};
  if (n != 1 && n != 3) {
    throw std::invalid_argument(
        fmt::format("bad spacing '{}': expected SX,SY,SZ or one value", text));
  }
  check_spacing(s);
  return s;
}

Vec3 direction_from_angles(double azimuth_deg, double elevation_deg) {
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  const double az = azimuth_deg * kDeg;
  const double el = elevation_deg * kDeg;
  // Camera position on the unit sphere; rays travel from it toward the centre.
  const Vec3 eye{std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
  return {-eye[0], -eye[1], -eye[2]};
}

Addressing original_addressing(const View& view) {
  const Dims& n = view.dims();
  const std::int64_t stride[3] = {1, n[0], n[0] * n[1]};
  const auto& ax = view.axes();
  const auto& sg = view.signs();
  const IVec3 o = view.denormalize({0, 0, 0});
  return {o[0] + n[0] * (o[1] + n[1] * o[2]), sg[ax[0]] * stride[ax[0]], sg[ax[1]] * stride[ax[1]],
          sg[ax[2]] * stride[ax[2]]};
}

}  // namespace drc
