// drc merge: the results files of `drc run CONFIG --shard I/N` (I = 0..N-1) into the one results
// file an unsharded run writes (harness/experiment/shard.hpp says what is checked).
#include <cstdio>
#include <string>
#include <vector>

#include "harness/experiment/shard.hpp"
#include "tools/cli/commands.hpp"

namespace drc::cli {

namespace {

struct MergeCommand {
  std::string output;
  std::vector<std::string> inputs;
  std::string command_line;
};

}  // namespace

void add_merge(CLI::App& app, int argc, char** argv) {
  auto c = std::make_shared<MergeCommand>();
  for (int i = 0; i < argc; ++i) c->command_line += (i ? " " : "") + std::string(argv[i]);
  auto* cmd = app.add_subcommand(
      "merge",
      "Merge the shard files of drc run --shard I/N into one results file (same config, schema, "
      "git commit and build; every case exactly once)");
  cmd->add_option("output", c->output,
                  "Merged results file (JSON), written through a temporary file")
      ->required();
  cmd->add_option("shards", c->inputs, "The N shard files, in any order")->required();
  cmd->callback([c] {
    const std::size_t n = merge_result_files(c->output, c->inputs, c->command_line);
    std::fprintf(stderr, "drc merge: %zu shard files, %zu cases -> %s\n", c->inputs.size(), n,
                 c->output.c_str());
  });
}

}  // namespace drc::cli
