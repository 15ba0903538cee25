// drc montage: a view preset of one volume rendered into one PNG grid (the paper's Fig. 3 and 4).
#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

#include "harness/core/views.hpp"
#include "harness/io/image_files.hpp"
#include "harness/io/image_io.hpp"
#include "tools/cli/commands.hpp"
#include "tools/cli/options.hpp"

namespace drc::cli {

namespace {

struct MontageCommand {
  RenderOptions opt;
  std::string views = "paper12", out;
  int columns = 4;
  bool no_labels = false;
};

void run(MontageCommand& c) {
  if (c.out.empty()) throw std::invalid_argument("--out is required");
  check_outputs({c.out});
  const KernelInfo& kernel = find_kernel(c.opt.kernel);
  RenderParams params = c.opt.params();
  const ParallelOptions parallel = c.opt.parallel();
  const ImageEffects effects = c.opt.effects();
  const Vec3 up = c.opt.up_vector();
  const ScreenFrame asked = c.opt.screen_frame();
  const Vec3 background = c.opt.background_colour();
  if (image_format_for(c.out, "--out") != ImageFormat::png) {
    throw std::invalid_argument(fmt::format("--out '{}': a montage is a PNG", c.out));
  }
  const auto views = preset_views(c.views, c.opt.precision);
  if (c.columns < 1 || static_cast<std::size_t>(c.columns) > views.size()) {
    throw std::invalid_argument(
        fmt::format("--columns must be in [1, {}] (the views of {}), not {}", views.size(), c.views,
                    c.columns));
  }
  const LoadedVolume loaded = load_volume(c.opt.volume_source());
  c.opt.resolve_transfer(params, loaded.volume);
  complete_params(params, loaded.volume);
  const ThreadLimit limit(c.opt.threads);
  std::vector<Image8> tiles;
  const bool progress = ::isatty(2) != 0;  // a terminal: a log keeps only the outcome
  for (std::size_t i = 0; i < views.size(); ++i) {
    const Vec3 spacing = loaded.render_spacing();
    const View view(loaded.volume.dims(),
                    grid_direction(views[i].direction, spacing, c.opt.precision), spacing);
    ScreenFrame frame_of_view = asked;
    Vec3 lo{}, hi{};
    if (c.opt.fit && occupied_box(loaded.volume, params.threshold, lo, hi)) {
      frame_of_view = fit_frame(view, asked, up, lo, hi);
      frame_of_view.zoom = asked.zoom;
      frame_of_view.pan[0] = asked.pan[0];
      frame_of_view.pan[1] = asked.pan[1];
    }
    const Screen screen = make_screen(view, frame_of_view, up);
    const Frame frame =
        render_frame(kernel, {loaded.volume, view, screen, params}, parallel, nullptr, effects);
    tiles.push_back(with_background(shade_image(frame.screen), frame.screen, background, false));
    if (!c.no_labels) {
      const IVec3& d = view.direction();
      draw_label(tiles.back(), views[i].label.size() <= 4
                                   ? fmt::format("{} ({},{},{})", views[i].label, d[0], d[1], d[2])
                                   : views[i].label);
    }
    if (progress) std::fprintf(stderr, "\rmontage: view %zu of %zu", i + 1, views.size());
  }
  if (progress) std::fprintf(stderr, "\n");
  write_png(c.out, montage(tiles, c.columns));
  fmt::print("wrote {} ({} views, kernel {})\n", c.out, views.size(), kernel.name);
}

}  // namespace

void add_montage(CLI::App& app) {
  auto c = std::make_shared<MontageCommand>();
  auto* cmd = app.add_subcommand("montage", "Render a view preset of one volume into a PNG grid");
  c->opt.add_volume(cmd);
  c->opt.add_view(cmd, false);
  c->opt.add_kernel(cmd);
  cmd->add_option("--views", c->views, "View preset: paper12, axes6")->capture_default_str();
  cmd->add_option("--columns", c->columns, "Tiles per row (at most the number of views)")
      ->capture_default_str()
      ->check(integer_in(1, 10000));
  cmd->add_flag("--no-labels", c->no_labels,
                "Leave the tiles unlabelled (default: each names its view and direction)");
  cmd->add_option("--out", c->out, "Output PNG")->required();
  cmd->callback([c] { run(*c); });
}

}  // namespace drc::cli
