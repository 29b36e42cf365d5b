// The HTTP API's routing without sockets (server/http_routes.h): status codes, problem documents,
// Allow headers, query parameters, request ids, event and metrics formats. The real server is
// tested end to end by http_integration_test.py.
#include <string>
#include <thread>
#include <utility>
#include <vector>
#include <variant>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "server/http_metrics.h"
#include "server/http_routes.h"
#include "server/plan_service.h"

using nlohmann::json;
using vigil::server::DeferredWork;
using vigil::server::EventStream;
using vigil::server::HttpMetrics;
using vigil::server::HttpRequest;
using vigil::server::HttpResponse;
using vigil::server::LongPoll;
using vigil::server::PlanService;
using vigil::server::PlanServiceOptions;
using vigil::server::Router;
using vigil::server::Routed;

namespace {

struct Fixture {
  PlanService plans{[] {
    PlanServiceOptions o;
    o.threads = 1;
    o.queue_limit = 4;
    return o;
  }()};
  HttpMetrics metrics;
  Router router{plans, metrics};

  Routed route(const std::string& method, const std::string& target, const std::string& body = "",
               const std::string& content_type = "application/json") {
    HttpRequest r;
    r.method = method;
    r.target = target;
    r.content_type = body.empty() && method != "POST" ? "" : content_type;
    r.has_body = !body.empty();
    r.body = body;
    return router.route(r);
  }

  // The response, running deferred work inline.
  HttpResponse respond(const std::string& method, const std::string& target, const std::string& body = "",
                       const std::string& content_type = "application/json") {
    Routed routed = route(method, target, body, content_type);
    if (auto* d = std::get_if<DeferredWork>(&routed.action)) return d->work();
    REQUIRE(std::holds_alternative<HttpResponse>(routed.action));
    return std::get<HttpResponse>(routed.action);
  }
};

std::string header(const HttpResponse& r, const std::string& name) {
  for (const auto& [n, v] : r.headers)
    if (n == name) return v;
  return "";
}

json problem_of(const HttpResponse& r) {
  CHECK(r.content_type == "application/problem+json");
  const json doc = json::parse(r.body);
  CHECK(doc.at("status") == r.status);
  CHECK(doc.contains("type"));
  CHECK(doc.contains("title"));
  CHECK(doc.contains("detail"));
  CHECK(doc.at("errors").is_array());
  return doc;
}

const char* kSmallPlan = R"({"horizon": {"start": "2026-03-02T08:00:00+01:00", "end": "2026-03-04T08:00:00+01:00"},
  "workers": [{"id": "w1", "shifts": [{"start": "2026-03-02T23:00:00+01:00", "end": "2026-03-03T07:00:00+01:00"}]}]})";

}  // namespace

TEST_CASE("unknown paths are 404 and wrong methods 405 with Allow", "[server][http]") {
  Fixture f;
  for (const char* path : {"/", "/v1", "/v1/plans/", "/v1/plans/x/y", "/openapi.json"}) {
    const HttpResponse r = f.respond("GET", path);
    CHECK(r.status == 404);
    problem_of(r);
    CHECK(f.route("GET", path).route == "unmatched");
  }
  const HttpResponse r = f.respond("PUT", "/v1/plans", "{}");
  CHECK(r.status == 405);
  CHECK(header(r, "Allow") == "GET, POST");
  CHECK(header(f.respond("POST", "/v1/plans/abc", "{}"), "Allow") == "GET, DELETE");
  CHECK(header(f.respond("GET", "/v1/simulations"), "Allow") == "POST");
  CHECK(f.route("PUT", "/v1/plans/abc/result").route == "/v1/plans/{id}/result");
}

