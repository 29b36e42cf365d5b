// The HTTP API's routing and documents, without Beast: a request (method, target, content type,
// body) goes in; what the connection should do comes out: send a response now, run CPU work on the
// request pool and send its response, long-poll a plan, or stream a plan's events. The connection
// code (server/http_session.cpp) carries out the asynchronous actions; everything here is plain
// data and synchronous calls into the PlanService, so it is unit-testable without sockets.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/plan_service.h"

namespace vigil::server {

class HttpMetrics;

struct HttpRequest {
  std::string method;        // "GET", "POST", ... as sent
  std::string target;        // origin-form: "/v1/plans?status=queued"
  std::string content_type;  // the Content-Type header, "" when absent
  std::string accept;        // the Accept header, "" when absent
  std::optional<std::string> idempotency_key;  // the Idempotency-Key header, when sent
  std::string authorization;                   // the Authorization header, "" when absent
  bool has_body = false;     // Content-Length > 0 or chunked
  std::string body;
};

struct HttpResponse {
  int status = 200;
  std::string content_type;                                  // "" when there is no body
  std::vector<std::pair<std::string, std::string>> headers;  // besides Content-Type/Length
  std::string body;
  bool close = false;  // close the connection after this response
};

// Run `work` off the I/O threads (on the request pool) and send what it returns.
struct DeferredWork {
  std::function<HttpResponse()> work;
};
// GET /v1/plans/{id}?wait=S on an unfinished plan: answer with the status document as soon as the
// plan's version exceeds `version`, or after `wait`.
struct LongPoll {
  std::string id;
  std::uint64_t version = 0;
  std::chrono::milliseconds wait{0};
};
// GET /v1/plans/{id}/events on a known plan.
struct EventStream {
  std::string id;
};

using RouteAction = std::variant<HttpResponse, DeferredWork, LongPoll, EventStream>;

struct Routed {
  std::string route;  // the route template for logs and metrics: "/v1/plans/{id}", or "unmatched"
  RouteAction action;
};

struct RouterOptions {
  std::chrono::seconds max_wait{30};  // the largest ?wait= a long-poll may ask for
  std::chrono::seconds retry_after{1};  // Retry-After on unfinished plans
  // API key -> owner; when non-empty, /v1 requests need `Authorization: Bearer <key>` and see only
  // their owner's plans (others' are 404).
  std::shared_ptr<const std::unordered_map<std::string, std::string>> api_keys;
};

class Router {
 public:
  Router(PlanService& plans, HttpMetrics& metrics, RouterOptions options = {});

  // Never throws: every failure becomes a problem response (500 for a bug).
  Routed route(HttpRequest request) const;

  // For `Expect: 100-continue`: the error response that `route` would give a request with a body
  // to this method and target with this content type (and Accept header), decided before the body
  // is read; nullopt when the body is wanted.
  std::optional<HttpResponse> precheck(const std::string& method, const std::string& target,
                                       const std::string& content_type, const std::string& accept = "") const;

  // The answer to GET /v1/plans/{id} for a record (or 404 for nullopt), used by long-polls.
  HttpResponse plan_status_response(const std::optional<PlanRecord>& record) const;

  // Marks the service as shutting down: /readyz answers 503 from then on.
  void set_draining() { draining_ = true; }

  PlanService& plans() const { return plans_; }

 private:
  // Whether `owner` (nullopt: authentication is off) may see plan `id`.
  bool visible(const std::string& id, const std::optional<std::string>& owner) const;

  PlanService& plans_;
  HttpMetrics& metrics_;
  RouterOptions options_;
  std::atomic<bool> draining_{false};
};

// An RFC 9457 problem response: {type, title, status, detail, errors: [{pointer: "", detail}]}.
// `kind` is the last segment of the type URI (https://vigil.dev/problems/<kind>).
HttpResponse problem_response(int status, std::string_view kind, std::string_view title, const std::string& detail);
HttpResponse problem_response(const nlohmann::json& problem);

// One Server-Sent Event carrying a status document: "event: progress" (or "status" once the plan
// is finished), "id: <version>", "data: <JSON>".
std::string sse_event(const PlanRecord& record);

// The request id to use: the incoming X-Request-Id with every character outside
// [A-Za-z0-9._:@/+=-] removed and cut to 128 characters, or a fresh random one (32 hex digits)
// when that leaves nothing.
std::string request_id_for(std::string_view incoming);

// The embedded openapi.yaml (generated at build time from the repository's openapi.yaml).
std::string_view openapi_yaml();

}  // namespace vigil::server
