// The `vigil` command line: one subcommand per operation of the API, reading JSON and writing JSON,
// so that scripts get exactly what the HTTP server answers, and `vigil serve`, the HTTP server.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <unordered_map>
#include <vector>

#include <malloc.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include "api/optimize.h"
#include "api/plot_svg.h"
#include "api/problem.h"
#include "api/simulate.h"
#include "server/http_server.h"
#include "server/plan_service.h"
#include "paper/reproduce.h"
#include "server/sqlite_plan_store.h"

namespace {

// From project(vigil VERSION ...) in CMakeLists.txt.
constexpr const char* kVersion = VIGIL_VERSION;

constexpr int kExitInvalidInput = 2;
constexpr int kExitSolverFailure = 3;

// The request file could not be read: a usage error, reported as plain text naming the file.
struct UnreadableInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// An output file (vigil optimize --svg) could not be written: exit status 1, plain text.
struct UnwritableOutput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// `vigil optimize --svg DIR`: DIR/<worker>.svg for every worker of `plan` (file names from
// plot_file_stem; DIR is created if missing).
void write_plan_svgs(const nlohmann::json& plan, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw UnwritableOutput("cannot create " + dir + ": " + ec.message());
  std::vector<std::string> ids;
  for (const nlohmann::json& w : plan.at("workers")) ids.push_back(w.at("id").get<std::string>());
  const std::vector<std::string> stems = vigil::api::plot_file_stems(ids);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::filesystem::path file = std::filesystem::path(dir) / (stems[i] + ".svg");
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out << vigil::api::render_plan_svg(plan, ids[i]);
    out.close();
    if (!out) throw UnwritableOutput("cannot write " + file.string() + ": " + std::strerror(errno));
  }
}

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
  } catch (const UnwritableOutput& e) {
    std::cerr << "vigil: " << e.what() << "\n";
    return 1;
  } catch (const vigil::api::ProblemError& problem) {
    std::cerr << dump(problem.to_json(), pretty) << "\n";
    return problem.status() >= 500 ? kExitSolverFailure : kExitInvalidInput;
  }
}

struct ServeOptions {
  vigil::server::HttpServerOptions http;
  int workers = 0;  // 0: the number of cores
  std::size_t queue_limit = 64;
  double request_timeout_seconds = 30.0;
  double heartbeat_seconds = 15.0;
  std::string log_level = "info";
  std::string data_dir = "./vigil-data";
  std::string retention = "7d";
  bool memory = false;  // the in-memory store: nothing survives a restart
  std::string api_keys_file;  // "": no authentication
};

// --api-keys FILE: one key per line, optionally followed by whitespace and a name (the owner of the
// plans submitted with it; keys sharing a name share plans). Without a name the key is its own
// owner. Blank lines and lines starting with # are skipped. Throws std::runtime_error naming the
// file and line for anything else.
std::unordered_map<std::string, std::string> load_api_keys(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read the API keys file " + path + ": " + std::strerror(errno));
  std::unordered_map<std::string, std::string> keys;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream fields(line);
    std::string key, name;
    if (!(fields >> key) || key[0] == '#') continue;
    std::getline(fields >> std::ws, name);
    while (!name.empty() && std::isspace(static_cast<unsigned char>(name.back()))) name.pop_back();
    for (char c : key)
      if (c < 0x21 || c > 0x7e)
        throw std::runtime_error(path + ":" + std::to_string(n) + ": an API key must be visible ASCII");
    if (!keys.emplace(key, name.empty() ? key : name).second)
      throw std::runtime_error(path + ":" + std::to_string(n) + ": duplicate API key");
  }
  if (in.bad()) throw std::runtime_error("cannot read the API keys file " + path + ": " + std::strerror(errno));
  if (keys.empty()) throw std::runtime_error("the API keys file " + path + " holds no keys");
  return keys;
}

// "7d", "12h", "30m", "90s" or plain seconds; 0 keeps finished plans forever.
std::chrono::seconds parse_duration(const std::string& text) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    throw CLI::ValidationError("--retention", "not a duration: " + text + " (e.g. 7d, 12h, 30m, 90s)");
  }
  const std::string unit = text.substr(used);
  double scale = 0;
  if (unit.empty() || unit == "s") scale = 1;
  else if (unit == "m") scale = 60;
  else if (unit == "h") scale = 3600;
  else if (unit == "d") scale = 86400;
  if (scale == 0 || !(value >= 0) || value * scale > 1e12)
    throw CLI::ValidationError("--retention", "not a duration: " + text + " (e.g. 7d, 12h, 30m, 90s)");
  return std::chrono::seconds(static_cast<long long>(value * scale));
}

