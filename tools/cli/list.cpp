#include <fmt/format.h>

#include "harness/core/kernel.hpp"
#include "harness/core/views.hpp"
#include "harness/scenes/generators.hpp"
#include "harness/scenes/scene.hpp"
#include "tools/cli/commands.hpp"

namespace drc::cli {

namespace {
int g_exit_code = 0;
}
int exit_code() {
  return g_exit_code;
}
void set_exit_code(int code) {
  g_exit_code = code;
}

void add_list(CLI::App& app) {
  auto* cmd = app.add_subcommand("list",
                                 "List the kernels (with the projections each serves), scenes, "
                                 "generators and view presets");
  cmd->callback([] {
    fmt::print("kernels:\n");
    fmt::print("  {:<12} {:<7} {:<8} {:<6} {}\n", "name", "integer", "exactly", "space", "what");
    for (const auto& k : kernel_table()) {
      fmt::print("  {:<12} {:<7} {:<8} {:<6} {}  [{}]\n", k.name, k.integer_only ? "yes" : "no",
                 k.exactly_once ? "once" : "no", k.space == IndexSpace::rays ? "rays" : "pixels",
                 k.summary, k.source);
      std::string served;
      for (Projection p :
           {Projection::first_hit, Projection::mip, Projection::xray, Projection::composite}) {
        if (k.projections & projection_bit(p))
          served += (served.empty() ? "" : ", ") + std::string(projection_name(p));
      }
      fmt::print("  {:<12} projections: {}\n", "", served);
    }
    fmt::print("scenes:\n");
    for (const auto& s : scene_table()) {
      fmt::print("  {:<14} {} (projection {})\n", s.name, s.description,
                 projection_name(scene_default_projection(s.name)));
    }
    fmt::print("generators (parameters: drc datasets):\n");
    for (const auto& g : generator_table()) {
      fmt::print("  {:<14} {} (projection {})\n", g.name, g.description,
                 projection_name(scene_default_projection(g.name)));
    }
    fmt::print(
        "view presets:\n  paper12      twelve views spread over the sphere (Fibonacci spiral)\n"
        "  axes6        the six axis directions\n");
  });
}

}  // namespace drc::cli
