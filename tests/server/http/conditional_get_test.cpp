// ETags, Cache-Control and If-None-Match (server/http/conditional_get.h), and what the router adds to
// its responses: validators, Vary and rate limits (finish_response in server/routes/router.h).
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <variant>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "server/access/api_keys.h"
#include "server/http/conditional_get.h"
#include "server/observability/http_metrics.h"
#include "server/routes/router.h"
#include "tests/support/routed_response.h"
#include "server/plans/plan_service.h"

using nlohmann::json;
using vigil::server::answer_conditionally;
using vigil::server::DeferredWork;
using vigil::server::finish_response;
using vigil::server::HttpRequest;
using vigil::server::HttpResponse;
using vigil::server::if_none_match_matches;
using vigil::server::LongPoll;
using vigil::server::Routed;

namespace {

using vigil::test::header;

HttpResponse tagged(const std::string& etag) {
  HttpResponse r;
  r.content_type = "image/svg+xml";
  r.body = "<svg/>";
  r.headers = {{"ETag", etag}, {"Cache-Control", "no-cache"}, {"Retry-After", "1"}, {"Content-Disposition", "x"}};
  return r;
}

const char* kSmallPlan = R"({"horizon": {"start": "2026-03-02T08:00:00+01:00", "end": "2026-03-04T08:00:00+01:00"},
  "workers": [{"id": "w1", "shifts": [{"start": "2026-03-02T23:00:00+01:00", "end": "2026-03-03T07:00:00+01:00"}]}]})";

vigil::server::PlanServiceOptions one_thread() {
  vigil::server::PlanServiceOptions o;
  o.threads = 1;
  return o;
}

// A router and a way to send it requests as the connection does: the action run to its response,
// then the request's finish applied.
struct Server {
  explicit Server(vigil::server::RouterOptions options = {}) : router(plans, metrics, std::move(options)) {}

  vigil::server::PlanService plans{one_thread()};
  vigil::server::HttpMetrics metrics;
  vigil::server::Router router;

  HttpResponse send(HttpRequest request) {
    Routed routed = router.route(std::move(request));
    HttpResponse response;
    if (auto* d = std::get_if<DeferredWork>(&routed.action)) response = d->work();
    else if (auto* poll = std::get_if<LongPoll>(&routed.action))
      response = router.plan_status_response(plans.get(poll->id));
    else response = std::get<HttpResponse>(routed.action);
    return finish_response(std::move(response), routed.finish);
  }
  HttpResponse get(const std::string& target, const std::string& if_none_match = "",
                   const std::string& method = "GET") {
    HttpRequest r;
    r.method = method;
    r.target = target;
    r.if_none_match = if_none_match;
    return send(r);
  }
  std::string submit_and_finish() {
    HttpRequest r;
    r.method = "POST";
    r.target = "/v1/plans";
    r.content_type = "application/json";
    r.body = kSmallPlan;
    const std::string id = json::parse(send(r).body).at("id");
    for (int i = 0; i < 300 && !vigil::server::is_finished(plans.get(id)->status); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    REQUIRE(plans.get(id)->status == vigil::server::PlanStatus::kSucceeded);
    return id;
  }
};

// The API keys `owners` names (key -> owner), as the key file would give them.
std::shared_ptr<const vigil::server::ApiKeys> keys_of(const std::vector<std::pair<std::string, std::string>>& owners) {
  auto keys = std::make_shared<vigil::server::ApiKeys>();
  for (const auto& [key, owner] : owners) keys->add(vigil::server::api_key_digest(key), {owner, std::nullopt});
  return keys;
}

}  // namespace

