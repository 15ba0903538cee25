#include "harness/core/screen.hpp"

#include <cmath>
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
  if (width < 0) throw std::invalid_argument("screen size must be positive");
  Screen s;
  s.u = view.unit_direction();
  const double diagonal = 2.0 * view.bounding_radius();
  s.width = width > 0 ? width : static_cast<int>(std::ceil(diagonal));
  s.height = s.width;
  s.pitch = diagonal / s.width;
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
  const Vec3 c = view.volume_center();
  const double r = view.bounding_radius();
  const double hx = 0.5 * (s.width - 1) * s.pitch, hy = 0.5 * (s.height - 1) * s.pitch;
  for (int i = 0; i < 3; ++i) s.origin[i] = c[i] - r * s.u[i] - hx * s.e1[i] - hy * s.e2[i];
  return s;
}

}  // namespace drc
