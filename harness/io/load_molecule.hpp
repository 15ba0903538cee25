// Molecules as volumes: atoms (from PDB or XYZ files, in ångström) become van der Waals spheres
// by element, optionally joined by bond cylinders, fitted into a grid with a margin and voxelized.
// The analytic Scene is returned too, in voxel units, for accuracy work.
//
// Radii: van der Waals from Bondi (J. Phys. Chem. 68, 441, 1964), 2.0 Å for elements his table
// lacks (noted); covalent from Cordero et al. (Dalton Trans. 2008, 2832), used for bonds: atoms i
// and j are bonded when their distance is below r_i + r_j + 0.45 Å (the usual tolerance).
//
// Grid parameters (`--param name=value`, all optional):
//   voxel=A         voxel size in ångström (isotropic); the dims follow from the molecule's box
//   size=N          without --dims or voxel: the longest axis gets N voxels (default 128)
//   margin=A        empty space around the atoms' spheres on every side (default 2)
//   radius_scale=F  multiplies every van der Waals radius (default 1; 0.3 gives ball-and-stick)
//   bonds=0|1       add bond cylinders (default 0; hidden inside full-size spheres)
//   bond_radius=A   bond cylinder radius (default 0.2)
//   water=0|1       PDB only: keep HOH/WAT/DOD residues (default 0: dropped, noted)
// --dims X,Y,Z fixes the grid instead; the molecule is then scaled to fit it.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "harness/io/load_common.hpp"
#include "harness/io/volume_source.hpp"

namespace drc {

/// Bounds of a molecule file: the text a .pdb/.xyz (or its gzip stream, inflated) may hold and the
/// atoms a molecule may have (a PDB file holds at most 99,999 by its fixed columns; a few million
/// atoms already fill any volume drc renders).
inline constexpr std::uint64_t kMaxMoleculeText = std::uint64_t{64} << 20;
inline constexpr std::int64_t kMaxAtoms = 2'000'000;

struct Atom {
  std::string element;  // "C", "Fe", ... ("X" when unknown)
  Vec3 position;        // ångström
};

struct Molecule {
  std::string name;
  std::vector<Atom> atoms;
  std::vector<std::string> notes;
};

struct ElementInfo {
  const char* symbol;
  int number;
  double vdw_radius;       // Bondi, Å; 0 when his table has none
  double covalent_radius;  // Cordero, Å
  double value;            // voxel value of its spheres
};
/// The element by symbol (case-insensitive), or nullptr.
const ElementInfo* find_element(const std::string& symbol);
const ElementInfo* find_element(int atomic_number);

struct MoleculeGrid {
  Dims dims{0, 0, 0};  // fixed grid, or 0: from voxel / size
  double voxel = 0;    // Å; 0: from size
  std::int64_t size = 128;
  double margin = 2.0;
  double radius_scale = 1.0;
  bool bonds = false;
  double bond_radius = 0.2;
  bool water = false;
};

/// Reads the grid parameters; throws std::invalid_argument on a bad value. `pdb` allows `water`.
MoleculeGrid molecule_grid(ParamReader& params, const Dims& dims, bool pdb);

/// The molecule's scene and volume (uint8), spacing in Å. Checks the grid against max_bytes first.
LoadedVolume voxelize_molecule(const Molecule& m, const MoleculeGrid& grid, std::uint64_t max_bytes,
                               const std::string& what);

}  // namespace drc