TEST_CASE("POST bodies must be application/json in UTF-8", "[server][http]") {
  Fixture f;
  CHECK(f.respond("POST", "/v1/simulations", "{}", "").status == 415);
  CHECK(f.respond("POST", "/v1/simulations", "{}", "text/plain").status == 415);
  CHECK(f.respond("POST", "/v1/simulations", "{}", "application/json; charset=iso-8859-1").status == 415);
  CHECK(f.respond("POST", "/v1/simulations", "{}", "application/jsonx").status == 415);
  // Accepted media types reach validation (422: the empty object lacks start and end).
  CHECK(f.respond("POST", "/v1/simulations", "{}", "application/json").status == 422);
  CHECK(f.respond("POST", "/v1/simulations", "{}", "Application/JSON;charset=\"utf-8\"").status == 422);
  CHECK(f.respond("POST", "/v1/simulations", "{}", "application/json; foo=bar").status == 422);
  CHECK(f.router.precheck("POST", "/v1/simulations", "text/csv")->status == 415);
  CHECK(f.router.precheck("POST", "/v1/nothing", "application/json")->status == 404);
  CHECK(!f.router.precheck("POST", "/v1/plans", "application/json"));
}

TEST_CASE("bodies: malformed JSON is 400, invalid requests 422 with pointers", "[server][http]") {
  Fixture f;
  json p = problem_of(f.respond("POST", "/v1/plans", "{\"horizon\":"));
  CHECK(p["status"] == 400);
  p = problem_of(f.respond("POST", "/v1/plans", R"({"workers": []})"));
  CHECK(p["status"] == 422);
  CHECK(p["errors"][0]["pointer"] == "/horizon");
  const HttpResponse sim = f.respond("POST", "/v1/simulations",
                                     R"({"start": "2026-03-02T12:00:00+01:00", "end": "2026-03-03T12:00:00+01:00"})");
  CHECK(sim.status == 200);
  CHECK(sim.content_type == "application/json");
}

