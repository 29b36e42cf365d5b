// The HTTP API's routing without sockets (server/routes/router.h): status codes, problem documents,
// Allow headers, query parameters, request ids, event and metrics formats. The real server is
// tested end to end by http_integration_test.py.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>
#include <variant>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "api/iso_time.h"
#include "server/observability/http_metrics.h"
#include "server/routes/route_table.h"
#include "server/routes/router.h"
#include "tests/support/routed_response.h"
#include "server/plans/plan_service.h"
#include "tests/support/switchable_store.h"

using nlohmann::json;
using vigil::server::DeferredWork;
using vigil::server::EventStream;
using vigil::server::HttpMetrics;
using vigil::server::HttpRequest;
using vigil::server::HttpResponse;
using vigil::server::LongPoll;
using vigil::server::PlanService;
using vigil::server::PlanServiceOptions;
using vigil::server::Routed;
using vigil::server::Router;

namespace {

PlanServiceOptions fixture_options() {
  PlanServiceOptions o;
  o.threads = 1;
  o.queue_limit = 4;
  return o;
}

struct Fixture {
  Fixture() : Fixture(fixture_options()) {}
  explicit Fixture(const PlanServiceOptions& options) : plans(options) {}

  PlanService plans;
  HttpMetrics metrics;
  Router router{plans, metrics};

  Routed route(const std::string& method, const std::string& target, const std::string& body = "",
               const std::string& content_type = "application/json") {
    HttpRequest r;
    r.method = method;
    r.target = target;
    r.content_type = body.empty() && method != "POST" ? "" : content_type;
    r.body = body;
    return router.route(r);
  }

  // The response as the connection sends it.
  static HttpResponse respond(Routed routed) { return vigil::test::as_sent(std::move(routed)); }
  HttpResponse respond(const std::string& method, const std::string& target, const std::string& body = "",
                       const std::string& content_type = "application/json") {
    return respond(route(method, target, body, content_type));
  }
  HttpResponse respond(const HttpRequest& request) { return respond(router.route(request)); }
  // POST with a body of this type and an Accept header (and an Idempotency-Key, when given).
  HttpResponse post(const std::string& target, const std::string& body, const std::string& content_type,
                    const std::string& accept = "", std::optional<std::string> key = std::nullopt) {
    HttpRequest r;
    r.method = "POST";
    r.target = target;
    r.content_type = content_type;
    r.accept = accept;
    r.idempotency_key = std::move(key);
    r.body = body;
    return respond(r);
  }
  void wait_until_finished(const std::string& id) { vigil::test::wait_until_finished(plans, id); }
};

using vigil::test::header;

// `head` is the answer to HEAD for GET's answer `get`: the same status and headers, GET's
// Content-Length, no body.
void check_head_of(const HttpResponse& head, const HttpResponse& get) {
  CHECK(get.body.size() > 0);
  CHECK_FALSE(get.omitted_body);
  CHECK(head.status == get.status);
  CHECK(head.content_type == get.content_type);
  CHECK(head.headers == get.headers);
  CHECK(head.body.empty());
  REQUIRE(head.omitted_body);
  CHECK(head.omitted_body->length == get.body.size());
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

const char* kSimulation = R"({"start": "2026-03-02T12:00:00+01:00", "end": "2026-03-03T12:00:00+01:00",
  "shifts": [{"start": "2026-03-02T23:00:00+01:00", "end": "2026-03-03T07:00:00+01:00"}]})";

// kSmallPlan as a text/csv roster (the horizon given in the query).
const char* kSmallCsv = "worker,start,end\r\nw1,2026-03-02T23:00:00+01:00,2026-03-03T07:00:00+01:00\r\n";
const char* kSmallCsvQuery = "?horizon_start=2026-03-02T08:00:00%2B01:00&horizon_end=2026-03-04T08:00:00+01:00";

