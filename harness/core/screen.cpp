#include "harness/core/screen.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace drc {

namespace {
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double norm(const Vec3& a) {
  return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}
}  // namespace

Screen make_screen(const View& view, int width, Vec3 up) {
  ScreenFrame frame;
  frame.width = width;
  return make_screen(view, frame, up);
}

Screen make_screen(const View& view, const ScreenFrame& frame, Vec3 up) {
  if (frame.width < 0 || frame.height < 0)
    throw std::invalid_argument("screen size must be positive");
  if (!(frame.zoom > 0) || !std::isfinite(frame.zoom)) {
    throw std::invalid_argument("zoom must be finite and > 0");
  }
  Screen s;
  s.spacing = view.spacing();
  s.u = view.world_direction();
  const double diagonal = 2.0 * view.bounding_radius();
  const Vec3& sp = view.spacing();
  const double finest = std::min({sp[0], sp[1], sp[2]});
  // Unit spacing: diagonal / 1.0, the historical one pixel per voxel of the diagonal.
  s.width = frame.width > 0 ? frame.width : static_cast<int>(std::ceil(diagonal / finest));
  s.height = frame.height > 0 ? frame.height : s.width;
  const double extent = frame.extent > 0 ? frame.extent : diagonal;
  s.pitch = extent / std::max(s.width, s.height);
  if (frame.zoom != 1.0) s.pitch /= frame.zoom;
  if (norm(up) == 0) up = {0, 0, 1};
  Vec3 right = cross(s.u, up);
  if (norm(right) < 1e-9 * norm(up)) {
    up = std::fabs(s.u[1]) < 0.9 ? Vec3{0, 1, 0} : Vec3{1, 0, 0};
    right = cross(s.u, up);
  }
  const double rn = norm(right);
  for (double& v : right) v /= rn;
  const Vec3 screen_up = cross(right, s.u);
  s.e1 = right;
  s.e2 = {-screen_up[0], -screen_up[1], -screen_up[2]};
  const Vec3 c = view.to_world(view.volume_center());
  const double r = view.bounding_radius();
  const double hx = 0.5 * (s.width - 1) * s.pitch, hy = 0.5 * (s.height - 1) * s.pitch;
  for (int i = 0; i < 3; ++i) {
    s.origin[i] = c[i] - r * s.u[i] - hx * s.e1[i] - hy * s.e2[i];
  }
  const bool offset = frame.pan[0] != 0 || frame.pan[1] != 0 || frame.center_offset[0] != 0 ||
                      frame.center_offset[1] != 0 || frame.center_offset[2] != 0;
  if (offset) {
    // The looked-at point moves in the screen plane only (parallel projection: moving it along u
    // changes nothing but the depth origin, which stays the bounding sphere's near plane).
    const Vec3& o = frame.center_offset;
    const double along1 = o[0] * s.e1[0] + o[1] * s.e1[1] + o[2] * s.e1[2] + frame.pan[0];
    const double along2 = o[0] * s.e2[0] + o[1] * s.e2[1] + o[2] * s.e2[2] - frame.pan[1];
    for (int i = 0; i < 3; ++i) s.origin[i] += along1 * s.e1[i] + along2 * s.e2[i];
  }
  return s;
}

bool Camera::operator==(const Camera& o) const {
  return direction == o.direction && up == o.up && frame.width == o.frame.width &&
         frame.height == o.frame.height && frame.zoom == o.frame.zoom &&
         frame.pan[0] == o.frame.pan[0] && frame.pan[1] == o.frame.pan[1] &&
         frame.extent == o.frame.extent && frame.center_offset == o.frame.center_offset &&
         spacing == o.spacing && background == o.background && supersample == o.supersample;
}

ScreenFrame fit_frame(const View& view, ScreenFrame frame, const Vec3& up, const Vec3& lo,
                      const Vec3& hi, double margin) {
  ScreenFrame base = frame;
  base.zoom = 1.0;
  base.pan[0] = base.pan[1] = 0;
  base.extent = 0;
  base.center_offset = {0, 0, 0};
  const Screen s = make_screen(view, base, up);
  const Vec3 centre = view.to_world(view.volume_center());
  double min1 = 1e300, max1 = -1e300, min2 = 1e300, max2 = -1e300;
  for (int corner = 0; corner < 8; ++corner) {
    Vec3 g{};
    for (int a = 0; a < 3; ++a) g[a] = ((corner >> a) & 1) ? hi[a] + 0.5 : lo[a] - 0.5;
    const Vec3 w = view.to_world(g);
    double p1 = 0, p2 = 0;
    for (int a = 0; a < 3; ++a) {
      p1 += (w[a] - centre[a]) * s.e1[a];
      p2 += (w[a] - centre[a]) * s.e2[a];
    }
    min1 = std::min(min1, p1);
    max1 = std::max(max1, p1);
    min2 = std::min(min2, p2);
    max2 = std::max(max2, p2);
  }
  const double pitch = (1 + margin) * std::max((max1 - min1) / s.width, (max2 - min2) / s.height);
  frame.zoom = 1.0;
  frame.pan[0] = frame.pan[1] = 0;
  frame.width = s.width;
  frame.height = s.height;
  frame.extent = pitch * std::max(s.width, s.height);
  const double c1 = 0.5 * (min1 + max1), c2 = 0.5 * (min2 + max2);
  for (int a = 0; a < 3; ++a) frame.center_offset[a] = c1 * s.e1[a] + c2 * s.e2[a];
  return frame;
}

void parse_screen_size(const std::string& text, int& width, int& height) {
  long w = 0, h = 0;
  int used = 0;
  const char* t = text.c_str();
  if (std::sscanf(t, "%ld%n", &w, &used) == 1 && used == static_cast<int>(text.size())) {
    h = w;
  } else if (!(std::sscanf(t, "%ldx%ld%n", &w, &h, &used) == 2 &&
               used == static_cast<int>(text.size()))) {
    throw std::invalid_argument(fmt::format("bad screen size '{}': expected W or WxH", text));
  }
  if (w < 1 || h < 1 || w > 65536 || h > 65536) {
    throw std::invalid_argument(
        fmt::format("screen size '{}' must be 1..65536 pixels per side", text));
  }
  width = static_cast<int>(w);
  height = static_cast<int>(h);
}

}  // namespace drc
