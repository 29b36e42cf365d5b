// The web page's routes (server/web/web_assets.h, web/): what GET / and its assets answer, byte for
// byte the repository's web/ files, without an API key even when /v1 needs one. The page itself is
// tested in headless Chromium by web_ui_test.py.
#include <fstream>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <variant>

#include <catch2/catch.hpp>

#include "server/observability/http_metrics.h"
#include "server/routes/router.h"
#include "tests/support/routed_response.h"
#include "server/plans/plan_service.h"
#include "server/web/web_assets.h"

using vigil::server::HttpMetrics;
using vigil::server::HttpRequest;
using vigil::server::HttpResponse;
using vigil::server::PlanService;
using vigil::server::PlanServiceOptions;
using vigil::server::Router;
using vigil::server::RouterOptions;

namespace {

struct WebFixture {
  explicit WebFixture(RouterOptions options = {}) : router(plans, metrics, std::move(options)) {}
  PlanService plans{[] {
    PlanServiceOptions o;
    o.threads = 1;
    return o;
  }()};
  HttpMetrics metrics;
  Router router;

  std::pair<std::string, HttpResponse> get(const std::string& target, const std::string& method = "GET") {
    HttpRequest r;
    r.method = method;
    r.target = target;
    auto routed = router.route(r);
    REQUIRE(std::holds_alternative<HttpResponse>(routed.action));
    return {routed.route, std::get<HttpResponse>(routed.action)};
  }
};

using vigil::test::header;

std::string source_file(const std::string& relative) {
  std::ifstream in(std::string(VIGIL_SOURCE_DIR) + "/" + relative, std::ios::binary);
  REQUIRE(in);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("GET / and the page's assets are web/, embedded", "[server][http][web]") {
  WebFixture f;
  for (const auto& [path, file, type] : {std::tuple{"/", "web/index.html", "text/html; charset=utf-8"},
                                         std::tuple{"/app.js", "web/app.js", "text/javascript; charset=utf-8"},
                                         std::tuple{"/app.css", "web/app.css", "text/css; charset=utf-8"},
                                         std::tuple{"/favicon.svg", "web/favicon.svg", "image/svg+xml"}}) {
    INFO(path);
    const auto [route, r] = f.get(path);
    CHECK(route == path);
    CHECK(r.status == 200);
    CHECK(r.content_type == type);
    CHECK(r.body == source_file(file));
    CHECK(header(r, "Cache-Control") == "no-cache");
    CHECK(header(r, "X-Content-Type-Options") == "nosniff");
    const std::string csp = header(r, "Content-Security-Policy");
    CHECK(csp.find("default-src 'self'") != std::string::npos);
    CHECK(csp.find("script-src 'self';") != std::string::npos);
    CHECK(csp.find("unsafe") == std::string::npos);
  }
  CHECK(f.get("/index.html").second.status == 404);
  CHECK(f.get("/app.js/x").second.status == 404);
  const auto [route, post] = f.get("/", "POST");
  CHECK(post.status == 405);
  CHECK(header(post, "Allow") == "GET, HEAD");
}

TEST_CASE("the page loads only its own assets and has no inline code", "[server][http][web]") {
  const std::string html = std::string(vigil::server::find_web_asset("/")->body);
  const std::regex ref(R"re((?:src|href)="([^"]*)")re");
  int refs = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), ref); it != std::sregex_iterator(); ++it) {
    const std::string url = (*it)[1];
    INFO(url);
    ++refs;
    if (url == "/openapi.yaml") continue;  // a link to the API contract
    CHECK(vigil::server::find_web_asset(url) != nullptr);
  }
  CHECK(refs >= 3);
  CHECK(html.find("<script>") == std::string::npos);
  CHECK(html.find("<style") == std::string::npos);
  CHECK(!std::regex_search(html, std::regex(R"(\son[a-z]+=)")));
  CHECK(html.find("http://") == std::string::npos);
  CHECK(html.find("https://") == std::string::npos);
}

TEST_CASE("the page needs no API key when /v1 does", "[server][http][web]") {
  RouterOptions options;
  auto keys = std::make_shared<vigil::server::ApiKeys>();
  keys->add(vigil::server::api_key_digest("k1"), {"owner", std::nullopt});
  options.api_keys = keys;
  WebFixture f(options);
  CHECK(f.get("/").second.status == 200);
  CHECK(f.get("/app.js").second.status == 200);
  CHECK(f.get("/v1/plans").second.status == 401);
}
