#include "harness/verify/exact_traversal.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <optional>
#include <stdexcept>

namespace drc {

namespace {

using Int = mpz_class;

// t = num / den with den > 0.
struct Frac {
  Int num, den;
};

int compare(const Frac& a, const Frac& b) {
  const Int l = a.num * b.den, r = b.num * a.den;
  return cmp(l, r);
}

Int lcm_of(const Int& a, const Int& b) {
  Int r;
  mpz_lcm(r.get_mpz_t(), a.get_mpz_t(), b.get_mpz_t());
  return r;
}

Int floor_div(const Int& a, const Int& b) {  // b > 0
  Int q;
  mpz_fdiv_q(q.get_mpz_t(), a.get_mpz_t(), b.get_mpz_t());
  return q;
}

bool divisible(const Int& a, const Int& b) {
  return mpz_divisible_p(a.get_mpz_t(), b.get_mpz_t()) != 0;
}

std::int64_t to_i64(const Int& v) {
  if (!v.fits_slong_p()) throw std::logic_error("exact_traversal: voxel index out of range");
  return v.get_si();
}

// The voxels along one axis that hold the scaled coordinate xn / xd (xd > 0): the boundary
// between voxel k - 1 and k sits at (2k - 1) H, voxel k spans [(2k - 1) H, (2k + 1) H].
struct AxisCells {
  std::int64_t lo = 0, hi = -1;  // candidate indices [lo, hi], clipped to the volume
  bool on_plane = false;         // the coordinate is exactly a voxel boundary
};

AxisCells cells_at(const Int& xn, const Int& xd, const Int& H, std::int64_t n) {
  const Int q = xn + H * xd;  // x + 1/2, scaled
  const Int width = 2 * H * xd;
  AxisCells c;
  if (divisible(q, width)) {
    const std::int64_t k = to_i64(q / width);
    c.on_plane = true;
    c.lo = k - 1;
    c.hi = k;
  } else {
    c.lo = c.hi = to_i64(floor_div(q, width));
  }
  c.lo = std::max<std::int64_t>(c.lo, 0);
  c.hi = std::min<std::int64_t>(c.hi, n - 1);
  return c;
}

void append_product(const std::array<AxisCells, 3>& cells, std::vector<IVec3>& out) {
  const std::size_t first = out.size();
  for (std::int64_t z = cells[2].lo; z <= cells[2].hi; ++z) {
    for (std::int64_t y = cells[1].lo; y <= cells[1].hi; ++y) {
      for (std::int64_t x = cells[0].lo; x <= cells[0].hi; ++x) out.push_back({x, y, z});
    }
  }
  std::sort(out.begin() + static_cast<std::ptrdiff_t>(first), out.end());
}

std::vector<IVec3> sorted_unique(std::vector<IVec3> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

std::uint64_t count_difference(const std::vector<IVec3>& a, const std::vector<IVec3>& b) {
  std::vector<IVec3> d;
  std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(d));
  return d.size();
}

}  // namespace

RationalRay rational_ray(const Vec3& origin, const Vec3& direction) {
  RationalRay r;
  bool nonzero = false;
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(origin[i]) || !std::isfinite(direction[i])) {
      throw std::invalid_argument("exact_traversal: a non-finite origin or direction component");
    }
    r.origin[i] = Rational(origin[i]);  // mpq_set_d is exact
    r.direction[i] = Rational(direction[i]);
    nonzero = nonzero || direction[i] != 0.0;
  }
  if (!nonzero) throw std::invalid_argument("exact_traversal: the direction is zero");
  return r;
}

