// `vigil reproduce`: the seed paper's figures beside vigil's own (paper/reproduce.h).
#include <iostream>

#include <CLI/CLI.hpp>

#include "cli/commands.h"
#include "paper/reproduce.h"

namespace vigil::cli {

Subcommand add_reproduce_command(CLI::App& app) {
  CLI::App* command =
      app.add_subcommand("reproduce", "Print the seed paper's model figures beside vigil's own, as a table.");
  return {command, [] { return run_reproduce(std::cout); }};
}

}  // namespace vigil::cli
