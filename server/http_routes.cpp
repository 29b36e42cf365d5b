#include "server/http_routes.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <map>
#include <random>

#include <spdlog/spdlog.h>

#include "api/calendar_ics.h"
#include "api/csv_roster.h"
#include "api/plot_svg.h"
#include "api/problem.h"
#include "api/simulate.h"
#include "server/http_metrics.h"
#include "server/web_assets.h"

namespace vigil::server {

namespace {

using nlohmann::json;

constexpr std::string_view kProblemBase = "https://vigil.dev/problems/";
constexpr std::size_t kMaxListLimit = 1000;
constexpr std::size_t kDefaultListLimit = 100;

HttpResponse json_response(int status, const json& body) {
  HttpResponse r;
  r.status = status;
  r.content_type = "application/json";
  // Invalid UTF-8 cannot come out of the api layer's documents, but never throw here.
  r.body = body.dump(-1, ' ', false, json::error_handler_t::replace);
  return r;
}

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return std::tolower(c); });
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// For messages: a bounded, printable echo of something the client sent.
std::string echo(std::string_view s) {
  std::string out;
  for (char c : s.substr(0, 200)) out += (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) ? '?' : c;
  if (s.size() > 200) out += "...";
  return out;
}

// `type` (lower case), optionally with parameters; a charset parameter must name UTF-8.
bool is_media_type(std::string_view value, std::string_view type) {
  const std::size_t semicolon = value.find(';');
  if (lower(trim(value.substr(0, semicolon))) != type) return false;
  while (semicolon != std::string_view::npos && !value.empty()) {
    value.remove_prefix(std::min(value.size(), value.find(';') + 1));
    const std::size_t next = value.find(';');
    const std::string_view param = trim(value.substr(0, next));
    const std::size_t eq = param.find('=');
    if (eq != std::string_view::npos && lower(trim(param.substr(0, eq))) == "charset") {
      std::string cs = lower(trim(param.substr(eq + 1)));
      if (cs.size() >= 2 && cs.front() == '"' && cs.back() == '"') cs = cs.substr(1, cs.size() - 2);
      if (cs != "utf-8" && cs != "utf8") return false;
    }
    if (next == std::string_view::npos) break;
  }
  return true;
}

bool is_json_content_type(std::string_view value) { return is_media_type(value, "application/json"); }
bool is_csv_content_type(std::string_view value) { return is_media_type(value, "text/csv"); }

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// With plus_is_space (HTML forms' convention for queries), '+' is a space; in a path, and in query
// values whose '+' means itself (UTC offsets, zones such as Etc/GMT+1), it stays '+'.
std::string percent_decode(std::string_view s, bool plus_is_space = true) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '+' && plus_is_space) {
      out += ' ';
    } else if (s[i] == '%' && i + 2 < s.size() && hex_value(s[i + 1]) >= 0 && hex_value(s[i + 2]) >= 0) {
      out += static_cast<char>(hex_value(s[i + 1]) * 16 + hex_value(s[i + 2]));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

struct Target {
  std::string path;
  std::map<std::string, std::string> query;  // the first value of each parameter
  std::map<std::string, std::string> query_plus;  // the same, with '+' kept as '+'
};

Target split_target(std::string_view target) {
  Target t;
  const std::size_t q = target.find('?');
  t.path = std::string(target.substr(0, q));
  if (q == std::string_view::npos) return t;
  std::string_view rest = target.substr(q + 1);
  if (const std::size_t hash = rest.find('#'); hash != std::string_view::npos) rest = rest.substr(0, hash);
  while (!rest.empty()) {
    const std::size_t amp = rest.find('&');
    const std::string_view pair = rest.substr(0, amp);
    const std::size_t eq = pair.find('=');
    std::string key = percent_decode(pair.substr(0, eq));
    std::string value = eq == std::string_view::npos ? std::string() : percent_decode(pair.substr(eq + 1));
    if (!key.empty()) {
      t.query_plus.emplace(key, eq == std::string_view::npos ? std::string() : percent_decode(pair.substr(eq + 1), false));
      t.query.emplace(std::move(key), std::move(value));
    }
    if (amp == std::string_view::npos) break;
    rest = rest.substr(amp + 1);
  }
  return t;
}

// A 400 problem about a named part of the request outside the body (a query parameter or a
// header): errors [{pointer: "", parameter: name, detail}].
HttpResponse named_problem(std::string_view kind, std::string_view title, const std::string& name,
                           const std::string& detail) {
  json problem = {{"type", std::string(kProblemBase) + std::string(kind)},
                  {"title", title},
                  {"status", 400},
                  {"detail", name + ": " + detail},
                  {"errors", json::array({{{"pointer", ""}, {"parameter", name}, {"detail", detail}}})}};
  return problem_response(problem);
}

HttpResponse parameter_problem(const std::string& parameter, const std::string& detail) {
  return named_problem("invalid-parameter", "Invalid query parameter", parameter, detail);
}

std::optional<long> parse_integer(const std::string& text) {
  if (text.empty() || text.size() > 18) return std::nullopt;
  if (!std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c); })) return std::nullopt;
  return std::strtol(text.c_str(), nullptr, 10);
}