// One worker, 27 night shifts over 28 days: a second or more of optimization, long enough to be
// caught unfinished.
std::string long_plan() {
  json shifts = json::array();
  for (int d = 0; d < 27; ++d) {
    char start[32], end[32];
    std::snprintf(start, sizeof start, "2026-03-%02dT23:00:00+01:00", 2 + d);
    std::snprintf(end, sizeof end, "2026-03-%02dT07:00:00+01:00", 3 + d);
    shifts.push_back({{"start", start}, {"end", end}});
  }
  return json{{"horizon", {{"start", "2026-03-02T08:00:00+01:00"}, {"end", "2026-03-30T08:00:00+01:00"}}},
              {"workers", json::array({{{"id", "long"}, {"shifts", shifts}}})}}
      .dump();
}

}  // namespace

TEST_CASE("unknown paths are 404 and wrong methods 405 with Allow", "[server][http]") {
  Fixture f;
  for (const char* path : {"/index.html", "/v1", "/v1/plans/", "/v1/plans/x/y", "/openapi.json"}) {
    const HttpResponse r = f.respond("GET", path);
    CHECK(r.status == 404);
    problem_of(r);
    CHECK(f.route("GET", path).route == "unmatched");
  }
  const HttpResponse r = f.respond("PUT", "/v1/plans", "{}");
  CHECK(r.status == 405);
  CHECK(header(r, "Allow") == "GET, HEAD, POST");
  CHECK(header(f.respond("POST", "/v1/plans/abc", "{}"), "Allow") == "GET, HEAD, DELETE");
  CHECK(header(f.respond("GET", "/v1/simulations"), "Allow") == "POST");
  CHECK(header(f.respond("PUT", "/healthz", "{}"), "Allow") == "GET, HEAD");
  CHECK(f.route("PUT", "/v1/plans/abc/result").route == "/v1/plans/{id}/result");
}

TEST_CASE("HEAD answers as GET without the body and never waits", "[server][http]") {
  Fixture f;
  // Plain responses: an operational endpoint, the API document, the plan list, the web page.
  for (const char* path : {"/healthz", "/readyz", "/openapi.yaml", "/v1/plans?limit=5", "/"}) {
    INFO(path);
    CHECK(f.route("HEAD", path).route == f.route("GET", path).route);
    check_head_of(f.respond("HEAD", path), f.respond("GET", path));
  }
  // Refusals are bodiless too: 404, 400, 404 of a plan.
  for (const char* path : {"/nowhere", "/v1/plans?limit=0", "/v1/plans/0123456789abcdef0123456789abcdef",
                           "/v1/plans/0123456789abcdef0123456789abcdef/events"}) {
    INFO(path);
    check_head_of(f.respond("HEAD", path), f.respond("GET", path));
  }
  // HEAD is not allowed where GET is not: a 405 whose problem document (naming HEAD) is left out.
  const HttpResponse refused = f.respond("HEAD", "/v1/simulations");
  CHECK(refused.status == 405);
  CHECK(header(refused, "Allow") == "POST");
  CHECK(refused.content_type == "application/problem+json");
  CHECK(refused.body.empty());
  REQUIRE(refused.omitted_body);
  CHECK(refused.omitted_body->length > 0u);

  // Deferred work (result, plot, calendar) stays deferred, and its answer loses the body.
  const std::string id = json::parse(f.respond("POST", "/v1/plans", kSmallPlan).body).at("id");
  f.wait_until_finished(id);
  for (const std::string leaf :
       {"/result", "/workers/w1/plot.svg", "/workers/w1/schedule.ics", "/workers/w9/plot.svg"}) {
    INFO(leaf);
    CHECK(std::holds_alternative<DeferredWork>(f.route("HEAD", "/v1/plans/" + id + leaf).action));
    check_head_of(f.respond("HEAD", "/v1/plans/" + id + leaf), f.respond("GET", "/v1/plans/" + id + leaf));
  }
  CHECK(header(f.respond("HEAD", "/v1/plans/" + id + "/workers/w1/schedule.ics"), "Content-Disposition") ==
        "attachment; filename=\"w1.ics\"");

  // A long-poll answers at once with the status, as wait=0 would: the second plan waits in the
  // queue behind the first on the one planning thread, so its status document stays the same.
  f.respond("POST", "/v1/plans", long_plan());
  const std::string queued = json::parse(f.respond("POST", "/v1/plans", long_plan()).body).at("id");
  REQUIRE(f.plans.get(queued)->status == vigil::server::PlanStatus::kQueued);
  CHECK(std::holds_alternative<LongPoll>(f.route("GET", "/v1/plans/" + queued + "?wait=5").action));
  const HttpResponse polled = f.respond("HEAD", "/v1/plans/" + queued + "?wait=5");
  check_head_of(polled, f.respond("GET", "/v1/plans/" + queued));
  CHECK(header(polled, "Retry-After") == "1");

  // The event stream: its opening headers, no body and no Content-Length (a stream's length is not
  // known), for a running plan as for a finished one.
  for (const std::string& plan : {queued, id}) {
    CHECK(std::holds_alternative<EventStream>(f.route("GET", "/v1/plans/" + plan + "/events").action));
    const HttpResponse events = f.respond("HEAD", "/v1/plans/" + plan + "/events");
    CHECK(events.status == 200);
    CHECK(events.content_type == "text/event-stream; charset=utf-8");
    CHECK(header(events, "Cache-Control") == "no-store");
    CHECK(header(events, "X-Accel-Buffering") == "no");
    CHECK(events.body.empty());
    REQUIRE(events.omitted_body);
    CHECK_FALSE(events.omitted_body->length);
  }

  // The lower-case method is another method, not HEAD.
  CHECK(f.respond("head", "/healthz").status == 405);
  CHECK_FALSE(f.respond("head", "/healthz").omitted_body);
}