// Long: the exact rational walk with its entry, tie and exit cases side by side, as the DDA it
// checks has them (a reference is easier to trust read in one piece).
ExactTraversal exact_traversal(const Dims& dims, const RationalRay& ray) {
  for (int i = 0; i < 3; ++i) {
    if (dims[i] <= 0) throw std::invalid_argument("exact_traversal: dims must be positive");
  }
  // Common scale: S = 2L turns o, u and every boundary k + 1/2 into integers; H = L is half a
  // voxel.
  Int L = 1;
  for (int i = 0; i < 3; ++i) {
    L = lcm_of(L, ray.origin[i].get_den());
    L = lcm_of(L, ray.direction[i].get_den());
  }
  const Int H = L, S = 2 * L;
  std::array<Int, 3> O, U;
  bool any = false;
  for (int i = 0; i < 3; ++i) {
    const Rational o = ray.origin[i] * Rational(S), u = ray.direction[i] * Rational(S);
    O[i] = o.get_num();  // denominators are 1 after scaling
    U[i] = u.get_num();
    any = any || sgn(U[i]) != 0;
  }
  if (!any) throw std::invalid_argument("exact_traversal: the direction is zero");

  ExactTraversal r;
  // Slabs of the closed box [-H, (2n - 1) H]; t >= 0.
  Frac t_enter{Int(0), Int(1)};
  std::optional<Frac> t_exit;
  std::array<AxisCells, 3> fixed{};  // zero components: the constant cells
  for (int i = 0; i < 3; ++i) {
    const Int lo = -H, hi = (2 * dims[i] - 1) * H;
    const int s = sgn(U[i]);
    if (s == 0) {
      if (O[i] < lo || O[i] > hi) return r;
      fixed[i] = cells_at(O[i], Int(1), H, dims[i]);
      continue;
    }
    const Int au = abs(U[i]);
    const Frac entry = s > 0 ? Frac{lo - O[i], au} : Frac{O[i] - hi, au};
    const Frac exit = s > 0 ? Frac{hi - O[i], au} : Frac{O[i] - lo, au};
    if (compare(entry, t_enter) > 0) t_enter = entry;
    if (!t_exit || compare(exit, *t_exit) < 0) t_exit = exit;
  }
  const int span = compare(t_enter, *t_exit);
  if (span > 0) return r;

  auto point_cells = [&](const Frac& t) {
    std::array<AxisCells, 3> cells = fixed;
    for (int i = 0; i < 3; ++i) {
      if (sgn(U[i]) == 0) continue;
      cells[i] = cells_at(O[i] * t.den + t.num * U[i], t.den, H, dims[i]);
    }
    return cells;
  };
  std::vector<IVec3> touched;
  append_product(point_cells(t_enter), touched);
  if (span == 0) {  // a single point: nothing of positive length
    r.touched = sorted_unique(std::move(touched));
    return r;
  }
  r.crossed = true;

  // The cell the ray moves into at t_enter (on a boundary: the one ahead), and per moving axis the
  // t of its next boundary ahead, (B - O) sgn(U) / |U|; each step adds 2H to the numerator.
  std::array<std::int64_t, 3> p{};
  std::array<Frac, 3> t_next;
  bool in_face = false;  // a zero component lies exactly on a voxel boundary
  for (int i = 0; i < 3; ++i) {
    const int s = sgn(U[i]);
    if (s == 0) {
      in_face = in_face || fixed[i].on_plane;
      continue;
    }
    const AxisCells c = cells_at(O[i] * t_enter.den + t_enter.num * U[i], t_enter.den, H, dims[i]);
    // On a boundary the candidates are the voxels behind and ahead, clipped to the volume; on a
    // box face only the one inside remains, which is the one ahead since the segment has
    // positive length.
    p[i] = c.on_plane ? (s > 0 ? c.hi : c.lo) : c.lo;
    const Int boundary = (2 * p[i] + s) * H;
    t_next[i] = Frac{(boundary - O[i]) * s, abs(U[i])};
  }

  for (;;) {
    // The open interval from the current t to the next crossing lies in one cell.
    std::array<AxisCells, 3> cells = fixed;
    for (int i = 0; i < 3; ++i) {
      if (sgn(U[i]) != 0) cells[i] = AxisCells{p[i], p[i], false};
    }
    append_product(cells, in_face ? r.boundary : r.interior);
    int a = -1;
    for (int i = 0; i < 3; ++i) {
      if (sgn(U[i]) == 0) continue;
      if (a < 0 || compare(t_next[i], t_next[a]) < 0) a = i;
    }
    const Frac t = t_next[a];
    if (compare(t, *t_exit) >= 0) break;
    append_product(point_cells(t), touched);
    for (int i = 0; i < 3; ++i) {  // every axis crossing at this t (edge or corner: 2 or 3)
      const int s = sgn(U[i]);
      if (s == 0 || compare(t_next[i], t) != 0) continue;
      p[i] += s;
      if (p[i] < 0 || p[i] >= dims[i]) throw std::logic_error("exact_traversal: left the box");
      t_next[i].num += 2 * H;
    }
  }
  append_product(point_cells(*t_exit), touched);

  std::vector<IVec3> positive = r.interior;
  positive.insert(positive.end(), r.boundary.begin(), r.boundary.end());
  positive = sorted_unique(std::move(positive));
  touched = sorted_unique(std::move(touched));
  std::set_difference(touched.begin(), touched.end(), positive.begin(), positive.end(),
                      std::back_inserter(r.touched));
  return r;
}

TraversalMismatch& TraversalMismatch::operator+=(const TraversalMismatch& o) {
  rays += o.rays;
  rays_differing += o.rays_differing;
  rays_wrong += o.rays_wrong;
  reference += o.reference;
  visited += o.visited;
  missed += o.missed;
  extra += o.extra;
  missed_interior += o.missed_interior;
  extra_untouched += o.extra_untouched;
  repeats += o.repeats;
  return *this;
}

TraversalMismatch compare_traversal(const ExactTraversal& exact,
                                    const std::vector<IVec3>& visited) {
  TraversalMismatch m;
  m.rays = 1;
  const std::vector<IVec3> d = sorted_unique(visited);
  m.repeats = visited.size() - d.size();
  const std::vector<IVec3> interior = sorted_unique(exact.interior);
  std::vector<IVec3> reference = interior;
  reference.insert(reference.end(), exact.boundary.begin(), exact.boundary.end());
  reference = sorted_unique(std::move(reference));
  std::vector<IVec3> met = reference;
  met.insert(met.end(), exact.touched.begin(), exact.touched.end());
  met = sorted_unique(std::move(met));
  m.reference = reference.size();
  m.visited = d.size();
  m.missed = count_difference(reference, d);
  m.extra = count_difference(d, reference);
  m.missed_interior = count_difference(interior, d);
  m.extra_untouched = count_difference(d, met);
  m.rays_differing = (m.missed != 0 || m.extra != 0) ? 1 : 0;
  m.rays_wrong = m.errors() ? 1 : 0;
  return m;
}

}  // namespace drc