std::optional<double> parse_seconds(const std::string& text) {
  if (text.empty() || text.size() > 32) return std::nullopt;
  bool dot = false;
  for (char c : text) {
    if (c == '.' && !dot) dot = true;
    else if (!std::isdigit(static_cast<unsigned char>(c))) return std::nullopt;
  }
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

// Plan ids are 32 hex digits today; anything outside a conservative alphabet cannot be one.
bool plausible_id(std::string_view id) {
  return !id.empty() && id.size() <= 128 && std::all_of(id.begin(), id.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '-' || c == '_';
  });
}

HttpResponse not_found_plan(std::string_view id) {
  return problem_response(404, "plan-not-found", "Plan not found",
                          plausible_id(id) ? "no plan with id " + std::string(id) : "no plan with this id");
}

HttpResponse method_not_allowed(const std::string& method, const std::string& path, const std::string& allow) {
  HttpResponse r = problem_response(405, "method-not-allowed", "Method not allowed",
                                    echo(method) + " is not allowed on " + echo(path) + "; allowed: " + allow);
  r.headers.emplace_back("Allow", allow);
  return r;
}

// `accepted`: the media types the route takes, "application/json" or "application/json, text/csv".
HttpResponse unsupported_media_type(const std::string& content_type, const std::string& accepted) {
  const std::string wanted = accepted == "application/json" ? "application/json" : "application/json or text/csv";
  HttpResponse r = problem_response(
      415, "unsupported-media-type", "Unsupported media type",
      content_type.empty() ? "the request body needs Content-Type: " + wanted
                           : "the request body must be " + wanted + " (UTF-8), not " + echo(content_type));
  r.headers.emplace_back("Accept-Post", accepted);
  return r;
}

// The media types POST /v1/simulations answers with, the default first.
const std::vector<std::string_view> kSimulationMediaTypes = {"application/json", "image/svg+xml"};

