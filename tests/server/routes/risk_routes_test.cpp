// GET /v1/plans/{id}/risk.svg and /risk.csv (server/routes/risk_views.h) through the router: 404
// for an unknown plan, 409 with Retry-After until it has succeeded, then the heat map and the CSV
// of the stored result's shift_risk / baseline_shift_risk, immutable like the result; 409
// risk-not-available for a plan result without per-shift risk. The per-shift figures come from the
// planner (issue 26); here a store replaces them by fixed ones, so that these routes are checked
// on the real plan, service and router with figures known exactly.
#include <string>
#include <thread>
#include <variant>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "server/observability/http_metrics.h"
#include "server/plans/plan_service.h"
#include "server/routes/router.h"
#include "tests/support/routed_response.h"
#include "server/store/memory/memory_plan_store.h"

using nlohmann::json;
using vigil::server::DeferredWork;
using vigil::server::HttpMetrics;
using vigil::server::HttpRequest;
using vigil::server::HttpResponse;
using vigil::server::PlanService;
using vigil::server::PlanServiceOptions;
using vigil::server::Router;

namespace {

const char* kPlan = R"({"horizon": {"start": "2026-03-02T08:00:00+01:00", "end": "2026-03-04T08:00:00+01:00"},
  "workers": [{"id": "w1", "shifts": [{"start": "2026-03-02T23:00:00+01:00", "end": "2026-03-03T07:00:00+01:00"}]}]})";

json risk_of(const json& shift, const std::string& risk) {
  return {{"index", 0},
          {"start", shift.at("start")},
          {"end", shift.at("end")},
          {"kind", "night"},
          {"kss_mean", 6.5},
          {"kss_peak", 7.8},
          {"minutes_kss_7_or_more", 120.0},
          {"expected_lapses", 2.5},
          {"alertness_min", -0.4},
          {"risk", risk}};
}

// Results get a fixed per-shift risk in place of the planner's: the plan's first shift high in the
// spontaneous baseline, elevated in the plan (`add` false: the result as stored, with its risk
// removed, stands for a plan from before per-shift risk).
struct RiskAddingStore : vigil::server::InMemoryPlanStore {
  bool add = true;
  std::optional<json> result(const std::string& id) const override {
    std::optional<json> r = InMemoryPlanStore::result(id);
    if (r && !add)
      for (json& w : r->at("workers")) {
        w.erase("shift_risk");
        w.erase("baseline_shift_risk");
      }
    if (r && add)
      for (json& w : r->at("workers"))
        if (!w.at("shifts").empty()) {
          w["shift_risk"] = json::array({risk_of(w.at("shifts").at(0), "elevated")});
          w["baseline_shift_risk"] = json::array({risk_of(w.at("shifts").at(0), "high")});
        }
    return r;
  }
};

struct Fixture {
  explicit Fixture(std::shared_ptr<RiskAddingStore> s) : store(s), plans(options(s)) {}
  static PlanServiceOptions options(std::shared_ptr<RiskAddingStore> s) {
    PlanServiceOptions o;
    o.threads = 1;
    o.queue_limit = 4;
    o.store = s;
    return o;
  }
  std::shared_ptr<RiskAddingStore> store;
  PlanService plans;
  HttpMetrics metrics;
  Router router{plans, metrics};

  HttpResponse respond(const std::string& method, const std::string& target, const std::string& body = "",
                       const std::string& accept = "") {
    HttpRequest r;
    r.method = method;
    r.target = target;
    r.content_type = body.empty() ? "" : "application/json";
    r.accept = accept;
    r.body = body;
    return vigil::test::as_sent(router.route(r));
  }
  void wait_until_finished(const std::string& id) { vigil::test::wait_until_finished(plans, id); }
};

using vigil::test::header;

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("GET /v1/plans/{id}/risk.svg and risk.csv", "[server][http][risk_views]") {
  auto store = std::make_shared<RiskAddingStore>();
  Fixture f(store);
  CHECK(f.respond("GET", "/v1/plans/0123456789abcdef0123456789abcdef/risk.svg").status == 404);
  CHECK(f.respond("GET", "/v1/plans/0123456789abcdef0123456789abcdef/risk.csv").status == 404);
  const std::string id = json::parse(f.respond("POST", "/v1/plans", kPlan).body).at("id");
  f.wait_until_finished(id);

  const HttpResponse svg = f.respond("GET", "/v1/plans/" + id + "/risk.svg");
  REQUIRE(svg.status == 200);
  CHECK(svg.content_type == "image/svg+xml");
  CHECK(count(svg.body, "<rect class=\"cell risk-high\"") == 1);      // spontaneous
  CHECK(count(svg.body, "<rect class=\"cell risk-elevated\"") == 1);  // plan
  CHECK(count(svg.body, "class=\"high-mark\"") == 1);
  CHECK(svg.body.find(">spontaneous</text>") != std::string::npos);
  CHECK(svg.body.find(">plan</text>") != std::string::npos);
  CHECK(svg.body.find("data-date=\"2026-03-02\"") != std::string::npos);
  CHECK(header(svg, "Cache-Control").find("immutable") != std::string::npos);
  CHECK_FALSE(header(svg, "ETag").empty());
  // An Accept that allows no SVG is refused like on every route (406).
  CHECK(f.respond("GET", "/v1/plans/" + id + "/risk.svg", "", "application/json").status == 406);

  const HttpResponse csv = f.respond("GET", "/v1/plans/" + id + "/risk.csv");
  REQUIRE(csv.status == 200);
  CHECK(csv.content_type.starts_with("text/csv"));
  CHECK(header(csv, "Content-Disposition") == "attachment; filename=\"vigil-plan-" + id + "-risk.csv\"");
  CHECK(csv.body ==
        "schedule,worker,timezone,shift_index,date,start,end,kind,kss_mean,kss_peak,minutes_kss_7_or_more,"
        "expected_lapses,alertness_min,risk\r\n"
        "spontaneous,w1,,0,2026-03-02,2026-03-02T23:00:00+01:00,2026-03-03T07:00:00+01:00,night,6.50,7.80,120.0,"
        "2.50,-0.400,high\r\n"
        "plan,w1,,0,2026-03-02,2026-03-02T23:00:00+01:00,2026-03-03T07:00:00+01:00,night,6.50,7.80,120.0,2.50,"
        "-0.400,elevated\r\n");
  // HEAD answers as GET without the body.
  const HttpResponse head = f.respond("HEAD", "/v1/plans/" + id + "/risk.csv");
  CHECK(head.status == 200);
  CHECK(head.body.empty());
  // Only GET (and HEAD).
  CHECK(f.respond("POST", "/v1/plans/" + id + "/risk.svg", "{}").status == 405);
}

TEST_CASE("risk views of a plan without per-shift risk: 409 risk-not-available", "[server][http][risk_views]") {
  auto store = std::make_shared<RiskAddingStore>();
  store->add = false;
  Fixture f(store);
  const std::string id = json::parse(f.respond("POST", "/v1/plans", kPlan).body).at("id");
  f.wait_until_finished(id);
  for (const char* leaf : {"/risk.svg", "/risk.csv"}) {
    INFO(leaf);
    const HttpResponse r = f.respond("GET", "/v1/plans/" + id + leaf);
    CHECK(r.status == 409);
    CHECK(r.content_type == "application/problem+json");
    const json problem = json::parse(r.body);
    CHECK(problem.at("type") == "https://vigil.dev/problems/risk-not-available");
    CHECK(problem.at("detail").get<std::string>().find("no per-shift risk") != std::string::npos);
  }
}
