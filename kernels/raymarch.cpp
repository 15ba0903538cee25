// raymarch — the accurate end ("Bob" of the paper): a real-number ray caster with resampling.
//
// Computes: for every pixel (x, y) of the screen, the real ray from screen.pixel_center(x, y)
//   along the view's unit direction u (double), clipped to the volume box [-1/2, n_i - 1/2]. The
//   scalar field is the trilinear interpolation of the voxel values, sampled at voxel centres
//   (integer points) and clamped at the border (constant beyond the outer centres, up to the box
//   faces). Samples at t_k = t_enter + k h (h = params.step, voxel units) and one at t_exit; the
//   iso-surface is field = params.threshold. The first sample >= iso hits: at k = 0 the ray starts
//   inside an object and its depth is t_enter; otherwise the crossing lies in (t_{k-1}, t_k] and,
//   with params.refine, bisection narrows it to a bracket below 1e-4 voxel, then a secant step in
//   that bracket gives the depth (without refine: depth = t_k). Value: the field at the depth.
//   Normal: minus the analytic gradient of the trilinear field there, turned to face the viewer
//   (n . u < 0); -u where the gradient vanishes.
// Source: the paper's "Bob" (Salam-Nehlig-Andres 1999 s5, a conventional real-number caster) and
//   the standard iso-surface ray caster (Levoy 1988, "Display of surfaces from volume data"; the
//   hit-point refinement by bisection of Hadwiger et al., "Real-time ray-casting and advanced
//   shading of discrete isosurfaces", Eurographics 2005).
// Guarantees: march samples strictly increasing in t, at most ceil((t_exit - t_enter) / h) + 2 of
//   them per ray; with refine, |depth - crossing of the interpolated field| < 1e-4 for a single
//   crossing in the bracket. A crossing whose field goes up and down again between two samples
//   (features thinner than h) can be missed: that is the accuracy-versus-h knob.
// Counters: raymarch tests no voxel value against the threshold (visits.tested = 0): it samples
//   the trilinear field. visits.samples counts field evaluations (march and bisection samples),
//   visits.voxel_reads the 8 voxel loads of each; in --verify the voxel containing each evaluation
//   point is counted (a histogram of samples per voxel). The value and gradient at the hit
//   (shading) are not counted.
// Cost: per sample 8 loads + 7 lerps; per hit ~log2(h / 1e-4) more samples + a gradient.
#include <algorithm>
#include <cmath>
#include <limits>

#include "harness/core/fp_div.hpp"
#include "harness/core/ray_trace.hpp"
#include "kernels/kernels.hpp"

namespace drc {

namespace {

constexpr double kRefineTolerance = 1e-4;  // voxel units, the bisection bracket

// The trilinear field of the voxel values, clamped at the border.
template <class V>
struct TrilinearField {
  const V* voxels;
  Dims n;
  std::int64_t stride[3];

  TrilinearField(const V* v, const Dims& dims) : voxels(v), n(dims) {
    stride[0] = 1;
    stride[1] = n[0];
    stride[2] = n[0] * n[1];
  }

  struct Cell {
    std::int64_t base;
    std::int64_t offset[3];  // to the +1 corner along each axis, 0 on a 1-voxel axis
    double f[3];             // fractional position in the cell
    bool interior[3];        // not clamped: the field varies along this axis here
  };

  Cell locate(const double (&x)[3]) const {
    Cell c{};
    c.base = 0;
    for (int a = 0; a < 3; ++a) {
      const double hi = static_cast<double>(n[a] - 1);
      const double xc = std::clamp(x[a], 0.0, hi);
      c.interior[a] = x[a] >= 0.0 && x[a] <= hi && n[a] > 1;
      const std::int64_t i0 =
          std::min(static_cast<std::int64_t>(std::floor(xc)), std::max<std::int64_t>(n[a] - 2, 0));
      c.f[a] = xc - static_cast<double>(i0);
      c.offset[a] = n[a] > 1 ? stride[a] : 0;
      c.base += i0 * stride[a];
    }
    return c;
  }

  // Value, and the gradient when `gradient` is non-null.
  double eval(const Cell& c, double* gradient = nullptr) const {
    const V* b = voxels + c.base;
    const std::int64_t ox = c.offset[0], oy = c.offset[1], oz = c.offset[2];
    const double v000 = b[0], v100 = b[ox], v010 = b[oy], v110 = b[ox + oy];
    const double v001 = b[oz], v101 = b[ox + oz], v011 = b[oy + oz], v111 = b[ox + oy + oz];
    const double fx = c.f[0], fy = c.f[1], fz = c.f[2];
    auto lerp = [](double a, double b2, double t) { return a + t * (b2 - a); };
    const double c00 = lerp(v000, v100, fx), c10 = lerp(v010, v110, fx);
    const double c01 = lerp(v001, v101, fx), c11 = lerp(v011, v111, fx);
    const double c0 = lerp(c00, c10, fy), c1 = lerp(c01, c11, fy);
    if (gradient != nullptr) {
      const double gx =
          lerp(lerp(v100 - v000, v110 - v010, fy), lerp(v101 - v001, v111 - v011, fy), fz);
      const double gy = lerp(c10 - c00, c11 - c01, fz);
      const double gz = c1 - c0;
      gradient[0] = c.interior[0] ? gx : 0.0;
      gradient[1] = c.interior[1] ? gy : 0.0;
      gradient[2] = c.interior[2] ? gz : 0.0;
    }
    return lerp(c0, c1, fz);
  }

