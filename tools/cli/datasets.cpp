// drc datasets: every built-in scene and generator with its parameters and defaults, and the file
// formats --volume reads.
#include <fmt/format.h>

#include "harness/io/volume_source.hpp"
#include "harness/scenes/generators.hpp"
#include "harness/scenes/scene.hpp"
#include "tools/cli/commands.hpp"

namespace drc::cli {

void add_datasets(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "datasets", "List the built-in scenes and generators (with parameters) and the file formats");
  cmd->callback([] {
    fmt::print("analytic scenes (--scene NAME --dims N [--seed S]; exact geometry kept):\n");
    for (const auto& s : scene_table()) fmt::print("  {:<15} {}\n", s.name, s.description);
    fmt::print("generators (--scene NAME --dims N [--seed S] [--param NAME=VALUE ...]):\n");
    for (const auto& g : generator_table()) {
      fmt::print("  {:<15} {}\n", g.name, g.description);
      for (const auto& p : g.params) {
        fmt::print("      {:<11} default {:<9} {}\n", p.name, p.fallback, p.help);
      }
    }
    fmt::print("file formats (--volume FILE [--format NAME]):\n");
    for (const auto& f : formats_table()) {
      fmt::print("  {:<6} {:<18} {}\n", f.name, f.extensions, f.description);
    }
    fmt::print(
        "molecule parameters (pdb, xyz): voxel=A (size in Å), size=N (longest axis, default 128),\n"
        "  margin=A (default 2), radius_scale=F (default 1), bonds=0|1 (default 0),\n"
        "  bond_radius=A (default 0.2), water=0|1 (pdb, default 0); or --dims X,Y,Z\n"
        "any volume: --resample X,Y,Z --filter nearest|trilinear|box; --max-memory GIB\n");
  });
}

}  // namespace drc::cli
