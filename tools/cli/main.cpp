// drc — the command-line front end. Every subcommand is a thin layer over the harness library.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "harness/experiment/config.hpp"
#include "tools/cli/commands.hpp"
#include "tools/cli/options.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "drc: discrete volume ray casting with Figueiredo-Reveilles rays (Salam, Nehlig, "
      "Andres, DGCI 1999)"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Help for every subcommand");
  drc::cli::add_list(app);
  drc::cli::add_render(app);
  drc::cli::add_verify(app);
  drc::cli::add_montage(app);
  drc::cli::add_datasets(app);
  drc::cli::add_convert(app);
  drc::cli::add_run(app, argc, argv);
  drc::cli::add_results(app);
  drc::cli::add_hardcases(app, argc, argv);
  drc::cli::add_merge(app, argc, argv);
  drc::cli::check_numeric_options(app);  // every count and number has its range
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, like every other refusal (CLI11 would print two, without the prefix).
    std::string what = e.what();
    for (char& ch : what) {
      if (ch == '\n' || ch == '\r') ch = ' ';
    }
    std::fprintf(stderr, "drc: error: %s (see drc --help)\n", what.c_str());
    return 2;
  } catch (const drc::ConfigError& e) {
    std::fprintf(stderr, "drc: error: config error at %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "drc: error: %s\n", e.what());
    return 2;
  }
  return drc::cli::exit_code();
}