// Proactive negotiation (RFC 9110 section 12.5.1): the index in `offered` (media types, the server's
// preference first) of the type the Accept header prefers, or nullopt when it allows none of them.
// Each offered type gets the q of the most specific range matching it (type/subtype over type/*
// over */*); the highest q > 0 wins, ties go to the earlier offer. No header (or one naming no
// range) allows everything. Parameters other than q are ignored; malformed ranges are skipped.
std::optional<std::size_t> negotiate(std::string_view accept, const std::vector<std::string_view>& offered) {
  struct Range {
    std::string type, subtype;
    double q = 1.0;
  };
  std::vector<Range> ranges;
  while (!accept.empty()) {
    const std::size_t comma = accept.find(',');
    std::string_view item = accept.substr(0, comma);
    accept = comma == std::string_view::npos ? std::string_view() : accept.substr(comma + 1);
    const std::size_t semicolon = item.find(';');
    const std::string range = lower(trim(item.substr(0, semicolon)));
    const std::size_t slash = range.find('/');
    if (range.empty() || slash == std::string::npos || slash == 0 || slash + 1 == range.size()) continue;
    Range r{range.substr(0, slash), range.substr(slash + 1)};
    if (r.type == "*" && r.subtype != "*") continue;
    bool valid = true;
    std::string_view params = semicolon == std::string_view::npos ? std::string_view() : item.substr(semicolon + 1);
    while (!params.empty()) {
      const std::size_t next = params.find(';');
      const std::string_view param = trim(params.substr(0, next));
      params = next == std::string_view::npos ? std::string_view() : params.substr(next + 1);
      const std::size_t eq = param.find('=');
      if (eq == std::string_view::npos || lower(trim(param.substr(0, eq))) != "q") continue;
      const std::string value(trim(param.substr(eq + 1)));
      char* end = nullptr;
      const double q = std::strtod(value.c_str(), &end);
      if (value.empty() || end != value.c_str() + value.size() || !(q >= 0.0 && q <= 1.0)) valid = false;
      else r.q = q;
    }
    if (valid) ranges.push_back(std::move(r));
  }
  if (ranges.empty()) return offered.empty() ? std::nullopt : std::optional<std::size_t>(0);
  std::optional<std::size_t> best;
  double best_q = 0.0;
  for (std::size_t i = 0; i < offered.size(); ++i) {
    const std::string_view type = offered[i];
    const std::size_t slash = type.find('/');
    const std::string_view main = type.substr(0, slash), sub = type.substr(slash + 1);
    int specificity = -1;
    double q = 0.0;
    for (const Range& r : ranges) {
      int s = -1;
      if (r.type == main && r.subtype == sub) s = 2;
      else if (r.type == main && r.subtype == "*") s = 1;
      else if (r.type == "*") s = 0;
      if (s > specificity) {
        specificity = s;
        q = r.q;
      }
    }
    if (specificity >= 0 && q > best_q) {
      best = i;
      best_q = q;
    }
  }
  return best;
}

HttpResponse not_acceptable(const std::string& accept, const std::vector<std::string_view>& offered) {
  std::string types;
  for (std::string_view t : offered) types += (types.empty() ? "" : ", ") + std::string(t);
  return problem_response(406, "not-acceptable", "Not acceptable",
                          "this resource is available as " + types + "; the Accept header (" + echo(accept) +
                              ") allows none of them");
}

HttpResponse internal_error(const char* what) {
  spdlog::error("internal error: {}", what);
  return problem_response(500, "internal-error", "Internal server error",
                          "an unexpected error occurred; the request id in X-Request-Id identifies it in the log");
}

// Runs an api operation, mapping its problems onto responses.
template <typename F>
HttpResponse guarded(F f) {
  try {
    return f();
  } catch (const api::ProblemError& problem) {
    if (problem.status() >= 500) spdlog::error("{}: {}", problem.type(), problem.what());
    return problem_response(problem.to_json());
  } catch (const QueueFull& full) {
    HttpResponse r = problem_response(503, "queue-full", "Plan queue full",
                                      "the plan queue is full; retry after " +
                                          std::to_string(full.retry_after.count()) + " s");
    r.headers.emplace_back("Retry-After", std::to_string(std::max<long long>(1, full.retry_after.count())));
    return r;
  } catch (const std::exception& e) {
    return internal_error(e.what());
  } catch (...) {
    return internal_error("unknown exception");
  }
}

// The routes: a template for metrics, the methods it allows, and whether it takes a JSON body.
struct Match {
  std::string route;
  std::string allow;       // "GET", "GET, POST", ...
  std::string id;          // the {id} segment, if any
  bool found = false;
  std::string worker = {};  // the {worker} segment, percent-decoded, if any
};

constexpr const char* kPlotRoute = "/v1/plans/{id}/workers/{worker}/plot.svg";
constexpr const char* kCalendarRoute = "/v1/plans/{id}/workers/{worker}/schedule.ics";

