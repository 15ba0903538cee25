#include "harness/core/frame.hpp"

#include <fmt/format.h>
#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <stdexcept>

namespace drc {

namespace {
constexpr std::size_t kClearChunk = std::size_t{1} << 15;  // rays per parallel clear chunk
}  // namespace

void RayImage::reset(const View& view) {
  k1_min = view.k1_min();
  k2_min = view.k2_min();
  if (view.ray_count() > kMaxImageEntries) {
    throw std::invalid_argument(fmt::format(
        "the ray image of {} would hold {} x {} = {} rays, more than 2^28 (most of them miss the "
        "volume): use a pixel-space kernel or a less oblique direction",
        view.describe(), view.k1_count(), view.k2_count(), view.ray_count()));
  }
  rows = view.k1_count();
  cols = view.k2_count();
  const auto n = static_cast<std::size_t>(rows * cols);
  if (depth.size() != n || hit_x.size() != n || value.size() != n || n < 2 * kClearChunk) {
    depth.assign(n, -1);
    hit_x.assign(n, -1);
    value.assign(n, 0.0f);
  } else {
    // A steady frame (same size): cleared in parallel chunks, since on more than one thread a
    // serial clear of a 512^3 view's ~8 MB image would be the frame's serial part.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kClearChunk), [&](const auto& r) {
      std::fill(depth.begin() + r.begin(), depth.begin() + r.end(), -1);
      std::fill(hit_x.begin() + r.begin(), hit_x.begin() + r.end(), -1);
      std::fill(value.begin() + r.begin(), value.begin() + r.end(), 0.0f);
    });
  }
  sum.clear();
  accum.clear();
  rgba.clear();
}

void RayImage::reset(const View& view, int projection, bool exact_sum) {
  reset(view);
  const auto n = static_cast<std::size_t>(rows * cols);
  if (projection == 2) {
    if (exact_sum) {
      sum.assign(n, 0);
    } else {
      accum.assign(n, 0.0);
    }
  }
  if (projection == 3) rgba.assign(4 * n, 0.0);
}

void ScreenImage::reset(int w, int h) {
  if (static_cast<std::int64_t>(w) * h > kMaxImageEntries) {
    throw std::invalid_argument(fmt::format(
        "a {}x{} screen image is more than 2^28 pixels: give a smaller screen size", w, h));
  }
  width = w;
  height = h;
  const auto n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  hit.assign(n, 0);
  depth.assign(n, -1.0f);
  normal.assign(3 * n, 0.0f);
  value.assign(n, 0.0f);
  shade.assign(n, 0.0f);
  rgb.clear();
}

}  // namespace drc
