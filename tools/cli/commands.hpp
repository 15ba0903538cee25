#pragma once
#include <CLI/CLI.hpp>

namespace drc::cli {

void add_list(CLI::App& app);
void add_render(CLI::App& app);
void add_verify(CLI::App& app);
void add_montage(CLI::App& app);
void add_datasets(CLI::App& app);
void add_convert(CLI::App& app);
void add_run(CLI::App& app, int argc, char** argv);
void add_results(CLI::App& app);  // table, export, compare (tools/cli/results.cpp)
void add_hardcases(CLI::App& app, int argc, char** argv);  // tools/cli/hardcases.cpp
void add_merge(CLI::App& app, int argc, char** argv);      // tools/cli/merge.cpp

/// Exit status set by the subcommand that ran (0 unless it found a failure).
int exit_code();
void set_exit_code(int code);

}  // namespace drc::cli