TEST_CASE("If-None-Match: lists, *, and the weak comparison", "[server][conditional]") {
  CHECK(if_none_match_matches("\"a\"", "\"a\""));
  CHECK(if_none_match_matches("W/\"a\"", "\"a\""));
  CHECK(if_none_match_matches("\"a\"", "W/\"a\""));
  CHECK(if_none_match_matches("\"x\", W/\"y\" ,\"a\"", "\"a\""));
  CHECK(if_none_match_matches("*", "\"anything\""));
  CHECK(if_none_match_matches("\"a,b\"", "\"a,b\""));  // a comma inside a tag is part of it
  CHECK_FALSE(if_none_match_matches("\"a\"", "\"b\""));
  CHECK_FALSE(if_none_match_matches("\"ab\"", "\"a\""));
  CHECK_FALSE(if_none_match_matches("a", "\"a\""));             // unquoted: malformed
  CHECK_FALSE(if_none_match_matches("bogus, \"a\"", "\"a\""));  // a malformed member ends the list
  CHECK_FALSE(if_none_match_matches("\"a", "\"a\""));
  CHECK_FALSE(if_none_match_matches("", "\"a\""));
}

TEST_CASE("a 200 whose ETag matches becomes a 304 without body, keeping its caching headers", "[server][conditional]") {
  const HttpResponse not_modified = answer_conditionally(tagged("\"v1\""), "W/\"v1\"");
  CHECK(not_modified.status == 304);
  CHECK(not_modified.body.empty());
  CHECK(not_modified.content_type.empty());
  REQUIRE(not_modified.omitted_body);
  CHECK_FALSE(not_modified.omitted_body->length);  // no Content-Length
  CHECK(header(not_modified, "ETag") == "\"v1\"");
  CHECK(header(not_modified, "Cache-Control") == "no-cache");
  CHECK(header(not_modified, "Retry-After") == "1");
  CHECK(header(not_modified, "Content-Disposition").empty());

  CHECK(answer_conditionally(tagged("\"v1\""), "\"v2\"").status == 200);
  CHECK(answer_conditionally(tagged("\"v1\""), "").status == 200);
  HttpResponse problem = tagged("\"v1\"");
  problem.status = 404;
  CHECK(answer_conditionally(problem, "*").status == 404);
  HttpResponse untagged;
  untagged.body = "x";
  CHECK(answer_conditionally(untagged, "*").status == 200);
}

TEST_CASE("immutable representations get a strong ETag from their bytes", "[server][conditional]") {
  HttpResponse a, b, c;
  a.body = b.body = "same bytes";
  c.body = "other bytes";
  for (HttpResponse* r : {&a, &b, &c}) vigil::server::mark_immutable(*r);
  CHECK(header(a, "ETag") == header(b, "ETag"));
  CHECK(header(a, "ETag") != header(c, "ETag"));
  CHECK(header(a, "ETag").size() == 18);  // "<16 hex digits>"
  CHECK(header(a, "ETag").front() == '"');
  CHECK(header(a, "Cache-Control") == "private, max-age=31536000, immutable");
}

TEST_CASE("status, result, plot and calendar answer If-None-Match with 304", "[server][conditional]") {
  Server s;
  const std::string id = s.submit_and_finish();
  const std::string base = "/v1/plans/" + id;

  const HttpResponse status = s.get(base);
  REQUIRE(status.status == 200);
  CHECK(header(status, "ETag") == "W/\"" + std::to_string(s.plans.get(id)->version) + "\"");
  CHECK(header(status, "Cache-Control") == "no-cache");
  const HttpResponse status_again = s.get(base, header(status, "ETag"));
  CHECK(status_again.status == 304);
  CHECK(status_again.body.empty());
  CHECK(header(status_again, "ETag") == header(status, "ETag"));
  CHECK(s.get(base, "W/\"0\"").status == 200);

  for (const std::string leaf : {"/result", "/workers/w1/plot.svg", "/workers/w1/schedule.ics"}) {
    INFO(leaf);
    const HttpResponse full = s.get(base + leaf);
    REQUIRE(full.status == 200);
    const std::string etag = header(full, "ETag");
    CHECK(etag.front() == '"');  // strong
    CHECK(header(full, "Cache-Control") == "private, max-age=31536000, immutable");
    CHECK(s.get(base + leaf).body == full.body);
    CHECK(header(s.get(base + leaf), "ETag") == etag);
    const HttpResponse cached = s.get(base + leaf, "\"other\", " + etag);
    CHECK(cached.status == 304);
    CHECK(cached.body.empty());
    CHECK(header(cached, "Cache-Control") == "private, max-age=31536000, immutable");
    const HttpResponse head = s.get(base + leaf, etag, "HEAD");
    CHECK(head.status == 304);
    REQUIRE(head.omitted_body);
    CHECK_FALSE(head.omitted_body->length);  // no Content-Length on a 304
    CHECK(s.get(base + leaf, "*").status == 304);
  }
  // Another plan's tag, or a 404, is never a 304.
  CHECK(s.get(base + "/workers/nobody/plot.svg", "*").status == 404);
}