Match match(const std::string& path) {
  if (path == "/v1/simulations") return {"/v1/simulations", "POST", "", true};
  if (path == "/v1/plans") return {"/v1/plans", "GET, POST", "", true};
  if (path == "/healthz") return {"/healthz", "GET", "", true};
  if (path == "/readyz") return {"/readyz", "GET", "", true};
  if (path == "/metrics") return {"/metrics", "GET", "", true};
  if (path == "/openapi.yaml") return {"/openapi.yaml", "GET", "", true};
  // The web page and its assets (server/web_assets.h).
  if (const WebAsset* asset = find_web_asset(path)) return {std::string(asset->path), "GET", "", true};
  constexpr std::string_view prefix = "/v1/plans/";
  if (path.starts_with(prefix)) {
    const std::string rest = path.substr(prefix.size());
    const std::size_t slash = rest.find('/');
    const std::string id = rest.substr(0, slash);
    if (id.empty()) return {};
    if (slash == std::string::npos) return {"/v1/plans/{id}", "GET, DELETE", id, true};
    const std::string sub = rest.substr(slash);
    if (sub == "/result") return {"/v1/plans/{id}/result", "GET", id, true};
    if (sub == "/events") return {"/v1/plans/{id}/events", "GET", id, true};
    // /workers/{worker}/plot.svg and /workers/{worker}/schedule.ics: the worker segment is one
    // non-empty path segment, percent-decoded afterwards (so "%2F" in an id never splits it).
    constexpr std::string_view workers = "/workers/";
    if (sub.starts_with(workers)) {
      const std::string tail = sub.substr(workers.size());
      const std::size_t end = tail.find('/');
      if (end == 0 || end == std::string::npos) return {};
      const std::string leaf = tail.substr(end);
      const char* route = leaf == "/plot.svg" ? kPlotRoute : leaf == "/schedule.ics" ? kCalendarRoute : nullptr;
      if (!route) return {};
      return {route, "GET", id, true, percent_decode(tail.substr(0, end), false)};
    }
  }
  return {};
}

bool allows(const std::string& allow, const std::string& method) {
  std::string_view rest = allow;
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    if (trim(rest.substr(0, comma)) == method) return true;
    if (comma == std::string_view::npos) break;
    rest = rest.substr(comma + 1);
  }
  return false;
}

bool valid_idempotency_key(const std::string& key) {
  if (key.empty() || key.size() > 255) return false;
  for (char c : key)
    if (c < 0x20 || c > 0x7e) return false;
  return true;
}

HttpResponse header_problem(const std::string& header, const std::string& detail) {
  return named_problem("invalid-header", "Invalid header", header, detail);
}

// The token of `Authorization: Bearer <token>`, or "" when the header is absent or another scheme.
std::string bearer_token(std::string_view header) {
  while (!header.empty() && header.front() == ' ') header.remove_prefix(1);
  constexpr std::string_view kScheme = "bearer ";
  if (header.size() <= kScheme.size()) return {};
  for (std::size_t i = 0; i < kScheme.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(header[i])) != kScheme[i]) return {};
  header.remove_prefix(kScheme.size());
  while (!header.empty() && header.front() == ' ') header.remove_prefix(1);
  while (!header.empty() && header.back() == ' ') header.remove_suffix(1);
  return std::string(header);
}

HttpResponse unauthorized(bool token_sent) {
  HttpResponse r = problem_response(401, "unauthorized", "Unauthorized",
                                    token_sent ? "the API key is not valid"
                                               : "this server needs an API key: send Authorization: Bearer <key>");
  r.headers.emplace_back("WWW-Authenticate",
                         token_sent ? "Bearer realm=\"vigil\", error=\"invalid_token\"" : "Bearer realm=\"vigil\"");
  return r;
}

// The checks that need only the request line and headers: 404, 405, 415 (POST bodies are JSON;
// POST /v1/plans also takes a text/csv roster) and 406 (what POST /v1/simulations can answer).
std::optional<HttpResponse> check_head(const Match& m, const std::string& method, const std::string& path,
                                       const std::string& content_type, const std::string& accept) {
  if (!m.found)
    return problem_response(404, "not-found", "Not found", "no resource at " + echo(path));
  if (!allows(m.allow, method)) return method_not_allowed(method, path, m.allow);
  if (method == "POST") {
    const bool plans = m.route == "/v1/plans";
    if (!is_json_content_type(content_type) && !(plans && is_csv_content_type(content_type)))
      return unsupported_media_type(content_type, plans ? "application/json, text/csv" : "application/json");
  }
  if (m.route == "/v1/simulations" && !negotiate(accept, kSimulationMediaTypes))
    return not_acceptable(accept, kSimulationMediaTypes);
  return std::nullopt;
}

