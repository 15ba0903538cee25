#include "harness/io/load_molecule.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <set>
#include <unordered_map>

namespace drc {

namespace {

constexpr double kDefaultVdw = 2.0;      // Å, for elements Bondi does not list
constexpr double kBondTolerance = 0.45;  // Å added to the sum of covalent radii
constexpr double kBondValue = 120;

// symbol, Z, Bondi van der Waals radius (0: not in his table), Cordero covalent radius, value.
constexpr ElementInfo kElements[] = {
    {"H", 1, 1.20, 0.31, 100},   {"He", 2, 1.40, 0.28, 150},  {"Li", 3, 1.82, 1.28, 150},
    {"Be", 4, 0, 0.96, 150},     {"B", 5, 0, 0.84, 170},      {"C", 6, 1.70, 0.76, 200},
    {"N", 7, 1.55, 0.71, 210},   {"O", 8, 1.52, 0.66, 220},   {"F", 9, 1.47, 0.57, 190},
    {"Ne", 10, 1.54, 0.58, 150}, {"Na", 11, 2.27, 1.66, 160}, {"Mg", 12, 1.73, 1.41, 160},
    {"Al", 13, 0, 1.21, 160},    {"Si", 14, 2.10, 1.11, 180}, {"P", 15, 1.80, 1.07, 230},
    {"S", 16, 1.80, 1.05, 240},  {"Cl", 17, 1.75, 1.02, 190}, {"Ar", 18, 1.88, 1.06, 150},
    {"K", 19, 2.75, 2.03, 160},  {"Ca", 20, 0, 1.76, 160},    {"Mn", 25, 0, 1.39, 250},
    {"Fe", 26, 0, 1.32, 250},    {"Co", 27, 0, 1.26, 250},    {"Ni", 28, 1.63, 1.24, 250},
    {"Cu", 29, 1.40, 1.32, 250}, {"Zn", 30, 1.39, 1.22, 250}, {"Ga", 31, 1.87, 1.22, 250},
    {"As", 33, 1.85, 1.19, 230}, {"Se", 34, 1.90, 1.20, 240}, {"Br", 35, 1.85, 1.20, 190},
    {"Kr", 36, 2.02, 1.16, 150}, {"Mo", 42, 0, 1.54, 250},    {"Pd", 46, 1.63, 1.39, 250},
    {"Ag", 47, 1.72, 1.45, 250}, {"Cd", 48, 1.58, 1.44, 250}, {"In", 49, 1.93, 1.42, 250},
    {"Sn", 50, 2.17, 1.39, 250}, {"Te", 52, 2.06, 1.38, 240}, {"I", 53, 1.98, 1.39, 190},
    {"Xe", 54, 2.16, 1.40, 150}, {"Pt", 78, 1.72, 1.36, 250}, {"Au", 79, 1.66, 1.36, 250},
    {"Hg", 80, 1.55, 1.32, 250}, {"Tl", 81, 1.96, 1.45, 250}, {"Pb", 82, 2.02, 1.46, 250},
    {"U", 92, 1.86, 1.96, 250},
};
constexpr ElementInfo kUnknown{"X", 0, 0, 0, 180};

double dist(const Vec3& a, const Vec3& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

}  // namespace

const ElementInfo* find_element(const std::string& symbol) {
  for (const auto& e : kElements) {
    const std::string s = e.symbol;
    if (s.size() == symbol.size() &&
        std::equal(s.begin(), s.end(), symbol.begin(), [](char a, char b) {
          return std::tolower(static_cast<unsigned char>(a)) ==
                 std::tolower(static_cast<unsigned char>(b));
        })) {
      return &e;
    }
  }
  return nullptr;
}

const ElementInfo* find_element(int atomic_number) {
  for (const auto& e : kElements) {
    if (e.number == atomic_number) return &e;
  }
  return nullptr;
}

MoleculeGrid molecule_grid(ParamReader& p, const Dims& dims, bool pdb) {
  MoleculeGrid g;
  g.dims = dims;
  g.voxel = p.real("voxel", 0, 0, 1e3);
  g.size = p.integer("size", 128, 2, 1 << 20);
  g.margin = p.real("margin", 2.0, 0, 1e3);
  g.radius_scale = p.real("radius_scale", 1.0, 0.01, 100);
  g.bonds = p.flag("bonds", false);
  g.bond_radius = p.real("bond_radius", 0.2, 0.01, 10);
  if (pdb) g.water = p.flag("water", false);
  if (p.has("voxel") && !(g.voxel > 0)) throw std::invalid_argument("molecule: voxel must be > 0");
  if (p.has("voxel") && dims[0] > 0) {
    throw std::invalid_argument("molecule: give either --dims or the voxel parameter, not both");
  }
  if (p.has("size") && (dims[0] > 0 || p.has("voxel"))) {
    throw std::invalid_argument("molecule: size applies only without --dims and voxel");
  }
  return g;
}

LoadedVolume voxelize_molecule(const Molecule& m, const MoleculeGrid& g, std::uint64_t max_bytes,
                               const std::string& what) {
  if (m.atoms.empty()) throw LoadError(fmt::format("{}: no atoms", what));
  LoadedVolume out;
  out.notes = m.notes;
  std::vector<const ElementInfo*> info;
  std::set<std::string> defaulted, unknown;
  for (const Atom& a : m.atoms) {
    const ElementInfo* e = find_element(a.element);
    if (!e) {
      unknown.insert(a.element);
      e = &kUnknown;
    } else if (e->vdw_radius == 0) {
      defaulted.insert(e->symbol);
    }
    info.push_back(e);
  }
  for (const auto& s : unknown) {
    out.notes.push_back(
        fmt::format("{}: unknown element '{}': radius {} Å, no bonds", what, s, kDefaultVdw));
  }
  for (const auto& s : defaulted) {
    out.notes.push_back(
        fmt::format("{}: Bondi lists no radius for {}: {} Å", what, s, kDefaultVdw));
  }
  auto vdw = [&](std::size_t i) {
    return (info[i]->vdw_radius > 0 ? info[i]->vdw_radius : kDefaultVdw) * g.radius_scale;
  };
  Vec3 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
          std::numeric_limits<double>::infinity()};
  Vec3 hi{-lo[0], -lo[1], -lo[2]};
  for (std::size_t i = 0; i < m.atoms.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], m.atoms[i].position[a] - vdw(i));
      hi[a] = std::max(hi[a], m.atoms[i].position[a] + vdw(i));
    }
  }
  Vec3 extent{};
  for (int a = 0; a < 3; ++a) extent[a] = hi[a] - lo[a] + 2 * g.margin;
  // s: voxels per ångström, the same on every axis.
  double s = 0;
  Dims dims = g.dims;
  if (dims[0] > 0) {
    for (int a = 0; a < 3; ++a) {
      if (dims[a] < 2) throw LoadError(fmt::format("{}: a molecule grid needs dims >= 2", what));
    }
    s = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) s = std::min(s, static_cast<double>(dims[a] - 1) / extent[a]);
  } else {
    s = g.voxel > 0 ? 1.0 / g.voxel
                    : static_cast<double>(g.size - 1) / std::max({extent[0], extent[1], extent[2]});
    for (int a = 0; a < 3; ++a) {
      const double n = std::ceil(extent[a] * s) + 1;
      if (!(n < 1e9)) {
        throw LoadError(
            fmt::format("{}: the molecule spans {:.4g} Å; at {:.4g} Å per voxel that is "
                        "past any memory limit",
                        what, extent[a], 1 / s));
      }
      dims[a] = static_cast<std::int64_t>(n);
    }
  }
  check_budget(dims, 1, max_bytes, what);
  const Vec3 centre{(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2};
  auto to_voxel = [&](const Vec3& p) {
    Vec3 v{};
    for (int a = 0; a < 3; ++a)
      v[a] = (p[a] - centre[a]) * s + 0.5 * static_cast<double>(dims[a] - 1);
    return v;
  };
  Scene scene;
  scene.name = m.name.empty() ? "molecule" : m.name;
  for (std::size_t i = 0; i < m.atoms.size(); ++i) {
    scene.spheres.push_back({to_voxel(m.atoms[i].position), vdw(i) * s, info[i]->value});
  }
  if (g.bonds) {
    // Neighbour search on a grid of cells as wide as the longest possible bond, so that looking
    // at the 27 cells around an atom finds every partner: linear in the atoms, and exact.
    double max_cov = 0;
    for (const auto* e : info) max_cov = std::max(max_cov, e->covalent_radius);
    const double cell = std::max(2 * max_cov + kBondTolerance, 1.0);
    std::unordered_map<std::uint64_t, std::vector<std::size_t>> cells;
    auto key = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
      return (static_cast<std::uint64_t>(x & 0x1fffff) << 42) |
             (static_cast<std::uint64_t>(y & 0x1fffff) << 21) |
             static_cast<std::uint64_t>(z & 0x1fffff);
    };
    auto cell_of = [&](const Vec3& p, int a) {
      return static_cast<std::int64_t>(std::floor((p[a] - lo[a]) / cell));
    };
    constexpr std::size_t kMaxPerCell = 512;  // real matter holds a few dozen atoms per cell
    for (std::size_t i = 0; i < m.atoms.size(); ++i) {
      const Vec3& p = m.atoms[i].position;
      auto& c = cells[key(cell_of(p, 0), cell_of(p, 1), cell_of(p, 2))];
      c.push_back(i);
      if (c.size() > kMaxPerCell) {
        // Piled-up atoms would make the bond search quadratic; no molecule looks like this.
        throw LoadError(
            fmt::format("{}: more than {} atoms within {:.3g} Å of each other (duplicated "
                        "coordinates?); load without bonds",
                        what, kMaxPerCell, cell));
      }
    }
    for (std::size_t i = 0; i < m.atoms.size(); ++i) {
      if (info[i]->covalent_radius == 0) continue;
      const Vec3& p = m.atoms[i].position;
      const std::int64_t cx = cell_of(p, 0), cy = cell_of(p, 1), cz = cell_of(p, 2);
      for (std::int64_t dz = -1; dz <= 1; ++dz) {
        for (std::int64_t dy = -1; dy <= 1; ++dy) {
          for (std::int64_t dx = -1; dx <= 1; ++dx) {
            const auto it = cells.find(key(cx + dx, cy + dy, cz + dz));
            if (it == cells.end()) continue;
            for (std::size_t j : it->second) {
              if (j <= i || info[j]->covalent_radius == 0) continue;
              const double d = dist(p, m.atoms[j].position);
              if (d > 0.1 &&
                  d < info[i]->covalent_radius + info[j]->covalent_radius + kBondTolerance) {
                scene.cylinders.push_back(
                    {to_voxel(p), to_voxel(m.atoms[j].position), g.bond_radius * s, kBondValue});
              }
            }
          }
        }
      }
    }
  }
  out.volume = voxelize(scene, dims);
  out.scene = std::move(scene);
  out.spacing = {1 / s, 1 / s, 1 / s};
  out.spacing_unit = "Å";
  for (int a = 0; a < 3; ++a) {
    out.axes[a] = {0, 0, 0};
    out.axes[a][a] = 1 / s;
    out.origin[a] = centre[a] - 0.5 * static_cast<double>(dims[a] - 1) / s;
  }
  return out;
}

}  // namespace drc
