// libFuzzer target: parse_xyz, then the voxelization of what it accepted on a small fixed grid.
#include "harness/io/load_xyz.hpp"
#include "tests/fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace drc;
  fuzz::refuse_ok([&] {
    const Molecule m = parse_xyz(fuzz::input(data, size), "fuzz.xyz");
    fuzz::check(!m.atoms.empty());
    MoleculeGrid g;
    g.dims = {20, 16, 12};
    g.bonds = size % 2 == 1;
    const LoadedVolume l = voxelize_molecule(m, g, fuzz::kBudget, "fuzz.xyz");
    fuzz::check(l.volume.dims() == g.dims);
  });
  return 0;
}