json created_document(const PlanRecord& record) {
  const json doc = status_document(record);
  return {{"id", doc.at("id")}, {"status", doc.at("status")}, {"created_at", doc.at("created_at")}};
}

// 202 for a submitted (or replayed) plan.
HttpResponse created_response(const PlanRecord& record, bool replayed) {
  HttpResponse r = json_response(202, created_document(record));
  r.headers.emplace_back("Location", "/v1/plans/" + record.id);
  if (replayed) r.headers.emplace_back("Idempotent-Replayed", "true");
  return r;
}

// 409 for a plan that has no result (yet): with Retry-After while it is queued or running.
HttpResponse not_succeeded(const std::string& id, const PlanRecord& record, std::chrono::seconds retry,
                           const std::string& what = "a result") {
  const std::string state = to_string(record.status);
  HttpResponse r = problem_response(
      409, "plan-not-succeeded", "Plan has no result",
      is_finished(record.status)
          ? "plan " + id + " is " + state + "; only a succeeded plan has " + what
          : "plan " + id + " is " + state + "; GET /v1/plans/" + id + " until it has succeeded");
  if (!is_finished(record.status)) r.headers.emplace_back("Retry-After", std::to_string(retry.count()));
  return r;
}

HttpResponse not_found_worker(const std::string& id, const std::string& worker) {
  return problem_response(404, "worker-not-found", "Worker not found",
                          "plan " + id + " has no worker \"" + echo(worker) + "\"");
}

bool plan_has_worker(const json& plan, const std::string& worker) {
  const auto workers = plan.find("workers");
  if (workers == plan.end() || !workers->is_array()) return false;
  return std::any_of(workers->begin(), workers->end(), [&](const json& w) {
    const auto id = w.find("id");
    return id != w.end() && id->is_string() && id->get_ref<const std::string&>() == worker;
  });
}

// The query parameters of a text/csv roster (api::CsvRosterOptions).
constexpr std::array<std::string_view, 4> kCsvParameters = {"objective", "timezone", "horizon_start", "horizon_end"};

}  // namespace

HttpResponse problem_response(int status, std::string_view kind, std::string_view title, const std::string& detail) {
  return problem_response(
      api::ProblemError(std::string(kProblemBase) + std::string(kind), std::string(title), status, {{"", detail}})
          .to_json());
}

HttpResponse problem_response(const json& problem) {
  HttpResponse r = json_response(problem.value("status", 500), problem);
  r.content_type = "application/problem+json";
  return r;
}

std::string sse_event(const PlanRecord& record) {
  std::string out = is_finished(record.status) ? "event: status\n" : "event: progress\n";
  out += "id: " + std::to_string(record.version) + "\n";
  out += "data: " + status_document(record).dump(-1, ' ', false, json::error_handler_t::replace) + "\n\n";
  return out;
}

std::string request_id_for(std::string_view incoming) {
  std::string id;
  for (char c : incoming) {
    if (id.size() >= 128) break;
    const unsigned char u = static_cast<unsigned char>(c);
    if (std::isalnum(u) || c == '.' || c == '_' || c == ':' || c == '@' || c == '/' || c == '+' || c == '=' ||
        c == '-')
      id += c;
  }
  if (!id.empty()) return id;
  thread_local std::mt19937_64 rng{std::random_device{}()};
  char buf[33];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(rng()),
                static_cast<unsigned long long>(rng()));
  return buf;
}

Router::Router(PlanService& plans, HttpMetrics& metrics, RouterOptions options)
    : plans_(plans), metrics_(metrics), options_(options) {}

std::optional<HttpResponse> Router::precheck(const std::string& method, const std::string& target,
                                             const std::string& content_type, const std::string& accept) const {
  const Target t = split_target(target);
  return check_head(match(t.path), method, t.path, content_type, accept);
}

