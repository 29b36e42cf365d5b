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

#include "api/optimize.h"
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

// Runs one JSON operation of the API on the request read from `path`; prints the result on stdout
// or the problem document on stderr.
template <typename Operation>
int run_operation(const std::string& path, bool pretty, Operation operation) {
  try {
    const std::string text = read_input(path);
    std::cout << dump(operation(vigil::api::parse_json_text(text)), pretty) << "\n";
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

  CLI::App* optimize = app.add_subcommand(
      "optimize", "Plan light and sleep for one or more workers given as a JSON request; print the plans as JSON.");
  optimize->footer(
      "The request names the objective (shift_alertness or cumulative_alertness), the horizon (start,\n"
      "end: ISO-8601 with offset, whole seconds), the tunable light (max_lux, step_minutes), naps,\n"
      "preparation_days (planned before the horizon; the plan window, preparation included, is at most\n"
      "60 days), the method (default or gradient_descent), step_minutes (trace sampling) and the\n"
      "workers: id, shifts, habitual_light, tau_hours, light_limits; see examples/optimize-*.json.\n"
      "Each worker's plan holds its light segments and sleep episodes over the plan window, the trace\n"
      "`vigil simulate` gives for them, a summary over the horizon, the spontaneous, periodic-guess and\n"
      "CNS baselines, and the optimiser's report. An invalid request prints an RFC 9457 problem\n"
      "document, naming each bad field by JSON pointer, on stderr.\n"
      "Exit status: 0 success, 2 invalid request or unreadable file, 3 solver failure.");
  optimize->add_option("FILE", path, "request file, or - for standard input")->capture_default_str();
  optimize->add_flag("--pretty", pretty, "indent the JSON output");

  CLI::App* reproduce = app.add_subcommand(
      "reproduce", "Print the seed paper's model figures beside vigil's own, as a table.");

  CLI11_PARSE(app, argc, argv);

  try {
    if (simulate->parsed())
      return run_operation(path, pretty, [](const nlohmann::json& r) { return vigil::api::run_simulation(r); });
    if (optimize->parsed())
      return run_operation(path, pretty, [](const nlohmann::json& r) { return vigil::api::run_optimization(r); });
    if (reproduce->parsed()) return vigil::run_reproduce(std::cout);
  } catch (const std::exception& e) {
    // A bug, or the machine ran out of memory: say so instead of aborting with a core dump.
    std::cerr << "vigil: internal error: " << e.what() << "\n";
  }
  return 1;
}
