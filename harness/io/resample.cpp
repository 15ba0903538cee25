#include "harness/io/resample.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace drc {

namespace {

struct Tap {
  std::int64_t index;
  double weight;
};

// The taps of every output voxel along one axis: its input voxels and their weights (sum 1).
std::vector<std::vector<Tap>> axis_taps(std::int64_t n_in, std::int64_t n_out, ResampleFilter f) {
  std::vector<std::vector<Tap>> taps(static_cast<std::size_t>(n_out));
  const double r = static_cast<double>(n_in) / static_cast<double>(n_out);
  auto clamp = [&](std::int64_t j) { return std::clamp<std::int64_t>(j, 0, n_in - 1); };
  for (std::int64_t i = 0; i < n_out; ++i) {
    auto& t = taps[static_cast<std::size_t>(i)];
    const double u = (static_cast<double>(i) + 0.5) * r - 0.5;
    if (f == ResampleFilter::nearest || (f == ResampleFilter::box && r <= 1.0)) {
      t.push_back({clamp(static_cast<std::int64_t>(std::floor(u + 0.5))), 1.0});
    } else if (f == ResampleFilter::trilinear) {
      const double j0 = std::floor(u);
      const double w = u - j0;
      const auto j = static_cast<std::int64_t>(j0);
      t.push_back({clamp(j), 1.0 - w});
      if (w > 0) t.push_back({clamp(j + 1), w});
    } else {
      // Output cell [i r, (i + 1) r) in input cell units; input voxel j covers [j, j + 1).
      const double lo = static_cast<double>(i) * r, hi = static_cast<double>(i + 1) * r;
      for (auto j = static_cast<std::int64_t>(std::floor(lo)); static_cast<double>(j) < hi; ++j) {
        const double overlap =
            std::min(hi, static_cast<double>(j + 1)) - std::max(lo, static_cast<double>(j));
        if (overlap > 0 && j < n_in) t.push_back({j, overlap / r});
      }
    }
  }
  return taps;
}

}  // namespace

const char* filter_name(ResampleFilter f) {
  switch (f) {
    case ResampleFilter::nearest:
      return "nearest";
    case ResampleFilter::trilinear:
      return "trilinear";
    case ResampleFilter::box:
      return "box";
  }
  return "?";
}

ResampleFilter parse_filter(const std::string& s) {
  if (s == "nearest") return ResampleFilter::nearest;
  if (s == "trilinear") return ResampleFilter::trilinear;
  if (s == "box") return ResampleFilter::box;
  throw std::invalid_argument(
      fmt::format("unknown filter '{}': expected nearest, trilinear or box", s));
}

Volume resample(const Volume& in, const Dims& out_dims, ResampleFilter filter,
                std::uint64_t max_bytes) {
  Volume out(out_dims, in.dtype(), max_bytes);  // checks dims and the budget before allocating
  const Dims& n = in.dims();
  const auto tx = axis_taps(n[0], out_dims[0], filter);
  const auto ty = axis_taps(n[1], out_dims[1], filter);
  const auto tz = axis_taps(n[2], out_dims[2], filter);
  std::size_t o = 0;
  for (std::int64_t z = 0; z < out_dims[2]; ++z) {
    for (std::int64_t y = 0; y < out_dims[1]; ++y) {
      for (std::int64_t x = 0; x < out_dims[0]; ++x, ++o) {
        double sum = 0;
        for (const Tap& c : tz[static_cast<std::size_t>(z)]) {
          for (const Tap& b : ty[static_cast<std::size_t>(y)]) {
            const double wzy = c.weight * b.weight;
            const std::size_t row = in.index(0, b.index, c.index);
            for (const Tap& a : tx[static_cast<std::size_t>(x)]) {
              sum += wzy * a.weight * in.value(row + static_cast<std::size_t>(a.index));
            }
          }
        }
        out.set(o, sum);
      }
    }
  }
  return out;
}

std::optional<Scene> resample_scene(const Scene& scene, const Dims& in_dims, const Dims& out_dims) {
  const double s = static_cast<double>(out_dims[0]) / static_cast<double>(in_dims[0]);
  for (int a = 1; a < 3; ++a) {
    if (static_cast<double>(out_dims[a]) / static_cast<double>(in_dims[a]) != s)
      return std::nullopt;
  }
  auto map = [&](const Vec3& p) {
    return Vec3{(p[0] + 0.5) * s - 0.5, (p[1] + 0.5) * s - 0.5, (p[2] + 0.5) * s - 0.5};
  };
  Scene out = scene;
  for (auto& sp : out.spheres) {
    sp.center = map(sp.center);
    sp.radius *= s;
  }
  for (auto& c : out.cylinders) {
    c.a = map(c.a);
    c.b = map(c.b);
    c.radius *= s;
  }
  return out;
}

}  // namespace drc
