#include "harness/scenes/generators.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "harness/core/limits.hpp"
#include "harness/core/params.hpp"

namespace drc {

namespace {

// Grid point i of n on [-1, 1] (both ends sampled; a single sample sits at 0).
double unit_coord(std::int64_t i, std::int64_t n) {
  return n > 1 ? -1.0 + 2.0 * static_cast<double>(i) / static_cast<double>(n - 1) : 0.0;
}

struct Ellipsoid {
  double modified, original;  // contrasts (Toft's modified, Shepp & Logan's)
  double a, b, c;             // semi-axes
  double x0, y0, z0;          // centre
  double phi, theta, psi;     // Euler angles, degrees
};

// Kak & Slaney's ellipses with the third axis and z-centres of the 3-D phantom.
constexpr std::array<Ellipsoid, 10> kSheppLogan = {{
    {1.0, 2.0, .6900, .920, .810, 0, 0, 0, 0, 0, 0},
    {-.8, -.98, .6624, .874, .780, 0, -.0184, 0, 0, 0, 0},
    {-.2, -.02, .1100, .310, .220, .22, 0, 0, -18, 0, 10},
    {-.2, -.02, .1600, .410, .280, -.22, 0, 0, 18, 0, 10},
    {.1, .01, .2100, .250, .410, 0, .35, -.15, 0, 0, 0},
    {.1, .01, .0460, .046, .050, 0, .1, .25, 0, 0, 0},
    {.1, .01, .0460, .046, .050, 0, -.1, .25, 0, 0, 0},
    {.1, .01, .0460, .023, .050, -.08, -.605, 0, 0, 0, 0},
    {.1, .01, .0230, .023, .020, 0, -.606, 0, 0, 0, 0},
    {.1, .01, .0230, .046, .020, .06, -.605, 0, 0, 0, 0},
}};

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// The lattice value at an integer point: uniform in [0, 1), from the seed and the octave.
double lattice(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t salt) {
  std::uint64_t h = splitmix(salt);
  h = splitmix(h ^ static_cast<std::uint64_t>(x));
  h = splitmix(h ^ static_cast<std::uint64_t>(y));
  h = splitmix(h ^ static_cast<std::uint64_t>(z));
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

double fade(double t) {
  return t * t * t * (t * (t * 6 - 15) + 10);
}

double value_noise(double x, double y, double z, std::uint64_t salt) {
  const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy),
             iz = static_cast<std::int64_t>(fz);
  const double u = fade(x - fx), v = fade(y - fy), w = fade(z - fz);
  double c[2][2][2];
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) c[k][j][i] = lattice(ix + i, iy + j, iz + k, salt);
  auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
  return lerp(lerp(lerp(c[0][0][0], c[0][0][1], u), lerp(c[0][1][0], c[0][1][1], u), v),
              lerp(lerp(c[1][0][0], c[1][0][1], u), lerp(c[1][1][0], c[1][1][1], u), v), w);
}

DType dtype_param(ParamReader& p) {
  return parse_dtype(p.choice("dtype", "uint8", {"uint8", "uint16", "float32"}));
}

template <class F>
void fill_volume(Volume& v, F&& f) {
  const Dims& d = v.dims();
  std::size_t i = 0;
  for (std::int64_t z = 0; z < d[2]; ++z)
    for (std::int64_t y = 0; y < d[1]; ++y)
      for (std::int64_t x = 0; x < d[0]; ++x) v.set(i++, f(x, y, z));
}

Volume make_cloud(const Dims& dims, std::uint64_t seed, ParamReader& p, std::uint64_t max_bytes) {
  const double fill = p.real("fill", 0.3, 0.0, 1.0);
  const double frequency = p.real("frequency", 4.0, 0.01, 1e4);
  const auto octaves = static_cast<int>(p.integer("octaves", 5, 1, 16));
  const double gain = p.real("gain", 0.5, 0.0, 1.0);
  p.finish();
  // Working memory: the noise (float), a copy for the quantile, and the uint8 result.
  check_budget(dims, 9, max_bytes, "cloud");
  const double longest = static_cast<double>(std::max({dims[0], dims[1], dims[2]}));
  const double base = frequency / longest;  // lattice cells per voxel at octave 0
  const auto n = static_cast<std::size_t>(dims[0] * dims[1] * dims[2]);
  std::vector<float> noise(n);
  std::size_t i = 0;
  for (std::int64_t z = 0; z < dims[2]; ++z) {
    for (std::int64_t y = 0; y < dims[1]; ++y) {
      for (std::int64_t x = 0; x < dims[0]; ++x) {
        double sum = 0, amp = 1, f = base;
        for (int o = 0; o < octaves; ++o) {
          sum += amp * value_noise(static_cast<double>(x) * f, static_cast<double>(y) * f,
                                   static_cast<double>(z) * f,
                                   seed * 64 + static_cast<std::uint64_t>(o));
          amp *= gain;
          f *= 2;
        }
        noise[i++] = static_cast<float>(sum);
      }
    }
  }
  Volume v(dims, DType::u8, max_bytes);
  const auto k = static_cast<std::size_t>(std::llround(fill * static_cast<double>(n)));
  if (k == 0) return v;
  std::vector<float> sorted = noise;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k - 1),
                   sorted.end(), std::greater<float>());
  const float q = sorted[k - 1];  // the k-th largest: exactly k voxels are >= q, ties aside
  const float top = *std::max_element(noise.begin(), noise.end());
  auto* d = v.data<std::uint8_t>();
  for (std::size_t j = 0; j < n; ++j) {
    if (noise[j] < q) continue;
    d[j] = top > q ? static_cast<std::uint8_t>(1 + std::lround(254.0 * (noise[j] - q) / (top - q)))
                   : 255;
  }
  return v;
}

}  // namespace