TEST_CASE("Vary names Accept where a route negotiates, Authorization when keys are on", "[server][conditional]") {
  SECTION("without keys") {
    Server s;
    HttpRequest sim;
    sim.method = "POST";
    sim.target = "/v1/simulations";
    sim.content_type = "application/json";
    sim.body = "{}";
    CHECK(header(s.send(sim), "Vary") == "Accept");
    sim.accept = "text/html";
    const HttpResponse refused = s.send(sim);
    CHECK(refused.status == 406);
    CHECK(header(refused, "Vary") == "Accept");
    CHECK(header(s.get("/v1/plans"), "Vary").empty());
  }
  SECTION("with keys") {
    vigil::server::RouterOptions options;
    options.api_keys = keys_of({{"k1", "alice"}});
    Server s(options);
    HttpRequest list;
    list.method = "GET";
    list.target = "/v1/plans";
    CHECK(header(s.send(list), "Vary") == "Authorization");  // the 401 too
    list.authorization = "Bearer k1";
    const HttpResponse listed = s.send(list);
    CHECK(listed.status == 200);
    CHECK(header(listed, "Vary") == "Authorization");
    HttpRequest sim = list;
    sim.method = "POST";
    sim.target = "/v1/simulations";
    sim.content_type = "application/json";
    sim.body = "{}";
    CHECK(header(s.send(sim), "Vary") == "Accept, Authorization");
    CHECK(header(s.get("/healthz"), "Vary").empty());
  }
}

TEST_CASE("rate limits: per API key on /v1, with RateLimit headers, 429 past the burst", "[server][ratelimit]") {
  vigil::server::RouterOptions options;
  options.api_keys = keys_of({{"k1", "alice"}, {"k2", "alice"}});
  options.rate_limiter = std::make_shared<vigil::server::RateLimiter>(vigil::server::RateLimit{0.01, 2.0});
  Server s(options);
  const auto list = [&](const std::string& key) {
    HttpRequest r;
    r.method = "GET";
    r.target = "/v1/plans";
    r.authorization = "Bearer " + key;
    return s.send(r);
  };
  const HttpResponse first = list("k1");
  CHECK(first.status == 200);
  CHECK(header(first, "RateLimit-Policy") == "\"default\";q=2;w=200");
  CHECK(header(first, "RateLimit") == "\"default\";r=1;t=100");
  CHECK(list("k1").status == 200);
  const HttpResponse limited = list("k1");
  CHECK(limited.status == 429);
  CHECK(limited.content_type == "application/problem+json");
  CHECK(json::parse(limited.body).at("type") == "https://vigil.dev/problems/rate-limited");
  CHECK(header(limited, "Retry-After") == "100");
  CHECK(header(limited, "RateLimit") == "\"default\";r=0;t=200");
  CHECK(header(limited, "RateLimit-Policy") == "\"default\";q=2;w=200");
  // The other key of the same owner has its own bucket; unlimited routes stay open.
  CHECK(list("k2").status == 200);
  CHECK(s.get("/healthz").status == 200);
  CHECK(header(s.get("/healthz"), "RateLimit").empty());
  CHECK(s.get("/openapi.yaml").status == 200);
}

TEST_CASE("rate limits without API keys are per client address", "[server][ratelimit]") {
  vigil::server::RouterOptions options;
  options.rate_limiter = std::make_shared<vigil::server::RateLimiter>(vigil::server::RateLimit{0.01, 1.0});
  Server s(options);
  const auto list = [&](const std::string& address) {
    HttpRequest r;
    r.method = "GET";
    r.target = "/v1/plans";
    r.client_address = address;
    return s.send(r).status;
  };
  CHECK(list("192.0.2.1") == 200);
  CHECK(list("192.0.2.1") == 429);
  CHECK(list("192.0.2.2") == 200);
}
