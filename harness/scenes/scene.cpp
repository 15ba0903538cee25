#include "harness/scenes/scene.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace drc {

namespace {

constexpr double kPhi = 1.6180339887498948482;

Vec3 add(const Vec3& a, const Vec3& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
Vec3 sub(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
Vec3 scale(const Vec3& a, double s) {
  return {a[0] * s, a[1] * s, a[2] * s};
}
double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
double norm(const Vec3& a) {
  return std::sqrt(dot(a, a));
}

// Molecule in model units: atoms and bonds, before fitting to the volume.
struct Model {
  std::vector<Sphere> atoms;
  std::vector<std::pair<int, int>> bonds;
  double bond_radius = 0.2;
  double bond_value = 120;
};

// Buckminsterfullerene: the truncated icosahedron with edge 2, i.e. the even permutations of
// (0, ±1, ±3φ), (±1, ±(2+φ), ±2φ), (±φ, ±2, ±(2φ+1)). Bonds join vertices at distance 2.
Model c60_model() {
  const std::array<Vec3, 3> bases = {Vec3{0, 1, 3 * kPhi}, Vec3{1, 2 + kPhi, 2 * kPhi},
                                     Vec3{kPhi, 2, 2 * kPhi + 1}};
  std::vector<Vec3> vertices;
  for (const Vec3& b : bases) {
    for (int shift = 0; shift < 3; ++shift) {  // the three cyclic (even) permutations
      for (int signs = 0; signs < 8; ++signs) {
        Vec3 v{};
        for (int i = 0; i < 3; ++i) {
          const double c = b[(i + shift) % 3];
          v[i] = (signs >> i & 1) ? -c : c;
        }
        const bool dup = std::any_of(vertices.begin(), vertices.end(),
                                     [&](const Vec3& u) { return norm(sub(u, v)) < 1e-9; });
        if (!dup) vertices.push_back(v);
      }
    }
  }
  Model m;
  for (const Vec3& v : vertices) m.atoms.push_back({v, 0.62, 220});
  for (int i = 0; i < static_cast<int>(vertices.size()); ++i) {
    for (int j = i + 1; j < static_cast<int>(vertices.size()); ++j) {
      if (std::fabs(norm(sub(vertices[i], vertices[j])) - 2.0) < 1e-6) m.bonds.push_back({i, j});
    }
  }
  return m;
}

// A molecule-like cluster: a random tree of atoms grown from the centre with bond length 2,
// element-like radii, no two atoms overlapping; a few ring-closing bonds between near neighbours.
Model molecule_model(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  const std::array<std::pair<double, double>, 4> elements = {
      std::pair{0.62, 200.0}, {0.55, 230.0}, {0.40, 160.0}, {0.75, 250.0}};  // C, O, H, S-like
  Model m;
  m.atoms.push_back({{0, 0, 0}, elements[0].first, elements[0].second});
  const int target = 34;
  int attempts = 0;
  while (static_cast<int>(m.atoms.size()) < target && attempts < 20000) {
    ++attempts;
    const int parent = static_cast<int>(rng() % m.atoms.size());
    Vec3 dir{uni(rng), uni(rng), uni(rng)};
    const double len = norm(dir);
    if (len < 0.1 || len > 1.0) continue;
    dir = scale(dir, 1.0 / len);
    const auto& el = elements[rng() % elements.size()];
    const Vec3 p = add(m.atoms[parent].center, scale(dir, 2.0));
    bool ok = norm(p) < 7.0;
    for (const auto& a : m.atoms) ok = ok && norm(sub(a.center, p)) > 1.8;
    if (!ok) continue;
    m.bonds.push_back({parent, static_cast<int>(m.atoms.size())});
    m.atoms.push_back({p, el.first, el.second});
  }
  for (int i = 0; i < static_cast<int>(m.atoms.size()); ++i) {
    for (int j = i + 1; j < static_cast<int>(m.atoms.size()); ++j) {
      const double d = norm(sub(m.atoms[i].center, m.atoms[j].center));
      const bool bonded = std::any_of(m.bonds.begin(), m.bonds.end(), [&](auto b) {
        return (b.first == i && b.second == j) || (b.first == j && b.second == i);
      });
      if (!bonded && d < 2.1) m.bonds.push_back({i, j});
    }
  }
  return m;
}

// Fits a model into the volume: centred, uniformly scaled so its bounding sphere (atoms included)
// fills 90% of the smallest half-extent.
Scene fit(const std::string& name, const Model& m, const Dims& dims) {
  double extent = 0;
  for (const auto& a : m.atoms) extent = std::max(extent, norm(a.center) + a.radius);
  const double half = 0.5 * static_cast<double>(std::min({dims[0], dims[1], dims[2]}));
  const double s = 0.9 * half / extent;
  const Vec3 c{0.5 * static_cast<double>(dims[0] - 1), 0.5 * static_cast<double>(dims[1] - 1),
               0.5 * static_cast<double>(dims[2] - 1)};
  Scene scene;
  scene.name = name;
  for (const auto& a : m.atoms)
    scene.spheres.push_back({add(c, scale(a.center, s)), a.radius * s, a.value});
  for (auto [i, j] : m.bonds) {
    scene.cylinders.push_back({add(c, scale(m.atoms[i].center, s)),
                               add(c, scale(m.atoms[j].center, s)), m.bond_radius * s,
                               m.bond_value});
  }
  return scene;
}

Scene random_spheres(const Dims& dims, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  Scene scene;
  scene.name = "spheres";
  const double m = static_cast<double>(std::min({dims[0], dims[1], dims[2]}));
  for (int i = 0; i < 24; ++i) {
    const double r = m * (0.04 + 0.10 * uni(rng));
    Vec3 c{};
    for (int a = 0; a < 3; ++a) {
      const double lo = std::min(r, 0.5 * static_cast<double>(dims[a] - 1));
      const double hi = std::max(lo, static_cast<double>(dims[a] - 1) - r);
      c[a] = lo + (hi - lo) * uni(rng);
    }
    scene.spheres.push_back({c, r, 60.0 + std::floor(195.0 * uni(rng))});
  }
  return scene;
}

}  // namespace

const std::vector<SceneInfo>& scene_table() {
  static const std::vector<SceneInfo> table = {
      {"c60", "buckminsterfullerene: 60 atoms on a truncated icosahedron, 90 bonds (paper Fig. 4)"},
      {"molecule",
       "a molecule-like cluster of ~34 atoms with bonds, random from the seed (Fig. 3)"},
      {"spheres", "24 random spheres of varied size and value, random from the seed"},
  };
  return table;
}

Scene make_scene(const std::string& name, const Dims& dims, std::uint64_t seed) {
  for (int i = 0; i < 3; ++i) {
    if (dims[i] <= 0) throw std::invalid_argument("scene dims must be positive");
  }
  if (name == "c60") return fit(name, c60_model(), dims);
  if (name == "molecule") return fit(name, molecule_model(seed), dims);
  if (name == "spheres") return random_spheres(dims, seed);
  std::string known;
  for (const auto& s : scene_table()) known += (known.empty() ? "" : ", ") + std::string(s.name);
  throw std::invalid_argument(fmt::format("unknown scene '{}': known scenes are {}", name, known));
}

Volume voxelize(const Scene& scene, const Dims& dims) {
  Volume v(dims, DType::u8);
  auto* data = v.data<std::uint8_t>();
  auto box = [&](const Vec3& lo, const Vec3& hi, auto&& inside, double value) {
    std::array<std::int64_t, 3> b0{}, b1{};
    for (int a = 0; a < 3; ++a) {
      b0[a] = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(lo[a])));
      b1[a] = std::min<std::int64_t>(dims[a] - 1, static_cast<std::int64_t>(std::ceil(hi[a])));
    }
    const auto val = static_cast<std::uint8_t>(std::clamp(value, 0.0, 255.0));
    for (std::int64_t z = b0[2]; z <= b1[2]; ++z) {
      for (std::int64_t y = b0[1]; y <= b1[1]; ++y) {
        for (std::int64_t x = b0[0]; x <= b1[0]; ++x) {
          const Vec3 p{static_cast<double>(x), static_cast<double>(y), static_cast<double>(z)};
          if (inside(p)) data[v.index(x, y, z)] = val;
        }
      }
    }
  };
  for (const Cylinder& c : scene.cylinders) {
    Vec3 lo{}, hi{};
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(c.a[a], c.b[a]) - c.radius;
      hi[a] = std::max(c.a[a], c.b[a]) + c.radius;
    }
    const Vec3 axis = sub(c.b, c.a);
    const double len2 = dot(axis, axis);
    box(
        lo, hi,
        [&](const Vec3& p) {
          const Vec3 ap = sub(p, c.a);
          const double t = len2 > 0 ? dot(ap, axis) / len2 : 0.0;
          if (t < 0 || t > 1) return false;
          const Vec3 r = sub(ap, scale(axis, t));
          return dot(r, r) <= c.radius * c.radius;
        },
        c.value);
  }
  for (const Sphere& s : scene.spheres) {
    const Vec3 r{s.radius, s.radius, s.radius};
    box(
        sub(s.center, r), add(s.center, r),
        [&](const Vec3& p) {
          const Vec3 d = sub(p, s.center);
          return dot(d, d) <= s.radius * s.radius;
        },
        s.value);
  }
  return v;
}

}  // namespace drc