HttpResponse Router::plan_status_response(const std::optional<PlanRecord>& record) const {
  if (!record) return problem_response(404, "plan-not-found", "Plan not found", "no such plan");
  HttpResponse r = json_response(200, status_document(*record));
  if (!is_finished(record->status)) r.headers.emplace_back("Retry-After", std::to_string(options_.retry_after.count()));
  return r;
}

bool Router::visible(const std::string& id, const std::optional<std::string>& owner) const {
  if (!plausible_id(id)) return false;
  if (!owner) return true;
  const std::optional<std::string> o = plans_.owner(id);
  return o && *o == *owner;
}

Routed Router::route(HttpRequest request) const {
  Routed out;
  try {
    const Target t = split_target(request.target);
    const Match m = match(t.path);
    out.route = m.found ? m.route : "unmatched";
    if (auto error = check_head(m, request.method, t.path, request.content_type, request.accept)) {
      out.action = std::move(*error);
      return out;
    }
    const std::string& method = request.method;

    // With API keys, every /v1 request names its owner.
    std::optional<std::string> owner;
    if (options_.api_keys && !options_.api_keys->empty() && m.route.starts_with("/v1/")) {
      const std::string token = bearer_token(request.authorization);
      auto it = token.empty() ? options_.api_keys->end() : options_.api_keys->find(token);
      if (it == options_.api_keys->end()) {
        out.action = unauthorized(!request.authorization.empty());
        return out;
      }
      owner = it->second;
    }

    if (m.route == "/v1/simulations") {
      // check_head refused an Accept that allows neither: JSON (the default) or the SVG figure.
      const bool svg = negotiate(request.accept, kSimulationMediaTypes) == std::optional<std::size_t>(1);
      out.action = DeferredWork{[body = std::move(request.body), svg] {
        HttpResponse r = guarded([&] {
          const json simulation = api::parse_json_text(body);
          const json result = api::run_simulation(simulation);
          if (!svg) return json_response(200, result);
          HttpResponse figure;
          figure.content_type = "image/svg+xml";
          figure.body = api::render_simulation_svg(result, simulation);
          return figure;
        });
        r.headers.emplace_back("Vary", "Accept");
        return r;
      }};
      return out;
    }

    if (m.route == "/v1/plans" && method == "POST") {
      if (request.idempotency_key && !valid_idempotency_key(*request.idempotency_key)) {
        out.action = header_problem("Idempotency-Key", "must be 1 to 255 visible ASCII characters");
        return out;
      }
      PlanService* plans = &plans_;
      if (is_csv_content_type(request.content_type)) {
        // A roster as text/csv: its settings come from the query; then the JSON request it makes
        // takes the same path as a JSON body (validation, Idempotency-Key, owner).
        api::CsvRosterOptions options;
        for (const auto& [name, value] : t.query_plus) {
          if (std::find(kCsvParameters.begin(), kCsvParameters.end(), name) == kCsvParameters.end()) {
            out.action = parameter_problem(
                name, "is not a parameter of a text/csv roster (objective, timezone, horizon_start, horizon_end)");
            return out;
          }
          std::string v = value;
          // A form-encoded space between date and time ("2026-03-02+08:00") reads as that space;
          // any other '+' is an offset's sign.
          if (name.starts_with("horizon_") && v.size() > 10 && v[10] == '+') v[10] = ' ';
          if (name == "objective") options.objective = v;
          else if (name == "timezone") options.timezone = v;
          else if (name == "horizon_start") options.horizon_start = v;
          else options.horizon_end = v;
        }
        out.action = DeferredWork{[plans, body = std::move(request.body), key = std::move(request.idempotency_key),
                                   owner = owner.value_or(""), options = std::move(options)] {
          return guarded([&] {
            api::CsvRoster roster;
            try {
              roster = api::parse_csv_roster(body, options);
            } catch (const api::InvalidQueryParameter& e) {
              return parameter_problem(e.parameter(), e.what());
            }
            bool replayed = false;
            PlanRecord record;
            try {
              record = plans->submit(roster.request, key, &replayed, owner);
            } catch (const api::InvalidRequest& e) {
              throw roster.translate(e);  // pointers into the CSV, not into the JSON it became
            }
            return created_response(record, replayed);
          });
        }};
        return out;
      }
      out.action = DeferredWork{[plans, body = std::move(request.body), key = std::move(request.idempotency_key),
                                 owner = owner.value_or("")] {
        return guarded([&] {
          bool replayed = false;
          const PlanRecord record = plans->submit(api::parse_json_text(body), key, &replayed, owner);
          return created_response(record, replayed);
        });
      }};
      return out;
    }

    if (m.route == "/v1/plans") {  // GET: the list
      std::optional<PlanStatus> status;
      if (auto it = t.query.find("status"); it != t.query.end()) {
        status = parse_plan_status(it->second);
        if (!status) {
          out.action = parameter_problem(
              "status", "must be one of queued, running, succeeded, failed, cancelled, not \"" + echo(it->second) + "\"");
          return out;
        }
      }
      std::size_t limit = kDefaultListLimit;
      if (auto it = t.query.find("limit"); it != t.query.end()) {
        const auto n = parse_integer(it->second);
        if (!n || *n < 1 || *n > static_cast<long>(kMaxListLimit)) {
          out.action = parameter_problem("limit", "must be a whole number from 1 to " + std::to_string(kMaxListLimit) +
                                                      ", not \"" + echo(it->second) + "\"");
          return out;
        }
        limit = static_cast<std::size_t>(*n);
      }
      std::string cursor;
      if (auto it = t.query.find("cursor"); it != t.query.end()) cursor = it->second;
      PlanPage page;
      try {
        page = plans_.list(status, limit, cursor, owner);
      } catch (const std::invalid_argument&) {
        out.action = parameter_problem("cursor", "is not a cursor this service returned (use next_cursor as given)");
        return out;
      }
      json items = json::array();
      for (const PlanRecord& r : page.items) items.push_back(status_document(r));
      out.action = json_response(200, {{"items", items},
                                       {"next_cursor", page.next_cursor ? json(*page.next_cursor) : json(nullptr)}});
      return out;
    }

    if (m.route == "/v1/plans/{id}" && method == "DELETE") {
      if (!visible(m.id, owner)) {
        out.action = not_found_plan(m.id);
        return out;
      }
      // Cancelling a running plan waits for its optimizer to stop: not on an I/O thread.
      PlanService* plans = &plans_;
      out.action = DeferredWork{[plans, id = m.id] {
        return guarded([&] {
          PlanRecord record;
          switch (plans->cancel(id, &record)) {
            case CancelResult::kCancelled: return json_response(200, status_document(record));
            case CancelResult::kNotFound: return not_found_plan(id);
            case CancelResult::kAlreadyFinished: break;
          }
          const auto now = plans->get(id);
          const std::string state = now ? to_string(now->status) : "finished";
          return problem_response(409, "plan-finished", "Plan already finished",
                                  "plan " + id + " has already finished (status " + state +
                                      "); only queued or running plans can be cancelled");
        });
      }};
      return out;
    }

    if (m.route == "/v1/plans/{id}") {  // GET
      std::chrono::milliseconds wait{0};
      if (auto it = t.query.find("wait"); it != t.query.end()) {
        const auto s = parse_seconds(it->second);
        if (!s || *s > static_cast<double>(options_.max_wait.count())) {
          out.action = parameter_problem("wait", "must be a number of seconds from 0 to " +
                                                     std::to_string(options_.max_wait.count()) + ", not \"" +
                                                     echo(it->second) + "\"");
          return out;
        }
        wait = std::chrono::milliseconds(static_cast<long long>(std::llround(*s * 1000.0)));
      }
      const auto record = visible(m.id, owner) ? plans_.get(m.id) : std::nullopt;
      if (!record) {
        out.action = not_found_plan(m.id);
      } else if (wait.count() > 0 && !is_finished(record->status)) {
        out.action = LongPoll{m.id, record->version, wait};
      } else {
        out.action = plan_status_response(record);
      }
      return out;
    }

    if (m.route == "/v1/plans/{id}/result") {
      if (!visible(m.id, owner)) {
        out.action = not_found_plan(m.id);
        return out;
      }
      // A roster's plan can be many megabytes of JSON: rendered off the I/O threads.
      PlanService* plans = &plans_;
      out.action = DeferredWork{[plans, id = m.id, retry = options_.retry_after] {
        return guarded([&] {
          if (auto result = plans->result(id)) return json_response(200, *result);
          const auto record = plans->get(id);
          if (!record) return not_found_plan(id);
          return not_succeeded(id, *record, retry);
        });
      }};
      return out;
    }

    if (m.route == kPlotRoute || m.route == kCalendarRoute) {
      if (!visible(m.id, owner)) {
        out.action = not_found_plan(m.id);
        return out;
      }
      // Rendered from the stored result, off the I/O threads like the result itself.
      const bool calendar = m.route == kCalendarRoute;
      PlanService* plans = &plans_;
      out.action = DeferredWork{[plans, id = m.id, worker = m.worker, retry = options_.retry_after, calendar] {
        return guarded([&] {
          const std::optional<json> result = plans->result(id);
          if (!result) {
            const auto record = plans->get(id);
            if (!record) return not_found_plan(id);
            // An unfinished plan already knows its workers: a wrong one is 404, not "retry later".
            if (!record->workers.empty() &&
                std::none_of(record->workers.begin(), record->workers.end(),
                             [&](const WorkerProgress& w) { return w.id == worker; }))
              return not_found_worker(id, worker);
            return not_succeeded(id, *record, retry, calendar ? "a calendar" : "a plot");
          }
          if (!plan_has_worker(*result, worker)) return not_found_worker(id, worker);
          HttpResponse r;
          if (calendar) {
            // DTSTAMP is the plan's finish time, so that every download is the same file.
            const auto record = plans->get(id);
            r.content_type = "text/calendar; charset=utf-8";
            r.body = api::render_plan_ics(*result, worker, record ? record->finished_at : std::nullopt);
            r.headers.emplace_back("Content-Disposition",
                                   "attachment; filename=\"" + api::plot_file_stems({worker}).front() + ".ics\"");
          } else {
            r.content_type = "image/svg+xml";
            r.body = api::render_plan_svg(*result, worker);
          }
          return r;
        });
      }};
      return out;
    }

    if (m.route == "/v1/plans/{id}/events") {
      if (visible(m.id, owner) && plans_.get(m.id)) out.action = EventStream{m.id};
      else out.action = not_found_plan(m.id);
      return out;
    }

    // The web page (web/, server/web_assets.h): open without an API key, since the page itself asks
    // for one; scripts and styles only from this origin, so no inline code can run.
    if (const WebAsset* asset = find_web_asset(m.route)) {
      HttpResponse r;
      r.content_type = std::string(asset->content_type);
      r.body = std::string(asset->body);
      r.headers.emplace_back("Cache-Control", std::string(kWebCacheControl));
      r.headers.emplace_back("Content-Security-Policy", std::string(kWebContentSecurityPolicy));
      r.headers.emplace_back("X-Content-Type-Options", "nosniff");
      r.headers.emplace_back("Referrer-Policy", "no-referrer");
      out.action = std::move(r);
      return out;
    }
    if (m.route == "/healthz") {
      out.action = json_response(200, {{"status", "ok"}});
      return out;
    }
    if (m.route == "/readyz") {
      if (plans_.ready() && !draining_)
        out.action = json_response(200, {{"status", "ready"}});
      else
        out.action = problem_response(503, "not-ready", "Not ready",
                                      draining_ ? "the service is shutting down" : "the plan service is not running");
      return out;
    }
    if (m.route == "/metrics") {
      HttpResponse r;
      r.content_type = "text/plain; version=0.0.4; charset=utf-8";
      r.body = metrics_.render(plans_.metrics());
      out.action = std::move(r);
      return out;
    }
    if (m.route == "/openapi.yaml") {
      HttpResponse r;
      r.content_type = "application/yaml";
      r.body = std::string(openapi_yaml());
      out.action = std::move(r);
      return out;
    }
    out.action = internal_error(("unhandled route " + m.route).c_str());
  } catch (const std::exception& e) {
    out.action = internal_error(e.what());
  } catch (...) {
    out.action = internal_error("unknown exception");
  }
  if (out.route.empty()) out.route = "unmatched";
  return out;
}

}  // namespace vigil::server