TEST_CASE("head_response keeps the length of the body it leaves out, once", "[server][http]") {
  HttpResponse get;
  get.status = 409;
  get.content_type = "application/problem+json";
  get.headers = {{"Retry-After", "1"}};
  get.body = std::string(1234, 'x');
  const HttpResponse head = vigil::server::head_response(get);
  check_head_of(head, get);
  const HttpResponse again = vigil::server::head_response(head);
  REQUIRE(again.omitted_body);
  CHECK(again.omitted_body->length == 1234u);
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
  CHECK(f.router.precheck("POST", "/v1/simulations", "text/csv", "")->status == 415);
  CHECK(f.router.precheck("POST", "/v1/nothing", "application/json", "")->status == 404);
  CHECK(!f.router.precheck("POST", "/v1/plans", "application/json", ""));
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

TEST_CASE("worker plot and calendar routes: templates, 404 and 405", "[server][http]") {
  Fixture f;
  const std::string plan = "/v1/plans/0123456789abcdef0123456789abcdef";
  CHECK(f.route("GET", plan + "/workers/w1/plot.svg").route == "/v1/plans/{id}/workers/{worker}/plot.svg");
  CHECK(f.route("GET", plan + "/workers/w1/schedule.ics").route == "/v1/plans/{id}/workers/{worker}/schedule.ics");
  // Odd worker ids stay inside their segment: an encoded slash, dots, quotes, a plus.
  for (const char* worker : {"a%2Fb", "..", "%2e%2e", "%22%3Cx%3E", "a+b", "%00"})
    CHECK(f.route("GET", plan + "/workers/" + worker + "/plot.svg").route ==
          "/v1/plans/{id}/workers/{worker}/plot.svg");
  for (const char* path : {"/workers//plot.svg", "/workers/w1", "/workers/w1/", "/workers/a/b/plot.svg",
                           "/workers/w1/plot.png", "/workers", "/workers/w1/schedule.ics/x"}) {
    const HttpResponse r = f.respond("GET", plan + path);
    CHECK(r.status == 404);
    CHECK(problem_of(r)["type"] == "https://vigil.dev/problems/not-found");
    CHECK(f.route("GET", plan + path).route == "unmatched");
  }
  for (const char* method : {"POST", "DELETE", "PUT"}) {
    const HttpResponse r = f.respond(method, plan + "/workers/w1/schedule.ics", "{}");
    CHECK(r.status == 405);
    CHECK(header(r, "Allow") == "GET, HEAD");
    CHECK(f.route(method, plan + "/workers/w1/plot.svg").route == "/v1/plans/{id}/workers/{worker}/plot.svg");
  }
  // Unknown and implausible plans are 404 "plan-not-found".
  for (const std::string& id :
       {std::string("0123456789abcdef0123456789abcdef"), std::string(".."), std::string(300, 'a')}) {
    const HttpResponse r = f.respond("GET", "/v1/plans/" + id + "/workers/w1/plot.svg");
    CHECK(r.status == 404);
    CHECK(problem_of(r)["type"] == "https://vigil.dev/problems/plan-not-found");
  }
}

TEST_CASE("a succeeded plan's worker as SVG and iCalendar", "[server][http]") {
  Fixture f;
  const HttpResponse created = f.respond("POST", "/v1/plans", kSmallPlan);
  REQUIRE(created.status == 202);
  const std::string id = json::parse(created.body).at("id");
  f.wait_until_finished(id);
  REQUIRE(f.plans.get(id)->status == vigil::server::PlanStatus::kSucceeded);

  const HttpResponse svg = f.respond("GET", "/v1/plans/" + id + "/workers/w1/plot.svg");
  REQUIRE(svg.status == 200);
  CHECK(svg.content_type == "image/svg+xml");
  CHECK(svg.body.rfind("<?xml", 0) == 0);
  CHECK_THAT(svg.body, Catch::Contains("vigil plan for w1"));
  CHECK_THAT(svg.body, Catch::Contains("polyline class=\"trace plan\""));

  const HttpResponse ics = f.respond("GET", "/v1/plans/" + id + "/workers/w1/schedule.ics");
  REQUIRE(ics.status == 200);
  CHECK(ics.content_type == "text/calendar; charset=utf-8");
  CHECK(header(ics, "Content-Disposition") == "attachment; filename=\"w1.ics\"");
  CHECK(ics.body.rfind("BEGIN:VCALENDAR\r\n", 0) == 0);
  // DTSTAMP is the plan's finish time (to the second, UTC), so downloads are byte-identical.
  std::string stamp = vigil::api::format_iso_time(*f.plans.get(id)->finished_at, 0).substr(0, 19);
  stamp.erase(std::remove_if(stamp.begin(), stamp.end(), [](char c) { return c == '-' || c == ':'; }), stamp.end());
  CHECK_THAT(ics.body, Catch::Contains("DTSTAMP:" + stamp + "Z\r\n"));
  CHECK(f.respond("GET", "/v1/plans/" + id + "/workers/w1/schedule.ics").body == ics.body);

  // An unknown worker is a 404 naming it (bounded and printable), on both routes.
  for (const char* leaf : {"/plot.svg", "/schedule.ics"}) {
    const HttpResponse r = f.respond("GET", "/v1/plans/" + id + "/workers/no%2Fbody%0A" + leaf);
    CHECK(r.status == 404);
    const json p = problem_of(r);
    CHECK(p["type"] == "https://vigil.dev/problems/worker-not-found");
    CHECK(p["detail"] == "plan " + id + " has no worker \"no/body?\"");
  }
  // Worker ids are compared exactly (no case folding, no '+' as space).
  CHECK(f.respond("GET", "/v1/plans/" + id + "/workers/W1/plot.svg").status == 404);
  CHECK(f.respond("GET", "/v1/plans/" + id + "/workers/w%31/plot.svg").status == 200);  // "%31" is "1"
}

TEST_CASE("worker plot and calendar of unfinished and cancelled plans are 409", "[server][http]") {
  Fixture f;
  const HttpResponse created = f.respond("POST", "/v1/plans", long_plan());
  REQUIRE(created.status == 202);
  const std::string id = json::parse(created.body).at("id");
  for (const char* leaf : {"/plot.svg", "/schedule.ics"}) {
    const HttpResponse r = f.respond("GET", "/v1/plans/" + id + "/workers/long" + leaf);
    if (vigil::server::is_finished(f.plans.get(id)->status)) continue;  // a very fast machine
    CHECK(r.status == 409);
    CHECK(problem_of(r)["type"] == "https://vigil.dev/problems/plan-not-succeeded");
    CHECK(header(r, "Retry-After") == "1");
    // The workers are known before the plan has finished: a wrong one is 404 at once.
    const HttpResponse wrong = f.respond("GET", "/v1/plans/" + id + "/workers/short" + leaf);
    CHECK(wrong.status == 404);
    CHECK(problem_of(wrong)["type"] == "https://vigil.dev/problems/worker-not-found");
  }
  f.respond("DELETE", "/v1/plans/" + id);
  f.wait_until_finished(id);
  if (f.plans.get(id)->status == vigil::server::PlanStatus::kCancelled) {
    const HttpResponse r = f.respond("GET", "/v1/plans/" + id + "/workers/long/schedule.ics");
    CHECK(r.status == 409);
    CHECK(header(r, "Retry-After").empty());
    CHECK_THAT(problem_of(r)["detail"].get<std::string>(), Catch::Contains("is cancelled"));
  }
}

TEST_CASE("POST /v1/simulations negotiates JSON or SVG by Accept", "[server][http]") {
  Fixture f;
  for (const auto& [accept, type] : std::vector<std::pair<std::string, std::string>>{
           {"", "application/json"},
           {"application/json", "application/json"},
           {"*/*", "application/json"},
           {"application/*", "application/json"},
           {"image/svg+xml, application/json", "application/json"},  // a tie: the default
           {"image/svg+xml;q=0.5, application/json", "application/json"},
           {"image/svg+xml;q=0, */*", "application/json"},
           {"text/html, */*;q=0.1", "application/json"},
           {"image/svg+xml", "image/svg+xml"},
           {"IMAGE/SVG+XML; charset=utf-8", "image/svg+xml"},
           {"image/*", "image/svg+xml"},
           {"application/json;q=0.2, image/svg+xml;q=0.9", "image/svg+xml"},
           {"text/html,image/svg+xml,*/*;q=0.8", "image/svg+xml"},
           {"application/json;q=0, */*", "image/svg+xml"}}) {
    INFO("Accept: " << accept);
    const HttpResponse r = f.post("/v1/simulations", kSimulation, "application/json", accept);
    REQUIRE(r.status == 200);
    CHECK(r.content_type == type);
    CHECK(header(r, "Vary") == "Accept");
    if (type == "image/svg+xml") {
      CHECK(r.body.rfind("<?xml", 0) == 0);
      CHECK_THAT(r.body, Catch::Contains("class=\"shift "));  // the request's shift is drawn (with its kind)
    } else {
      CHECK(json::parse(r.body).at("model") == "hybrid_pr");
    }
  }
  for (const std::string accept : {"text/html", "application/xml, text/*", "image/svg+xml;q=0",
                                   "application/json;q=0, image/svg+xml;q=0", "application/problem+json", "*/*;q=0"}) {
    INFO("Accept: " << accept);
    const HttpResponse r = f.post("/v1/simulations", kSimulation, "application/json", accept);
    CHECK(r.status == 406);
    CHECK_THAT(problem_of(r)["detail"].get<std::string>(), Catch::Contains("application/json, image/svg+xml"));
    CHECK(f.router.precheck("POST", "/v1/simulations", "application/json", accept)->status == 406);
  }
  CHECK(!f.router.precheck("POST", "/v1/simulations", "application/json", "image/svg+xml"));
  // A body that is not acceptable as a type is 415 before any Accept is looked at.
  CHECK(f.post("/v1/simulations", kSimulation, "text/csv", "text/html").status == 415);
  // Errors stay problem documents whatever was asked for.
  const HttpResponse bad = f.post("/v1/simulations", "{}", "application/json", "image/svg+xml");
  CHECK(bad.status == 422);
  problem_of(bad);
}

TEST_CASE("every route answers 406 to an Accept allowing none of the types it produces", "[server][http]") {
  Fixture f;
  for (const vigil::server::Route& route : vigil::server::routes()) {
    if (route.path.find('{') != std::string_view::npos) continue;  // the plan routes: below, on a plan
    INFO(route.method << " " << route.path);
    HttpRequest r;
    r.method = std::string(route.method);
    r.target = std::string(route.path);
    r.content_type = route.accepts.empty() ? "" : std::string(route.accepts.front());
    r.accept = "application/x-nothing-produces-this";
    const HttpResponse refused = f.respond(r);
    CHECK(refused.status == 406);
    CHECK(header(refused, "Vary") == "Accept");
    for (std::string_view type : route.produces)
      CHECK_THAT(problem_of(refused)["detail"].get<std::string>(), Catch::Contains(std::string(type)));
  }
  // The plan routes, on an unknown plan: refused before the plan is looked up.
  for (const std::string target : {"/v1/plans/0123", "/v1/plans/0123/result", "/v1/plans/0123/workers/w/plot.svg",
                                   "/v1/plans/0123/workers/w/schedule.ics", "/v1/plans/0123/events"}) {
    INFO(target);
    HttpRequest r;
    r.method = "GET";
    r.target = target;
    r.accept = "application/x-nothing-produces-this";
    CHECK(f.respond(r).status == 406);
    r.accept = "";
    CHECK(f.respond(r).status != 406);
  }
  // An offered type with parameters (the web page's text/html; charset=utf-8) is its bare type.
  HttpRequest page;
  page.method = "GET";
  page.target = "/";
  page.accept = "text/html";
  CHECK(f.respond(page).status == 200);
  page.accept = "application/json";
  CHECK(f.respond(page).status == 406);
}

TEST_CASE("text/csv is taken only by POST /v1/plans", "[server][http]") {
  Fixture f;
  CHECK(!f.router.precheck("POST", "/v1/plans", "text/csv", ""));
  CHECK(!f.router.precheck("POST", "/v1/plans?timezone=Europe/Berlin", "Text/CSV; charset=UTF-8", ""));
  CHECK(f.router.precheck("POST", "/v1/plans", "text/csv; charset=latin1", "")->status == 415);
  CHECK(f.router.precheck("POST", "/v1/plans", "text/plain", "")->status == 415);
  CHECK(header(*f.router.precheck("POST", "/v1/plans", "text/plain", ""), "Accept-Post") ==
        "application/json, text/csv");
  const auto sim = f.router.precheck("POST", "/v1/simulations", "text/csv", "");
  REQUIRE(sim);
  CHECK(sim->status == 415);
  CHECK(header(*sim, "Accept-Post") == "application/json");
  CHECK(f.post("/v1/simulations", kSmallCsv, "text/csv").status == 415);
}

TEST_CASE("CSV rosters: query parameters are 400, body errors 422 with CSV pointers", "[server][http]") {
  Fixture f;
  for (const auto& [query, parameter] : std::vector<std::pair<std::string, std::string>>{
           {"?objective=best", "objective"},
           {"?timezone=Mars/Olympus", "timezone"},
           {"?horizon_start=yesterday", "horizon_start"},
           {"?horizon_end=2026-03-02T07:00:00%2B01:00&horizon_start=2026-03-02T08:00:00%2B01:00", "horizon_end"},
           {"?horizon_start=2026-03-02T08:00:00", "horizon_start"},  // no offset and no timezone
           {"?step_minutes=5", "step_minutes"}}) {
    INFO(query);
    const HttpResponse r = f.post("/v1/plans" + query, kSmallCsv, "text/csv");
    CHECK(r.status == 400);
    const json p = problem_of(r);
    CHECK(p["type"] == "https://vigil.dev/problems/invalid-parameter");
    CHECK(p["errors"][0]["parameter"] == parameter);
  }
  for (const auto& [csv, pointer] : std::vector<std::pair<std::string, std::string>>{
           {"", "/csv"},
           {"who,when\n", "/csv/header"},
           {"worker,start,end\nw1,2026-03-02T23:00:00+01:00\n", "/csv/line/2"},
           {"worker,start,end\n\nw1,soon,2026-03-03T07:00:00+01:00\n", "/csv/line/3/start"},
           {"worker,start,end\nw 1,2026-03-02T23:00:00+01:00,2026-03-03T07:00:00+01:00\n", "/csv/line/2/worker"},
           // Found by the plan's validation, mapped back onto the CSV: after the query's horizon.
           {"worker,start,end\nw1,2026-03-03T23:00:00+01:00,2026-03-04T09:00:00+01:00\n", "/csv/line/2/end"}}) {
    INFO(csv);
    const HttpResponse r = f.post(std::string("/v1/plans") + kSmallCsvQuery, csv, "text/csv");
    CHECK(r.status == 422);
    const json p = problem_of(r);
    std::vector<std::string> pointers;
    for (const json& e : p["errors"]) pointers.push_back(e["pointer"]);
    CHECK_THAT(pointers, Catch::VectorContains(pointer));
  }
  CHECK(f.plans.list(std::nullopt, 10, std::nullopt, std::nullopt).items.empty());  // nothing was queued
}

TEST_CASE("a CSV roster is submitted like its JSON request, Idempotency-Key included", "[server][http]") {
  Fixture f;
  const HttpResponse created = f.post(std::string("/v1/plans") + kSmallCsvQuery, kSmallCsv, "text/csv", "", "csv-1");
  REQUIRE(created.status == 202);
  const std::string id = json::parse(created.body).at("id");
  CHECK(header(created, "Location") == "/v1/plans/" + id);
  CHECK(header(created, "Idempotent-Replayed").empty());
  // The same CSV with the same key replays; the equal JSON request too (the key names the request).
  const HttpResponse again = f.post(std::string("/v1/plans") + kSmallCsvQuery, kSmallCsv, "text/csv", "", "csv-1");
  CHECK(again.status == 202);
  CHECK(json::parse(again.body).at("id") == id);
  CHECK(header(again, "Idempotent-Replayed") == "true");
  // Another roster under the same key is 422.
  const HttpResponse other = f.post(std::string("/v1/plans") + kSmallCsvQuery + "&objective=cumulative_alertness",
                                    kSmallCsv, "text/csv", "", "csv-1");
  CHECK(other.status == 422);
  CHECK(problem_of(other)["type"] == "https://vigil.dev/problems/idempotency-key-reused");

  f.wait_until_finished(id);
  const HttpResponse result = f.respond("GET", "/v1/plans/" + id + "/result");
  REQUIRE(result.status == 200);
  const json plan = json::parse(result.body);
  CHECK(plan["request"]["objective"] == "shift_alertness");
  CHECK(plan["request"]["horizon"] ==
        json{{"start", "2026-03-02T08:00:00+01:00"}, {"end", "2026-03-04T08:00:00+01:00"}});
  CHECK(plan["workers"][0]["id"] == "w1");
  CHECK(plan["workers"][0]["shifts"] ==
        json::array({{{"start", "2026-03-02T23:00:00+01:00"}, {"end", "2026-03-03T07:00:00+01:00"}}}));
  CHECK(f.respond("GET", "/v1/plans/" + id + "/workers/w1/plot.svg").status == 200);
}

TEST_CASE("the plan service's refusals become problem documents", "[server][http]") {
  Fixture f;
  const std::string running = json::parse(f.respond("POST", "/v1/plans", long_plan()).body).at("id");
  for (int i = 0; i < 300 && f.plans.get(running)->status == vigil::server::PlanStatus::kQueued; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  REQUIRE(f.plans.get(running)->status == vigil::server::PlanStatus::kRunning);
  // Four queued plans behind the running one fill the queue (queue_limit 4).
  for (int i = 0; i < 4; ++i) REQUIRE(f.respond("POST", "/v1/plans", kSmallPlan).status == 202);
  const HttpResponse full = f.respond("POST", "/v1/plans", kSmallPlan);
  CHECK(full.status == 503);
  const json full_doc = problem_of(full);
  CHECK(full_doc["type"] == "https://vigil.dev/problems/queue-full");
  CHECK(full_doc["title"] == "Plan queue full");
  CHECK(full_doc["detail"].get<std::string>().starts_with("the plan queue is full; retry after "));
  CHECK(std::stoi(header(full, "Retry-After")) >= 1);

  const HttpResponse cancelled = f.respond("DELETE", "/v1/plans/" + running);
  CHECK(cancelled.status == 200);
  // A running plan stops at its optimizer's next iteration: on a loaded machine that can take longer
  // than the cancel waits, and the DELETE then answers while the plan still says "running".
  for (int i = 0; i < 500 && f.plans.get(running)->status != vigil::server::PlanStatus::kCancelled; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  REQUIRE(f.plans.get(running)->status == vigil::server::PlanStatus::kCancelled);
  const HttpResponse again = f.respond("DELETE", "/v1/plans/" + running);
  CHECK(again.status == 409);
  CHECK(problem_of(again)["detail"] == "plan " + running +
                                           " has already finished (status cancelled); only queued or running plans "
                                           "can be cancelled");

  f.plans.stop(std::chrono::seconds(2));
  const HttpResponse stopped = f.respond("POST", "/v1/plans", kSmallPlan);
  CHECK(stopped.status == 503);
  CHECK(json::parse(stopped.body) ==
        json{{"type", "https://vigil.dev/problems/service-unavailable"},
             {"title", "Service unavailable"},
             {"status", 503},
             {"detail", "the service is shutting down and accepts no new plans"},
             {"errors",
              json::array({{{"pointer", ""}, {"detail", "the service is shutting down and accepts no new plans"}}})}});
  CHECK(header(stopped, "Retry-After").empty());
}

TEST_CASE("while the plan store cannot be reached: 503 with Retry-After, /readyz 503, /healthz 200", "[server][http]") {
  auto store = std::make_shared<vigil::test::SwitchableStore>();
  PlanServiceOptions o = fixture_options();
  o.store = store;
  Fixture f(o);
  const std::string id = json::parse(f.respond("POST", "/v1/plans", kSmallPlan).body).at("id");
  f.wait_until_finished(id);
  CHECK(f.respond("GET", "/readyz").status == 200);

  store->down = true;
  const std::string detail = "the plan store cannot be reached; retry after 5 s";
  for (const auto& [method, target] :
       std::vector<std::pair<std::string, std::string>>{{"POST", "/v1/plans"},
                                                        {"GET", "/v1/plans/" + id},
                                                        {"GET", "/v1/plans/" + id + "?wait=5"},
                                                        {"GET", "/v1/plans"},
                                                        {"GET", "/v1/plans/" + id + "/result"},
                                                        {"GET", "/v1/plans/" + id + "/events"},
                                                        {"DELETE", "/v1/plans/" + id}}) {
    INFO(method << " " << target);
    const HttpResponse r = f.respond(method, target, method == "POST" ? kSmallPlan : "");
    CHECK(r.status == 503);
    CHECK(header(r, "Retry-After") == "5");
    const json doc = problem_of(r);
    CHECK(doc["type"] == "https://vigil.dev/problems/service-unavailable");
    CHECK(doc["detail"] == detail);
  }
  const HttpResponse not_ready = f.respond("GET", "/readyz");
  CHECK(not_ready.status == 503);
  CHECK(problem_of(not_ready)["detail"] == "the plan store cannot be reached");
  CHECK(f.respond("GET", "/healthz").status == 200);
  CHECK(f.respond("GET", "/metrics").status == 200);

  store->down = false;
  CHECK(f.respond("GET", "/readyz").status == 200);
  CHECK(json::parse(f.respond("GET", "/v1/plans/" + id).body)["status"] == "succeeded");
}
