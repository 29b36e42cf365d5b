// `vigil serve`: the HTTP server (server/http/http_server.h) and the plan service behind it, configured
// by cli/serve_config.h. Logs go to standard error, one line per request; the first line after
// start-up says "listening on http://HOST:PORT" with the port actually bound.
#include <algorithm>
#include <chrono>
#include <iostream>
#include <memory>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include <malloc.h>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include "cli/api_key_file.h"
#include "cli/commands.h"
#include "cli/serve_config.h"
#include "server/http/http_server.h"
#include "server/plans/plan_service.h"
#include "server/store/postgres/postgres_plan_store.h"
#include "server/observability/request_log.h"
#include "server/store/sqlite/sqlite_plan_store.h"
#include "server/webhooks/webhook_destinations.h"
#include "server/webhooks/webhook_sender.h"

namespace vigil::cli {
namespace {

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

void log_to_stderr(const std::string& level, const std::string& format) {
  spdlog::set_default_logger(spdlog::stderr_logger_mt("vigil"));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e%z %l %v");
  server::set_log_format(format == "json" ? server::LogFormat::kJson : server::LogFormat::kText);
  spdlog::set_level(spdlog::level::from_str(level));
  spdlog::flush_on(spdlog::level::trace);
}

server::HttpServerOptions http_options(const ServeConfig& config) {
  server::HttpServerOptions http;
  http.host = config.host;
  http.port = config.port;
  http.io_threads = config.io_threads;
  http.request_threads = config.request_threads > 0 ? config.request_threads : hardware_threads();
  http.body_limit = config.body_limit.bytes;
  http.history_body_limit = config.history_body_limit.bytes;
  http.assessment_body_limit = config.assessment_body_limit.bytes;
  http.request_timeout = config.request_timeout;
  http.sse_heartbeat = config.heartbeat;
  if (const std::optional<Rate>& rate = config.rate_limit) {
    const double burst = config.rate_limit_burst > 0 ? static_cast<double>(config.rate_limit_burst) : rate->count;
    http.rate_limit = server::RateLimit{rate->per_second, std::max(1.0, burst)};
  }
  return http;
}

server::PlanServiceOptions plan_service_options(const ServeConfig& config) {
  server::PlanServiceOptions plan_options;
  plan_options.threads = config.workers > 0 ? config.workers : hardware_threads();
  plan_options.queue_limit = config.queue_limit;
  plan_options.lease = config.lease;
  plan_options.heartbeat = config.lease_renew;
  plan_options.max_attempts = config.max_attempts;
  // Expired leases are looked for at least twice per lease, so that a short lease is rescued soon
  // after it ends (the default lease keeps the default interval).
  plan_options.rescue_interval = std::min(plan_options.rescue_interval, plan_options.lease / 2);
  return plan_options;
}

// Reads the API keys at start (a bad file stops the start) and gives the server the way to read
// them again on SIGHUP (a bad file then keeps the keys in use, logged by the server).
void set_up_api_keys(const ServeConfig& config, server::HttpServerOptions& http) {
  if (config.api_keys_file.empty()) return;
  http.reload_api_keys = [file = config.api_keys_file, webhooks = !config.webhook_secret.empty()] {
    auto keys = std::make_shared<const server::ApiKeys>(load_api_keys(file));
    // A key's default callback could never be sent: refuse the keys instead of every plan of the key.
    if (keys->default_callbacks() > 0 && !webhooks)
      throw std::invalid_argument("the API keys file " + file +
                                  " gives keys default callbacks, but webhooks are off: set --webhook-secret");
    return keys;
  };
  http.api_keys = http.reload_api_keys();
}

void set_up_webhooks(const ServeConfig& config, server::PlanServiceOptions& plan_options) {
  if (config.webhook_secret.empty()) return;
  server::WebhookSenderOptions sender_options;
  sender_options.secret = config.webhook_secret;
  sender_options.destinations = server::parse_webhook_allow(config.webhook_allow);
  sender_options.timeout = config.webhook_timeout;
  plan_options.webhook_sender = server::make_webhook_sender(sender_options);
  plan_options.webhook_delivery.retry_schedule.assign(config.webhook_retry_schedule.begin(),
                                                      config.webhook_retry_schedule.end());
  // A claim outlives its attempt: another replica sends again only after a process died mid-attempt.
  plan_options.webhook_delivery.lease =
      std::max<std::chrono::milliseconds>(std::chrono::minutes(1), 3 * sender_options.timeout);
  spdlog::info("webhooks on (allow={} retry_schedule={} timeout={})", config.webhook_allow,
               format_retry_schedule(config.webhook_retry_schedule), format_duration(config.webhook_timeout));
}

// Opens the plan store of `config` into plan_options.store (none: the service's in-memory one);
// answers its description for the log.
std::string open_store(const ServeConfig& config, server::PlanServiceOptions& plan_options) {
  if (!config.database_url.empty()) {
    server::PostgresPlanStoreOptions store_options;
    store_options.retention = config.retention;
    auto store = std::make_shared<server::PostgresPlanStore>(config.database_url, store_options);
    plan_options.store = store;
    return "postgresql (" + store->description() + ")";
  }
  if (config.memory) return "memory";
  auto store = std::make_shared<server::SqlitePlanStore>(config.data_dir, config.retention, plan_options.max_attempts);
  plan_options.store = store;
  return store->path().string();
}

// Serves until SIGTERM or SIGINT; returns the exit status.
int serve(const ServeConfig& config) {
  keep_freed_memory_for_reuse();
  log_to_stderr(config.log_level, config.log_format);

  server::PlanServiceOptions plan_options = plan_service_options(config);
  server::HttpServerOptions http = http_options(config);
  std::string store_description;
  try {
    set_up_api_keys(config, http);
    set_up_webhooks(config, plan_options);
    store_description = open_store(config, plan_options);
  } catch (const std::exception& e) {
    spdlog::critical("cannot start: {}", e.what());
    return 1;
  }

  server::PlanService plans(plan_options);
  std::unique_ptr<server::HttpServer> server;
  try {
    server = std::make_unique<server::HttpServer>(http, plans);
  } catch (const std::system_error& e) {
    spdlog::critical("{}", e.what());
    return 1;
  }
  spdlog::info(
      "vigil {} listening on {} (workers={} queue_limit={} io_threads={} request_threads={} "
      "body_limit={} request_timeout_s={} store={} retention={} api_keys={} lease_s={} lease_renew_s={} "
      "max_attempts={})",
      kVersion, server->url(), plan_options.threads, plan_options.queue_limit, http.io_threads, http.request_threads,
      http.body_limit, std::chrono::duration<double>(config.request_timeout).count(), store_description,
      config.memory ? "-" : format_duration(config.retention), http.api_keys ? http.api_keys->size() : 0,
      std::chrono::duration<double>(config.lease).count(), std::chrono::duration<double>(config.lease_renew).count(),
      config.max_attempts);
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

Subcommand add_serve_command(CLI::App& app) {
  CLI::App* command = app.add_subcommand("serve", kServeSummary);
  // Everything after `serve`, --help included, goes to parse_serve_config, which knows the flags.
  command->prefix_command();
  command->set_help_flag();
  return {command, [command] {
            const ServeConfigParse parsed = parse_serve_config(command->remaining(), process_environment());
            if (!parsed.help.empty()) {
              std::cout << parsed.help;
              return 0;
            }
            if (!parsed.errors.empty()) {
              for (const std::string& error : parsed.errors) std::cerr << error << "\n";
              std::cerr << "Run with --help for more information.\n";
              return parsed.exit_status;
            }
            return serve(parsed.config);
          }};
}

}  // namespace vigil::cli
