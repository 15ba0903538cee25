#include <fmt/format.h>

#include "harness/kernel.hpp"
#include "harness/scene.hpp"
#include "harness/views.hpp"
#include "tools/cli/commands.hpp"

namespace drc::cli {

namespace {
int g_exit_code = 0;
}
int exit_code() { return g_exit_code; }
void set_exit_code(int code) { g_exit_code = code; }

void add_list(CLI::App& app) {
  auto* cmd = app.add_subcommand("list", "List the kernels, scenes and view presets");
  cmd->callback([] {
    fmt::print("kernels:\n");
    fmt::print("  {:<12} {:<7} {:<8} {:<6} {}\n", "name", "integer", "exactly", "space", "what");
    for (const auto& k : kernel_table()) {
      fmt::print("  {:<12} {:<7} {:<8} {:<6} {}  [{}]\n", k.name, k.integer_only ? "yes" : "no",
                 k.exactly_once ? "once" : "no", k.space == IndexSpace::rays ? "rays" : "pixels",
                 k.summary, k.source);
    }
    fmt::print("scenes:\n");
    for (const auto& s : scene_table()) fmt::print("  {:<12} {}\n", s.name, s.description);
    fmt::print("view presets:\n  paper12      twelve views spread over the sphere (Fibonacci spiral)\n"
               "  axes6        the six axis directions\n");
  });
}

}  // namespace drc::cli