TEST_CASE("a plan's life through the routes", "[server][http]") {
  Fixture f;
  const HttpResponse created = f.respond("POST", "/v1/plans", kSmallPlan);
  REQUIRE(created.status == 202);
  const json doc = json::parse(created.body);
  const std::string id = doc.at("id");
  CHECK(doc.size() == 3);
  CHECK(header(created, "Location") == "/v1/plans/" + id);

  Routed poll = f.route("GET", "/v1/plans/" + id + "?wait=2.5");
  if (auto* lp = std::get_if<LongPoll>(&poll.action)) {
    CHECK(lp->id == id);
    CHECK(lp->wait == std::chrono::milliseconds(2500));
  }
  CHECK(std::holds_alternative<EventStream>(f.route("GET", "/v1/plans/" + id + "/events").action));

  // Wait for the plan through the service, then the routes answer as finished.
  for (int i = 0; i < 300 && !vigil::server::is_finished(f.plans.get(id)->status); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const HttpResponse status = f.respond("GET", "/v1/plans/" + id);
  CHECK(status.status == 200);
  CHECK(json::parse(status.body)["status"] == "succeeded");
  CHECK(header(status, "Retry-After").empty());
  CHECK(std::holds_alternative<HttpResponse>(f.route("GET", "/v1/plans/" + id + "?wait=5").action));
  CHECK(f.respond("GET", "/v1/plans/" + id + "/result").status == 200);
  CHECK(f.respond("DELETE", "/v1/plans/" + id).status == 409);

  const json list = json::parse(f.respond("GET", "/v1/plans?status=succeeded&limit=1").body);
  CHECK(list["items"].size() == 1);
  CHECK(list["next_cursor"].is_null());

  CHECK(f.respond("GET", "/v1/plans/0123456789abcdef0123456789abcdef").status == 404);
  CHECK(f.respond("DELETE", "/v1/plans/0123456789abcdef0123456789abcdef").status == 404);
  CHECK(f.respond("GET", "/v1/plans/0123456789abcdef0123456789abcdef/result").status == 404);
  CHECK(f.respond("GET", "/v1/plans/..%2F..%2Fetc/events").status == 404);
}

TEST_CASE("bad query parameters are 400 problems naming the parameter", "[server][http]") {
  Fixture f;
  for (const auto& [query, parameter] : std::vector<std::pair<std::string, std::string>>{
           {"/v1/plans?status=finished", "status"},
           {"/v1/plans?limit=0", "limit"},
           {"/v1/plans?limit=1001", "limit"},
           {"/v1/plans?limit=1.5", "limit"},
           {"/v1/plans?cursor=%00%01", "cursor"},
           {"/v1/plans/0123456789abcdef0123456789abcdef?wait=30.5", "wait"},
           {"/v1/plans/0123456789abcdef0123456789abcdef?wait=-1", "wait"},
           {"/v1/plans/0123456789abcdef0123456789abcdef?wait=nan", "wait"}}) {
    const HttpResponse r = f.respond("GET", query);
    CHECK(r.status == 400);
    CHECK(problem_of(r)["errors"][0]["parameter"] == parameter);
  }
  CHECK(f.respond("GET", "/v1/plans?limit=1000&status=queued").status == 200);
}

TEST_CASE("request ids are sanitised, bounded or generated", "[server][http]") {
  using vigil::server::request_id_for;
  CHECK(request_id_for("abc-123") == "abc-123");
  CHECK(request_id_for("a b\r\nc\"<>") == "abc");
  CHECK(request_id_for(std::string(500, 'x')).size() == 128);
  const std::string fresh = request_id_for("\x01\x02");
  CHECK(fresh.size() == 32);
  CHECK(fresh.find_first_not_of("0123456789abcdef") == std::string::npos);
  CHECK(request_id_for("") != request_id_for(""));
}

TEST_CASE("operations endpoints, events and metrics formats", "[server][http]") {
  Fixture f;
  CHECK(json::parse(f.respond("GET", "/healthz").body) == json{{"status", "ok"}});
  CHECK(f.respond("GET", "/readyz").status == 200);
  const HttpResponse spec = f.respond("GET", "/openapi.yaml");
  CHECK(spec.content_type == "application/yaml");
  CHECK(spec.body.rfind("openapi: 3.1.0", 0) == 0);
  f.router.set_draining();
  CHECK(f.respond("GET", "/readyz").status == 503);

  f.metrics.observe("/healthz", "GET", 200, 0.002);
  f.metrics.observe("/healthz", "GET", 200, 100.0);
  const std::string text = f.metrics.render(f.plans.metrics());
  CHECK_THAT(text, Catch::Contains("vigil_http_requests_total{route=\"/healthz\",method=\"GET\",code=\"200\"} 2"));
  CHECK_THAT(text, Catch::Contains("vigil_http_request_duration_seconds_bucket{route=\"/healthz\",le=\"0.0025\"} 1"));
  CHECK_THAT(text, Catch::Contains("vigil_http_request_duration_seconds_bucket{route=\"/healthz\",le=\"30\"} 1"));
  CHECK_THAT(text, Catch::Contains("vigil_http_request_duration_seconds_bucket{route=\"/healthz\",le=\"+Inf\"} 2"));
  CHECK_THAT(text, Catch::Contains("vigil_http_request_duration_seconds_count{route=\"/healthz\"} 2"));
  CHECK_THAT(text, Catch::Contains("vigil_plan_queue_depth 0"));
  CHECK_THAT(text, Catch::Contains("vigil_plans_finished_total{outcome=\"cancelled\"} 0"));

  vigil::server::PlanRecord record;
  record.id = std::string(32, 'a');
  record.version = 7;
  record.status = vigil::server::PlanStatus::kRunning;
  std::string event = vigil::server::sse_event(record);
  CHECK(event.rfind("event: progress\nid: 7\ndata: {", 0) == 0);
  CHECK(event.substr(event.size() - 3) == "}\n\n");
  record.status = vigil::server::PlanStatus::kSucceeded;
  CHECK(vigil::server::sse_event(record).rfind("event: status\n", 0) == 0);
}
