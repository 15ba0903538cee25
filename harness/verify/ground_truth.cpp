#include "harness/verify/ground_truth.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace drc {

namespace {

Vec3 sub(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
Vec3 add(const Vec3& a, const Vec3& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
Vec3 scale(const Vec3& a, double s) {
  return {a[0] * s, a[1] * s, a[2] * s};
}
double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
Vec3 unit(const Vec3& a) {
  const double n = std::sqrt(dot(a, a));
  return n > 0 ? scale(a, 1.0 / n) : a;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

// Smallest root t >= 0 of |o + t u - c|^2 = r^2 (u unit), or inf.
double hit_sphere(const Sphere& s, const Vec3& o, const Vec3& u) {
  const Vec3 oc = sub(o, s.center);
  const double b = dot(oc, u);
  const double c = dot(oc, oc) - s.radius * s.radius;
  const double disc = b * b - c;
  if (disc < 0) return kInf;
  const double sq = std::sqrt(disc);
  const double t0 = -b - sq, t1 = -b + sq;
  if (t0 >= 0) return t0;
  if (t1 >= 0) return 0.0;  // origin inside
  return kInf;
}

// Capped cylinder: lateral surface with axial parameter in [0, 1], and the two end disks.
double hit_cylinder(const Cylinder& cy, const Vec3& o, const Vec3& u, Vec3& normal) {
  const Vec3 axis = sub(cy.b, cy.a);
  const double len = std::sqrt(dot(axis, axis));
  if (len == 0) return kInf;
  const Vec3 w = scale(axis, 1.0 / len);
  const Vec3 ao = sub(o, cy.a);
  const double ud = dot(u, w), aod = dot(ao, w);
  const Vec3 up = sub(u, scale(w, ud)), aop = sub(ao, scale(w, aod));
  double best = kInf;
  const double A = dot(up, up), B = dot(up, aop), C = dot(aop, aop) - cy.radius * cy.radius;
  if (A > 1e-300) {
    const double disc = B * B - A * C;
    if (disc >= 0) {
      const double sq = std::sqrt(disc);
      for (double t : {(-B - sq) / A, (-B + sq) / A}) {
        if (t < 0 || t >= best) continue;
        const double h = aod + t * ud;
        if (h < 0 || h > len) continue;
        best = t;
        const Vec3 p = add(ao, scale(u, t));
        normal = unit(sub(p, scale(w, dot(p, w))));
        break;
      }
    }
  }
  if (std::fabs(ud) > 1e-300) {
    for (double h : {0.0, len}) {
      const double t = (h - aod) / ud;
      if (t < 0 || t >= best) continue;
      const Vec3 p = add(ao, scale(u, t));
      const Vec3 radial = sub(p, scale(w, h));
      if (dot(radial, radial) > cy.radius * cy.radius) continue;
      best = t;
      normal = h == 0.0 ? scale(w, -1.0) : w;
    }
  }
  return best;
}

}  // namespace

float headlight_shade(const Vec3& n, const Vec3& u) {
  return static_cast<float>(0.12 + 0.88 * std::max(0.0, -dot(n, u)));
}

Scene object_primitives(const Scene& scene, double threshold) {
  Scene out;
  out.name = scene.name;
  for (const Sphere& s : scene.spheres) {
    if (s.value >= threshold) out.spheres.push_back(s);
  }
  for (const Cylinder& c : scene.cylinders) {
    if (c.value >= threshold) out.cylinders.push_back(c);
  }
  return out;
}

TruthHit intersect_scene(const Scene& scene, const Vec3& o, const Vec3& u, double threshold) {
  TruthHit best;
  double tmin = kInf;
  for (const Sphere& s : scene.spheres) {
    if (!(s.value >= threshold)) continue;
    const double t = hit_sphere(s, o, u);
    if (t < tmin) {
      tmin = t;
      best.normal = unit(sub(add(o, scale(u, t)), s.center));
      best.value = s.value;
    }
  }
  for (const Cylinder& c : scene.cylinders) {
    if (!(c.value >= threshold)) continue;
    Vec3 n{};
    const double t = hit_cylinder(c, o, u, n);
    if (t < tmin) {
      tmin = t;
      best.normal = n;
      best.value = c.value;
    }
  }
  if (tmin < kInf) {
    best.hit = true;
    best.t = tmin;
    if (dot(best.normal, u) > 0) best.normal = scale(best.normal, -1.0);
  }
  return best;
}

ScreenImage ground_truth(const Scene& all, const View& /*view*/, const Screen& screen,
                         double threshold) {
  const Scene scene = object_primitives(all, threshold);
  ScreenImage s;
  s.reset(screen.width, screen.height);
  for (int y = 0; y < screen.height; ++y) {
    for (int x = 0; x < screen.width; ++x) {
      const TruthHit h = intersect_scene(scene, screen.pixel_center(x, y), screen.u);
      if (!h.hit) continue;
      const std::size_t i = s.at(x, y);
      s.hit[i] = 1;
      s.depth[i] = static_cast<float>(h.t);
      s.value[i] = static_cast<float>(h.value);
      for (int a = 0; a < 3; ++a) s.normal[3 * i + a] = static_cast<float>(h.normal[a]);
      s.shade[i] = headlight_shade(h.normal, screen.u);
    }
  }
  return s;
}

Vec3 marschner_lobb_coords(const Dims& dims, const Vec3& p) {
  Vec3 q{};
  for (int i = 0; i < 3; ++i) {
    q[i] = dims[i] > 1 ? -1.0 + 2.0 * p[i] / static_cast<double>(dims[i] - 1) : 0.0;
  }
  return q;
}

ScreenImage ground_truth_field(const std::function<double(const Vec3&)>& f, double iso,
                               const View& view, const Screen& screen, double sample_step) {
  ScreenImage s;
  s.reset(screen.width, screen.height);
  const Dims& n = view.dims();
  const Vec3 u = screen.u;
  for (int y = 0; y < screen.height; ++y) {
    for (int x = 0; x < screen.width; ++x) {
      const Vec3 o = screen.pixel_center(x, y);
      // The box of voxel centres [0, n-1]: slab entry and exit.
      double t0 = 0, t1 = kInf;
      bool inside = true;
      int entry_axis = -1;
      for (int a = 0; a < 3; ++a) {
        // The volume's extent: voxel cubes centred on integers, as the kernels clip to.
        const double lo = -0.5, hi = static_cast<double>(n[a]) - 0.5;
        if (u[a] == 0.0) {
          if (o[a] < lo || o[a] > hi) inside = false;
          continue;
        }
        double ta = (lo - o[a]) / u[a], tb = (hi - o[a]) / u[a];
        if (ta > tb) std::swap(ta, tb);
        if (ta > t0) {
          t0 = ta;
          entry_axis = a;
        }
        t1 = std::min(t1, tb);
      }
      if (!inside || t0 > t1) continue;
      auto at = [&](double t) { return f(add(o, scale(u, t))); };
      double prev_t = t0, prev = at(t0);
      double hit_t = -1;
      if (prev >= iso) {
        hit_t = t0;
      } else {
        for (double t = t0 + sample_step; t <= t1 + 1e-12; t += sample_step) {
          const double tt = std::min(t, t1);
          const double v = at(tt);
          if (v >= iso) {
            double a = prev_t, b = tt;
            for (int k = 0; k < 60 && b - a > 1e-9; ++k) {
              const double m = 0.5 * (a + b);
              (at(m) >= iso ? b : a) = m;
            }
            hit_t = b;
            break;
          }
          prev_t = tt;
          prev = v;
        }
      }
      if (hit_t < 0) continue;
      const Vec3 p = add(o, scale(u, hit_t));
      const double e = 1e-4;
      Vec3 g{};
      for (int a = 0; a < 3; ++a) {
        Vec3 pa = p, pb = p;
        pa[a] += e;
        pb[a] -= e;
        g[a] = (f(pa) - f(pb)) / (2 * e);
      }
      Vec3 nrm = unit(scale(g, -1.0));  // the field grows into the object: outward is -grad
      if (hit_t == t0 && entry_axis >= 0) {
        // Already inside at the box entry: the visible surface is the box face (a clipping plane).
        nrm = {0, 0, 0};
        nrm[entry_axis] = u[entry_axis] > 0 ? -1.0 : 1.0;
      }
      if (dot(nrm, u) > 0) nrm = scale(nrm, -1.0);
      const std::size_t i = s.at(x, y);
      s.hit[i] = 1;
      s.depth[i] = static_cast<float>(hit_t);
      s.value[i] = static_cast<float>(f(p));
      for (int a = 0; a < 3; ++a) s.normal[3 * i + a] = static_cast<float>(nrm[a]);
      s.shade[i] = headlight_shade(nrm, u);
    }
  }
  return s;
}

}  // namespace drc