int hardware_threads() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

// A plan allocates and frees a few MiB of trajectories per worker. With glibc's dynamic thresholds
// the service's threads hand that memory back to the kernel after each plan and fault it in again
// for the next (~800 page faults per plan against ~50 in a one-shot process): 15-25 % of the CPU
// a plan costs in the server (bench/bench_service.cpp). Fixed thresholds keep it: blocks below
// 32 MiB come from the heap (a request body is at most --body-limit, 1 MiB by default), and up to
// 128 MiB of free heap stays mapped for the next plan.
void keep_freed_memory_for_reuse() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 128 << 20);
}

// `vigil serve`: logs go to standard error, one line per request; the first line after start-up
// says "listening on http://HOST:PORT" with the port actually bound.
int run_serve(ServeOptions options) {
  keep_freed_memory_for_reuse();
  auto logger = spdlog::stderr_logger_mt("vigil");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e%z %l %v");
  spdlog::set_level(spdlog::level::from_str(options.log_level));
  spdlog::flush_on(spdlog::level::trace);

  const int workers = options.workers > 0 ? options.workers : hardware_threads();
  vigil::server::PlanServiceOptions plan_options;
  plan_options.threads = workers;
  plan_options.queue_limit = options.queue_limit;
  vigil::server::HttpServerOptions http = options.http;
  if (http.request_threads <= 0) http.request_threads = hardware_threads();
  http.request_timeout = std::chrono::milliseconds(static_cast<long long>(options.request_timeout_seconds * 1000.0));
  http.sse_heartbeat = std::chrono::milliseconds(static_cast<long long>(options.heartbeat_seconds * 1000.0));

  if (!options.api_keys_file.empty()) {
    try {
      http.api_keys = std::make_shared<const std::unordered_map<std::string, std::string>>(
          load_api_keys(options.api_keys_file));
    } catch (const std::exception& e) {
      spdlog::critical("cannot start: {}", e.what());
      return 1;
    }
  }
  std::string store_description = "memory";
  if (!options.memory) {
    try {
      const std::chrono::seconds retention = parse_duration(options.retention);
      auto store = std::make_shared<vigil::server::SqlitePlanStore>(options.data_dir, retention);
      store_description = store->path().string();
      plan_options.store = std::move(store);
    } catch (const std::exception& e) {
      spdlog::critical("cannot start: {}", e.what());
      return 1;
    }
  }

  vigil::server::PlanService plans(plan_options);
  std::unique_ptr<vigil::server::HttpServer> server;
  try {
    server = std::make_unique<vigil::server::HttpServer>(http, plans);
  } catch (const std::system_error& e) {
    spdlog::critical("{}", e.what());
    return 1;
  }
  spdlog::info("vigil {} listening on {} (workers={} queue_limit={} io_threads={} request_threads={} "
               "body_limit={} request_timeout_s={} store={} retention={} api_keys={})",
               kVersion, server->url(), workers, plan_options.queue_limit, http.io_threads, http.request_threads,
               http.body_limit, options.request_timeout_seconds, store_description,
               options.memory ? "-" : options.retention, http.api_keys ? http.api_keys->size() : 0);
  server->run();
  spdlog::info("HTTP server stopped; stopping the plan service (grace 10 s)");
  const auto t0 = std::chrono::steady_clock::now();
  plans.stop(std::chrono::seconds(10));
  spdlog::info("plan service stopped in {:.0f} ms; exiting",
               std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  server.reset();
  return 0;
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
      "CNS baselines, and the optimizer's report. An invalid request prints an RFC 9457 problem\n"
      "document, naming each bad field by JSON pointer, on stderr.\n"
      "Exit status: 0 success, 2 invalid request or unreadable file, 3 solver failure.");
  optimize->add_option("FILE", path, "request file, or - for standard input")->capture_default_str();
  optimize->add_flag("--pretty", pretty, "indent the JSON output");
  std::string svg_dir;
  optimize->add_option("--svg", svg_dir,
                       "also write one SVG figure per worker, DIR/<worker>.svg (DIR is created if missing)")
      ->type_name("DIR");

  CLI::App* reproduce = app.add_subcommand(
      "reproduce", "Print the seed paper's model figures beside vigil's own, as a table.");

  ServeOptions serve_options;
  CLI::App* serve = app.add_subcommand("serve", "Serve the API over HTTP/1.1 (see openapi.yaml, also at GET /openapi.yaml).");
  serve->footer(
      "Endpoints: POST /v1/simulations, POST /v1/plans, GET /v1/plans, GET|DELETE /v1/plans/{id},\n"
      "GET /v1/plans/{id}/result, GET /v1/plans/{id}/events (Server-Sent Events), GET /healthz, /readyz,\n"
      "/metrics (Prometheus), /openapi.yaml. Logs (one line per request) go to standard error; with\n"
      "--port 0 the line \"listening on http://HOST:PORT\" gives the port chosen. SIGTERM or SIGINT\n"
      "stops accepting, cancels running plans (within 10 s) and exits 0.");
  serve->add_option("--host", serve_options.http.host, "IP address to listen on")->capture_default_str();
  serve->add_option("--port", serve_options.http.port, "TCP port; 0 picks a free one")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  serve->add_option("--workers", serve_options.workers, "CPU threads that run plans (default: the number of cores)")
      ->check(CLI::Range(1, 1024));
  serve->add_option("--queue-limit", serve_options.queue_limit,
                    "plans waiting for a worker before POST /v1/plans answers 503")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
  serve->add_option("--body-limit", serve_options.http.body_limit,
                    "largest request body in bytes (suffixes KiB, MiB accepted); larger gets 413")
      ->capture_default_str()
      ->transform(CLI::AsSizeValue(false))
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 30));
  serve->add_option("--io-threads", serve_options.http.io_threads, "threads running the sockets")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  serve->add_option("--simulation-threads", serve_options.http.request_threads,
                    "threads running synchronous simulations and request validation (default: the number of cores)")
      ->check(CLI::Range(1, 1024));
  serve->add_option("--request-timeout", serve_options.request_timeout_seconds,
                    "seconds a client has to send a request (and to read each part of a response); also the "
                    "keep-alive idle time")
      ->capture_default_str()
      ->check(CLI::Range(0.05, 3600.0));
  serve->add_option("--heartbeat", serve_options.heartbeat_seconds, "seconds between comment lines on event streams")
      ->capture_default_str()
      ->check(CLI::Range(0.05, 3600.0));
  serve->add_option("--log-level", serve_options.log_level, "trace, debug, info, warn, error, critical or off")
      ->capture_default_str()
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  serve->add_option("--data-dir", serve_options.data_dir,
                    "directory of the plan store (plans.sqlite3, created if missing)")
      ->capture_default_str();
  serve->add_option("--retention", serve_options.retention,
                    "how long finished plans stay readable: 7d, 12h, 30m, 90s or seconds; 0 forever")
      ->capture_default_str()
      ->check([](const std::string& v) {
        try {
          parse_duration(v);
          return std::string();
        } catch (const CLI::ValidationError&) {
          return "not a duration: " + v + " (e.g. 7d, 12h, 30m, 90s)";
        }
      });
  serve->add_option("--api-keys", serve_options.api_keys_file,
                    "file of API keys, one per line (\"KEY [NAME]\"): /v1 then needs Authorization: Bearer KEY "
                    "and each key sees only its own plans")
      ->type_name("FILE");
  serve->add_flag("--memory", serve_options.memory,
                  "keep plans in memory only (lost on restart) instead of in --data-dir");
  // Every flag of `vigil serve` may also come from VIGIL_<FLAG> (flags win).
  for (CLI::Option* opt : serve->get_options()) {
    const std::string name = opt->get_single_name();
    if (name.empty() || name == "help") continue;
    std::string env = "VIGIL_";
    for (char c : name) env += c == '-' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    opt->envname(env);
  }
  serve_options.http.request_threads = 0;

  CLI11_PARSE(app, argc, argv);

  try {
    if (simulate->parsed())
      return run_operation(path, pretty, [](const nlohmann::json& r) { return vigil::api::run_simulation(r); });
    if (optimize->parsed())
      return run_operation(path, pretty, [&svg_dir](const nlohmann::json& r) {
        nlohmann::json plan = vigil::api::run_optimization(r);
        if (!svg_dir.empty()) write_plan_svgs(plan, svg_dir);
        return plan;
      });
    if (reproduce->parsed()) return vigil::run_reproduce(std::cout);
    if (serve->parsed()) return run_serve(serve_options);
  } catch (const std::exception& e) {
    // A bug, or the machine ran out of memory: say so instead of aborting with a core dump.
    std::cerr << "vigil: internal error: " << e.what() << "\n";
  }
  return 1;
}