double marschner_lobb(double x, double y, double z, double f_m, double alpha) {
  const double pi = std::numbers::pi;
  const double r = std::sqrt(x * x + y * y);
  const double rho_r = std::cos(2 * pi * f_m * std::cos(pi * r / 2));
  return (1 - std::sin(pi * z / 2) + alpha * (1 + rho_r)) / (2 * (1 + alpha));
}

double shepp_logan(double x, double y, double z, bool modified) {
  double sum = 0;
  for (const Ellipsoid& e : kSheppLogan) {
    const double deg = std::numbers::pi / 180;
    const double cphi = std::cos(e.phi * deg), sphi = std::sin(e.phi * deg);
    const double cth = std::cos(e.theta * deg), sth = std::sin(e.theta * deg);
    const double cpsi = std::cos(e.psi * deg), spsi = std::sin(e.psi * deg);
    // The z-x-z Euler rotation of phantom3d, applied about the ellipsoid's centre.
    const double R[3][3] = {
        {cpsi * cphi - cth * sphi * spsi, cpsi * sphi + cth * cphi * spsi, spsi * sth},
        {-spsi * cphi - cth * sphi * cpsi, -spsi * sphi + cth * cphi * cpsi, cpsi * sth},
        {sth * sphi, -sth * cphi, cth}};
    const double p[3] = {x - e.x0, y - e.y0, z - e.z0};
    double q[3];
    for (int r = 0; r < 3; ++r) q[r] = R[r][0] * p[0] + R[r][1] * p[1] + R[r][2] * p[2];
    if (q[0] * q[0] / (e.a * e.a) + q[1] * q[1] / (e.b * e.b) + q[2] * q[2] / (e.c * e.c) <= 1) {
      sum += modified ? e.modified : e.original;
    }
  }
  return sum;
}

