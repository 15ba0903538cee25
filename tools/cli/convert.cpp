// drc convert: any volume drc can load (a file in any format, a scene, a generator), optionally
// resampled, written as a raw file with the Open SciVis name name_XxYxZ_type.raw.
#include <fmt/format.h>

#include <filesystem>

#include "harness/io/load_raw.hpp"
#include "tools/cli/commands.hpp"
#include "tools/cli/options.hpp"

namespace drc::cli {

namespace {

struct ConvertCommand {
  RenderOptions opt;
  std::vector<std::string> paths;
  bool force = false;
};

void run(ConvertCommand& c) {
  std::string out;
  if (!c.opt.scene.empty()) {
    if (c.paths.size() != 1 || !c.opt.volume.empty()) {
      throw std::invalid_argument(
          "with --scene, give only the output: drc convert --scene NAME --dims N OUT.raw");
    }
    out = c.paths[0];
  } else {
    if (c.paths.size() != 2)
      throw std::invalid_argument("give an input and an output: drc convert IN OUT.raw");
    if (!c.opt.volume.empty())
      throw std::invalid_argument("give the input once, as IN or as --volume");
    c.opt.volume = c.paths[0];
    out = c.paths[1];
  }
  // Refuse a name that cannot be right before the (possibly long) load.
  const std::filesystem::path p(out);
  std::error_code ec;
  if (!std::filesystem::is_directory(p, ec) && p.extension() != ".raw") {
    throw std::invalid_argument(
        fmt::format("output '{}' must end in .raw (or be a directory)", out));
  }
  const LoadedVolume loaded = load_volume(c.opt.volume_source());
  std::string stem = c.opt.scene;
  if (stem.empty()) {
    stem = std::filesystem::path(c.opt.volume).filename().string();
    for (const char* ext :
         {".gz", ".nii", ".nrrd", ".nhdr", ".raw", ".pdb", ".ent", ".xyz", ".hdr"}) {
      const std::string e = ext;
      if (stem.size() > e.size() && stem.compare(stem.size() - e.size(), e.size(), e) == 0) {
        stem.resize(stem.size() - e.size());
      }
    }
  }
  const std::string path = raw_output_path(out, stem, loaded.volume);
  write_raw_file(loaded.volume, path, c.force);
  const auto [lo, hi] = loaded.volume.range();
  fmt::print("wrote {} ({} {}x{}x{} {}, values [{:.6g}, {:.6g}], spacing {:.6g} {:.6g} {:.6g}{})\n",
             path, loaded.format, loaded.volume.dims()[0], loaded.volume.dims()[1],
             loaded.volume.dims()[2], dtype_name(loaded.volume.dtype()), lo, hi, loaded.spacing[0],
             loaded.spacing[1], loaded.spacing[2],
             loaded.spacing_unit.empty() ? "" : " " + loaded.spacing_unit);
}

}  // namespace

void add_convert(CLI::App& app) {
  auto c = std::make_shared<ConvertCommand>();
  auto* cmd = app.add_subcommand(
      "convert",
      "Write any loadable volume as a raw file named name_XxYxZ_type.raw (Open SciVis style)");
  cmd->add_option("paths", c->paths,
                  "IN OUT.raw (OUT may be a directory, or a name without dims: they are added); "
                  "with --scene only OUT")
      ->required();
  c->opt.add_volume(cmd);
  cmd->add_flag("--force", c->force, "Overwrite an existing output file");
  cmd->footer(
      "The output is written to a temporary file and renamed into place; an existing file is "
      "kept unless --force.");
  cmd->callback([c] { run(*c); });
}

}  // namespace drc::cli