  std::int64_t containing_voxel(const double (&x)[3]) const {
    std::int64_t index = 0;
    for (int a = 0; a < 3; ++a) {
      const auto p = static_cast<std::int64_t>(std::floor(x[a] + 0.5));
      index += std::clamp<std::int64_t>(p, 0, n[a] - 1) * stride[a];
    }
    return index;
  }
};

struct MarchResult {
  bool crossed = false, hit = false, bound_reached = false;
  double t_enter = 0, t_exit = 0;
  double depth = -1, value = 0;
  double normal[3] = {0, 0, 0};
  std::int64_t samples = 0;      // march samples
  std::int64_t evaluations = 0;  // march + bisection samples (visits)
  std::int64_t bound = 0;
};

// Slab clipping to the box [-1/2, n - 1/2] (as in dda.cpp): zero components of either sign are a
// containment test, never a divisor; a denormal one gives +-inf without FE_OVERFLOW (fp_div.hpp).
bool clip_to_box(const Dims& n, const double (&o)[3], const double (&u)[3], double& t_enter,
                 double& t_exit, int* entry_axis = nullptr) {
  t_enter = 0;
  if (entry_axis != nullptr) *entry_axis = -1;
  t_exit = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const double lo = -0.5, hi = static_cast<double>(n[i]) - 0.5;
    if (u[i] == 0.0) {
      if (!(o[i] >= lo && o[i] <= hi)) return false;
      continue;
    }
    double t0 = overflow_free_div(lo - o[i], u[i]), t1 = overflow_free_div(hi - o[i], u[i]);
    if (u[i] < 0.0) std::swap(t0, t1);
    if (t0 > t_enter) {
      t_enter = t0;
      if (entry_axis != nullptr) *entry_axis = i;
    }
    t_exit = std::min(t_exit, t1);
  }
  return t_enter < t_exit;
}

// Marches one ray. `on_eval(t, x, is_march_sample)` sees every field evaluation: a no-op on the
// timed path, the visit counter in --verify, the trace recorder in the pixel verifier.
template <class V, class OnEval>
MarchResult march(const TrilinearField<V>& field, const RenderParams& params, const double (&o)[3],
                  const double (&u)[3], OnEval&& on_eval) {
  MarchResult r;
  int entry_axis = -1;
  if (!clip_to_box(field.n, o, u, r.t_enter, r.t_exit, &entry_axis)) return r;
  r.crossed = true;
  const double h = params.step, iso = params.threshold;
  const double span = (r.t_exit - r.t_enter) / h;
  // Clamped before the conversion: a tiny step h would make the cast undefined (and FE_INVALID).
  r.bound = span < 0x1p62 ? static_cast<std::int64_t>(std::ceil(span)) + 2 : std::int64_t{1} << 62;
  auto sample = [&](double t, bool march_sample) {
    const double x[3] = {o[0] + t * u[0], o[1] + t * u[1], o[2] + t * u[2]};
    ++r.evaluations;
    on_eval(t, x, march_sample);
    return field.eval(field.locate(x));
  };
  double t_prev = r.t_enter, f_prev = 0;
  for (std::int64_t k = 0;; ++k) {
    double t = r.t_enter + static_cast<double>(k) * h;
    const bool last = !(t < r.t_exit);
    if (last) t = r.t_exit;
    if (r.samples >= r.bound) {
      r.bound_reached = true;
      break;
    }
    ++r.samples;
    const double f = sample(t, true);
    if (!r.hit && f >= iso) {
      r.hit = true;
      double depth = t;
      if (k > 0 && params.refine) {
        double lo = t_prev, hi = t, f_lo = f_prev, f_hi = f;
        for (int it = 0; it < 64 && hi - lo > kRefineTolerance; ++it) {
          const double mid = 0.5 * (lo + hi);
          const double fm = sample(mid, false);
          if (fm >= iso) {
            hi = mid;
            f_hi = fm;
          } else {
            lo = mid;
            f_lo = fm;
          }
        }
        // f_lo < iso <= f_hi, so the secant step stays inside the bracket.
        depth = std::clamp(lo + (hi - lo) * (iso - f_lo) / (f_hi - f_lo), lo, hi);
      }
      r.depth = depth;
      const double x[3] = {o[0] + depth * u[0], o[1] + depth * u[1], o[2] + depth * u[2]};
      double g[3];
      r.value = field.eval(field.locate(x), g);
      const double len = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
      if (k == 0 && entry_axis >= 0) {
        // Inside already where the ray enters the box: the visible surface is the box face, a
        // clipping plane, whatever the field's gradient there.
        for (int a = 0; a < 3; ++a) r.normal[a] = 0.0;
        r.normal[entry_axis] = u[entry_axis] > 0 ? -1.0 : 1.0;
      } else if (len > 0 && std::isfinite(len)) {
        // The field grows into the object: the outward normal is -gradient.
        double s = -1.0 / len;
        if ((g[0] * u[0] + g[1] * u[1] + g[2] * u[2]) * s > 0) s = -s;
        for (int a = 0; a < 3; ++a) r.normal[a] = g[a] * s;
      } else {
        for (int a = 0; a < 3; ++a) r.normal[a] = -u[a];
      }
      if (params.early_termination) break;
    }
    if (last) break;
    t_prev = t;
    f_prev = f;
  }
  return r;
}

template <class V, bool Verify>
void cast_tile(const KernelInput& in, const Tile& tile, const V* voxels, FrameBuffers& out,
               Counters& counters) {
  const TrilinearField<V> field(voxels, in.volume.dims());
  const Vec3 unit = in.view.unit_direction();
  const double u[3] = {unit[0], unit[1], unit[2]};
  const double depth_scale = in.view.depth_scale();  // grid t to world depth (1: unit spacing)
  ScreenImage& image = *out.screen;
  VisitCounts* visits = out.visits;
  for (std::int64_t y = tile.r0; y < tile.r1; ++y) {
    for (std::int64_t x = tile.c0; x < tile.c1; ++x) {
      ++counters.rays_rectangle;
      const Vec3 origin = in.screen.pixel_center(static_cast<double>(x), static_cast<double>(y));
      const double o[3] = {origin[0], origin[1], origin[2]};
      const MarchResult r =
          march(field, in.params, o, u, [&](double, [[maybe_unused]] const double(&p)[3], bool) {
            if constexpr (Verify) visits->add(static_cast<std::size_t>(field.containing_voxel(p)));
          });
      counters.rays_crossing += r.crossed ? 1 : 0;
      counters.samples += static_cast<std::uint64_t>(r.evaluations);
      counters.voxel_reads += 8 * static_cast<std::uint64_t>(r.evaluations);
      if (!r.hit) continue;
      ++counters.rays_hit;
      const std::size_t i = image.at(static_cast<int>(x), static_cast<int>(y));
      image.hit[i] = 1;
      image.depth[i] = static_cast<float>(r.depth * depth_scale);
      image.value[i] = static_cast<float>(r.value);
      for (int a = 0; a < 3; ++a) image.normal[3 * i + a] = static_cast<float>(r.normal[a]);
    }
  }
}

void run(const KernelInput& in, const Tile& tile, FrameBuffers& out, Counters& counters) {
  with_voxels(in.volume, [&](const auto* voxels) {
    using V = std::remove_cv_t<std::remove_pointer_t<decltype(voxels)>>;
    if (out.visits != nullptr) {
      cast_tile<V, true>(in, tile, voxels, out, counters);
    } else {
      cast_tile<V, false>(in, tile, voxels, out, counters);
    }
  });
}

void trace(const KernelInput& in, const Vec3& origin, const Vec3& direction, RayTrace& tr) {
  tr = RayTrace{};
  // The march steps h in t, so t must be a distance: a direction that is not unit is normalized
  // first (harness/core/fp_div.hpp); the frame's u is unit already and used as it is, bit for bit.
  const Vec3 unit = unit_or_normalized(direction);
  tr.origin = origin;
  tr.direction = unit;
  const double o[3] = {origin[0], origin[1], origin[2]};
  const double u[3] = {unit[0], unit[1], unit[2]};
  with_voxels(in.volume, [&](const auto* voxels) {
    using V = std::remove_cv_t<std::remove_pointer_t<decltype(voxels)>>;
    const TrilinearField<V> field(voxels, in.volume.dims());
    const MarchResult r = march(field, in.params, o, u, [&](double t, const double(&p)[3], bool m) {
      if (!m) return;
      const std::int64_t index = field.containing_voxel(p);
      const std::int64_t n0 = field.n[0], n1 = field.n[1];
      tr.voxels.push_back({index % n0, (index / n0) % n1, index / (n0 * n1)});
      tr.t.push_back(t);
    });
    tr.crossed = r.crossed;
    tr.t_enter = r.t_enter;
    tr.t_exit = r.t_exit;
    tr.step_bound = r.bound;
    tr.bound_reached = r.bound_reached;
    tr.hit = r.hit;
    tr.depth = r.depth;
    tr.value = static_cast<float>(r.value);
  });
}

}  // namespace

KernelInfo raymarch_kernel() {
  KernelInfo k{"raymarch",
               "real rays per pixel, trilinear field, step h, bisection of the iso-crossing",
               "Salam-Nehlig-Andres 1999 s5 ('Bob'); Levoy 1988",
               /*integer_only=*/false,
               /*exactly_once=*/false,
               IndexSpace::pixels,
               /*computes_normals=*/true,
               &run};
  k.trace = &trace;
  k.reads = kReadsStep | kReadsRefine;
  return k;
}

}  // namespace drc