const std::vector<GeneratorInfo>& generator_table() {
  static const std::vector<GeneratorInfo> table = {
      {"marschner_lobb",
       "Marschner-Lobb test signal, float32 in [0,1]; iso 0.5 (--threshold 0.5)",
       {{"fm", "6", "frequency f_M of the radial ripple"}, {"alpha", "0.25", "ripple weight"}}},
      {"shepp_logan",
       "3-D Shepp-Logan head phantom (10 ellipsoids), float32; skull 1, brain 0.2",
       {{"variant", "modified", "modified (Toft's contrasts) or original (Shepp & Logan's)"}}},
      {"checkerboard",
       "cubes of cell voxels alternating lo and hi (Kim, Wittenbrink & Pang)",
       {{"cell", "8", "cube edge in voxels"},
        {"lo", "0", "value of even cubes"},
        {"hi", "255", "value of odd cubes"},
        {"dtype", "uint8", "uint8, uint16 or float32"}}},
      {"ramp",
       "linear ramp lo..hi along an axis (Kim, Wittenbrink & Pang)",
       {{"axis", "x", "x, y, z or diagonal"},
        {"lo", "0", "value at the first voxel"},
        {"hi", "255", "value at the last voxel"},
        {"dtype", "uint8", "uint8, uint16 or float32"}}},
      {"cloud",
       "value-noise fBm cloud, a fraction fill of the voxels >= 1, uint8; random from the seed",
       {{"fill", "0.3", "fraction of voxels >= 1 (exact up to ties)"},
        {"frequency", "4", "noise cells across the longest axis at the first octave"},
        {"octaves", "5", "fBm octaves"},
        {"gain", "0.5", "amplitude ratio between octaves"}}},
  };
  return table;
}

const GeneratorInfo* find_generator(const std::string& name) {
  for (const auto& g : generator_table()) {
    if (name == g.name) return &g;
  }
  return nullptr;
}

Volume generate(const std::string& name, const Dims& dims, std::uint64_t seed,
                const std::map<std::string, std::string>& params, std::uint64_t max_bytes) {
  if (!find_generator(name))
    throw std::invalid_argument(fmt::format("unknown generator '{}'", name));
  ParamReader p(params, name);
  if (name == "cloud") return make_cloud(dims, seed, p, max_bytes);
  if (name == "marschner_lobb") {
    const double fm = p.real("fm", 6.0, 0.0, 1e4);
    const double alpha = p.real("alpha", 0.25, 0.0, 1e4);
    p.finish();
    Volume v(dims, DType::f32, max_bytes);
    fill_volume(v, [&](std::int64_t x, std::int64_t y, std::int64_t z) {
      return marschner_lobb(unit_coord(x, dims[0]), unit_coord(y, dims[1]), unit_coord(z, dims[2]),
                            fm, alpha);
    });
    return v;
  }
  if (name == "shepp_logan") {
    const bool modified = p.choice("variant", "modified", {"modified", "original"}) == "modified";
    p.finish();
    Volume v(dims, DType::f32, max_bytes);
    fill_volume(v, [&](std::int64_t x, std::int64_t y, std::int64_t z) {
      return shepp_logan(unit_coord(x, dims[0]), unit_coord(y, dims[1]), unit_coord(z, dims[2]),
                         modified);
    });
    return v;
  }
  if (name == "checkerboard") {
    const std::int64_t cell = p.integer("cell", 8, 1, std::int64_t{1} << 40);
    const double lo = p.real("lo", 0, -1e30, 1e30), hi = p.real("hi", 255, -1e30, 1e30);
    const DType t = dtype_param(p);
    p.finish();
    Volume v(dims, t, max_bytes);
    fill_volume(v, [&](std::int64_t x, std::int64_t y, std::int64_t z) {
      return ((x / cell + y / cell + z / cell) % 2) ? hi : lo;
    });
    return v;
  }
  // ramp
  const std::string axis = p.choice("axis", "x", {"x", "y", "z", "diagonal"});
  const double lo = p.real("lo", 0, -1e30, 1e30), hi = p.real("hi", 255, -1e30, 1e30);
  const DType t = dtype_param(p);
  p.finish();
  Volume v(dims, t, max_bytes);
  auto frac = [&](std::int64_t i, int a) {
    return dims[a] > 1 ? static_cast<double>(i) / static_cast<double>(dims[a] - 1) : 0.0;
  };
  fill_volume(v, [&](std::int64_t x, std::int64_t y, std::int64_t z) {
    double f = 0;
    if (axis == "x") f = frac(x, 0);
    if (axis == "y") f = frac(y, 1);
    if (axis == "z") f = frac(z, 2);
    if (axis == "diagonal") f = (frac(x, 0) + frac(y, 1) + frac(z, 2)) / 3;
    return lo + (hi - lo) * f;
  });
  return v;
}

}  // namespace drc
