// libFuzzer target: parse_pdb, then the voxelization of what it accepted on a small grid, bonds on.
#include "harness/io/load_pdb.hpp"
#include "tests/fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace drc;
  fuzz::refuse_ok([&] {
    const Molecule m = parse_pdb(fuzz::input(data, size), "fuzz.pdb", size % 2 == 0);
    fuzz::check(!m.atoms.empty());
    MoleculeGrid g;
    g.size = 24;
    g.bonds = true;
    const LoadedVolume l = voxelize_molecule(m, g, fuzz::kBudget, "fuzz.pdb");
    fuzz::check(l.scene.has_value() && l.scene->spheres.size() == m.atoms.size());
  });
  return 0;
}
