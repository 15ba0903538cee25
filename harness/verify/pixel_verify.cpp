#include "harness/verify/pixel_verify.hpp"

#include <fmt/format.h>

#include <bit>
#include <cmath>

namespace drc {

namespace {

bool finite3(const Vec3& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

// What is wrong with pixel i of the image on its own (no replay), or empty.
std::string check_pixel(const ScreenImage& s, std::size_t i, const Vec3& u) {
  const std::uint8_t hit = s.hit[i];
  if (hit > 1) return fmt::format("hit mask {} is not 0 or 1", hit);
  if (!std::isfinite(s.depth[i])) return fmt::format("depth {} is not finite", s.depth[i]);
  if (!std::isfinite(s.value[i])) return fmt::format("value {} is not finite", s.value[i]);
  if (!std::isfinite(s.shade[i]) || s.shade[i] < 0.0f || s.shade[i] > 1.0f) {
    return fmt::format("shade {} is not in [0, 1]", s.shade[i]);
  }
  const Vec3 n{s.normal[3 * i], s.normal[3 * i + 1], s.normal[3 * i + 2]};
  if (!finite3(n)) return fmt::format("normal ({},{},{}) is not finite", n[0], n[1], n[2]);
  if (!hit) {
    if (s.depth[i] != -1.0f) return fmt::format("a miss has depth {}, not -1", s.depth[i]);
    return {};
  }
  if (s.depth[i] < 0.0f) return fmt::format("a hit has negative depth {}", s.depth[i]);
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (std::fabs(len - 1.0) > 1e-3) return fmt::format("normal length {} is not 1", len);
  const double facing = n[0] * u[0] + n[1] * u[1] + n[2] * u[2];
  if (facing > 1e-6) return fmt::format("normal faces away from the viewer (n.u = {})", facing);
  return {};
}

bool same_bits(float a, float b) {
  return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b);
}

}  // namespace

std::string check_trace(const RayTrace& tr, const Dims& dims, std::uint64_t* ties) {
  const std::size_t n = tr.voxels.size();
  if (tr.t.size() != n) return fmt::format("{} voxels but {} t values", n, tr.t.size());
  if (tr.six_connected && tr.step_axis.size() != n) {
    return fmt::format("{} voxels but {} step axes", n, tr.step_axis.size());
  }
  if (!tr.crossed) {
    if (n != 0) return fmt::format("a ray that misses the box visited {} voxels", n);
    if (tr.hit) return "a ray that misses the box reports a hit";
    return {};
  }
  if (!std::isfinite(tr.t_enter) || !std::isfinite(tr.t_exit) || !(tr.t_enter < tr.t_exit)) {
    return fmt::format("box segment [{}, {}] is not a finite non-empty interval", tr.t_enter,
                       tr.t_exit);
  }
  if (tr.bound_reached) return fmt::format("the walk hit its step bound {}", tr.step_bound);
  if (tr.left_box) return "a step left the volume's index range";
  if (n == 0) return "a ray that crosses the box visited nothing";
  if (static_cast<std::int64_t>(n) > tr.step_bound) {
    return fmt::format("{} entries exceed the step bound {}", n, tr.step_bound);
  }
  int run_axes = 0;  // axes stepped inside the current run of equal t (bit mask)
  for (std::size_t i = 0; i < n; ++i) {
    const IVec3& p = tr.voxels[i];
    for (int a = 0; a < 3; ++a) {
      if (p[a] < 0 || p[a] >= dims[a]) {
        return fmt::format("step {}: voxel ({},{},{}) is outside the volume", i, p[0], p[1], p[2]);
      }
    }
    if (!std::isfinite(tr.t[i])) return fmt::format("step {}: t = {} is not finite", i, tr.t[i]);
    if (tr.t[i] < tr.t_enter || tr.t[i] > tr.t_exit) {
      return fmt::format("step {}: t = {} is outside the box segment [{}, {}]", i, tr.t[i],
                         tr.t_enter, tr.t_exit);
    }
    if (i == 0) {
      if (tr.six_connected && tr.step_axis[0] != -1) return "the first voxel has a step axis";
      continue;
    }
    const IVec3& q = tr.voxels[i - 1];
    if (tr.six_connected) {
      const int a = tr.step_axis[i];
      if (a < 0 || a > 2) return fmt::format("step {}: step axis {} is not 0, 1 or 2", i, a);
      int differing = 0;
      for (int b = 0; b < 3; ++b) differing += p[b] != q[b] ? 1 : 0;
      const std::int64_t delta = p[a] - q[a];
      const double u = tr.direction[a];
      const bool forward = (delta == 1 && u > 0) || (delta == -1 && u < 0);
      if (differing != 1 || !forward) {
        return fmt::format(
            "step {}: ({},{},{}) -> ({},{},{}) is not one unit step along axis {} "
            "in the direction of travel (u = {})",
            i, q[0], q[1], q[2], p[0], p[1], p[2], a, u);
      }
      if (tr.t[i] < tr.t[i - 1]) {
        return fmt::format("step {}: t decreases from {} to {}", i, tr.t[i - 1], tr.t[i]);
      }
      if (tr.t[i] == tr.t[i - 1]) {
        const int prev = tr.step_axis[i - 1];
        if (run_axes == 0 && prev >= 0) run_axes = 1 << prev;
        if (prev < 0 || (run_axes & (1 << a)) != 0) {
          return fmt::format("step {}: t = {} repeats along axis {} (a stall, not an edge tie)", i,
                             tr.t[i], a);
        }
        if (run_axes > (1 << a)) {  // an axis above a already stepped at this t
          return fmt::format(
              "step {}: axis {} steps after a higher axis at the same t = {} (ties go to the "
              "lowest axis first)",
              i, a, tr.t[i]);
        }
        run_axes |= 1 << a;
        if (ties != nullptr) ++*ties;
      } else {
        run_axes = 0;
      }
    } else if (!(tr.t[i] > tr.t[i - 1])) {
      return fmt::format("step {}: t does not increase ({} then {})", i, tr.t[i - 1], tr.t[i]);
    }
  }
  if (tr.hit) {
    if (!std::isfinite(tr.depth) || tr.depth < tr.t_enter || tr.depth > tr.t_exit) {
      return fmt::format("hit depth {} is outside the box segment [{}, {}]", tr.depth, tr.t_enter,
                         tr.t_exit);
    }
  }
  return {};
}

PixelReport verify_pixels(const KernelInfo& kernel, const KernelInput& in,
                          const ScreenImage& image) {
  PixelReport r;
  r.checked = true;
  r.traced = kernel.trace != nullptr;
  const Dims& n = in.volume.dims();
  const IVec3& d = in.view.direction();
  const Vec3 u = in.view.unit_direction();        // the grid direction the rays march
  const Vec3 facing = in.view.world_direction();  // normals are world vectors
  const std::string where =
      fmt::format("kernel {} dir ({},{},{}) dims {}x{}x{} threshold {}", kernel.name, d[0], d[1],
                  d[2], n[0], n[1], n[2], in.params.threshold);
  auto fail = [&](int x, int y, const std::string& what) {
    if (r.failures++ == 0) r.first_bad = fmt::format("{}: pixel ({},{}): {}", where, x, y, what);
  };
  if (image.width != in.screen.width || image.height != in.screen.height) {
    r.failures = 1;
    r.first_bad = fmt::format("{}: screen image is {}x{}, the screen {}x{}", where, image.width,
                              image.height, in.screen.width, in.screen.height);
    return r;
  }
  RayTrace trace;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      ++r.pixels;
      const std::size_t i = image.at(x, y);
      if (std::string bad = check_pixel(image, i, facing); !bad.empty()) {
        fail(x, y, bad);
        continue;
      }
      if (!r.traced) continue;
      trace = RayTrace{};
      kernel.trace(in, in.screen.pixel_center(x, y), u, trace);
      r.rays_crossing += trace.crossed ? 1 : 0;
      r.rays_hit += trace.hit ? 1 : 0;
      r.steps_total += trace.voxels.size();
      r.steps_max = std::max<std::uint64_t>(r.steps_max, trace.voxels.size());
      r.step_bound = std::max(r.step_bound, trace.step_bound);
      if (std::string bad = check_trace(trace, n, &r.ties); !bad.empty()) {
        fail(x, y, bad);
        continue;
      }
      const bool image_hit = image.hit[i] != 0;
      if (trace.hit != image_hit ||
          (image_hit &&
           (!same_bits(static_cast<float>(trace.depth * in.view.depth_scale()), image.depth[i]) ||
            !same_bits(trace.value, image.value[i])))) {
        fail(x, y,
             fmt::format("the replay gives hit {} depth {} value {}, the frame hit {} depth {} "
                         "value {}",
                         trace.hit, static_cast<float>(trace.depth), trace.value, image_hit,
                         image.depth[i], image.value[i]));
      }
    }
  }
  return r;
}

nlohmann::json pixel_report_json(const PixelReport& r) {
  nlohmann::json j = {{"checked", r.checked},
                      {"replayed", r.traced},
                      {"pixels", r.pixels},
                      {"verified", r.ok()},
                      {"failures", r.failures}};
  if (r.traced) {
    j["rays_crossing"] = r.rays_crossing;
    j["rays_hit"] = r.rays_hit;
    j["steps_total"] = r.steps_total;
    j["steps_max"] = r.steps_max;
    j["step_bound"] = r.step_bound;
    j["edge_ties"] = r.ties;
  }
  if (!r.first_bad.empty()) j["first_failure"] = r.first_bad;
  return j;
}

}  // namespace drc
