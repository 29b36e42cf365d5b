// The `vigil` command line: one subcommand per operation of the API, reading JSON and writing JSON,
// so that scripts get exactly what the HTTP server will later answer.
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "api/problem.h"
#include "api/simulate.h"
#include "server/reproduce.h"

namespace {

// From project(vigil VERSION ...) in CMakeLists.txt.
constexpr const char* kVersion = VIGIL_VERSION;

constexpr int kExitInvalidInput = 2;
constexpr int kExitSolverFailure = 3;

// The request file could not be read: a usage error, reported as plain text naming the file.
struct UnreadableInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string read_input(const std::string& path) {
  if (path == "-") return std::string(std::istreambuf_iterator<char>(std::cin), {});
  // A directory opens fine and reads as empty, which would be misreported as malformed JSON.
  if (std::filesystem::is_directory(path)) throw UnreadableInput("cannot read " + path + ": is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UnreadableInput("cannot read " + path + ": " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw UnreadableInput("cannot read " + path + ": " + std::strerror(errno));
  return text.str();
}

std::string dump(const nlohmann::json& j, bool pretty) { return pretty ? j.dump(2) : j.dump(); }

int run_simulate(const std::string& path, bool pretty) {
  try {
    const std::string text = read_input(path);
    std::cout << dump(vigil::api::run_simulation(vigil::api::parse_json_text(text)), pretty) << "\n";
    return 0;
  } catch (const UnreadableInput& e) {
    std::cerr << "vigil: " << e.what() << "\n";
    return kExitInvalidInput;
  } catch (const vigil::api::ProblemError& problem) {
    std::cerr << dump(problem.to_json(), pretty) << "\n";
    return problem.status() >= 500 ? kExitSolverFailure : kExitInvalidInput;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"vigil: sleep and circadian models (Phillips-Robinson, three-process) for shift workers.",
               "vigil"};
  app.set_version_flag("--version", std::string("vigil ") + kVersion);
  app.require_subcommand(1);
  app.footer(
      "Exit codes: 0 success, 1 other failure, 2 invalid input (problem JSON on stderr),\n"
      "3 solver failure (problem JSON on stderr); command-line errors use CLI11's codes.");

  std::string path = "-";
  bool pretty = false;
  CLI::App* simulate =
      app.add_subcommand("simulate", "Simulate one schedule given as a JSON request; print the result as JSON.");
  simulate->footer(
      "The request names the model, the horizon (start, end: ISO-8601 with offset), shifts, sleep,\n"
      "light and optional observations; see examples/simulate-*.json. The result holds the sampled\n"
      "traces, the sleep episodes, a summary and, with observations, the calibration. An invalid\n"
      "request prints an RFC 9457 problem document, naming each bad field by JSON pointer, on stderr.\n"
      "Exit status: 0 success, 2 invalid request or unreadable file, 3 solver failure.");
  simulate->add_option("FILE", path, "request file, or - for standard input")->capture_default_str();
  simulate->add_flag("--pretty", pretty, "indent the JSON output");

  CLI::App* reproduce = app.add_subcommand(
      "reproduce", "Print the seed paper's model figures beside vigil's own, as a table.");

  CLI11_PARSE(app, argc, argv);

  try {
    if (simulate->parsed()) return run_simulate(path, pretty);
    if (reproduce->parsed()) return vigil::run_reproduce(std::cout);
  } catch (const std::exception& e) {
    // A bug, or the machine ran out of memory: say so instead of aborting with a core dump.
    std::cerr << "vigil: internal error: " << e.what() << "\n";
  }
  return 1;
}
