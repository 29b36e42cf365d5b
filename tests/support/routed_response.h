// Router tests without a socket: the response a routed request gets as the connection would send
// it, a header of it, and waiting for a plan to finish.
#pragma once

#include <chrono>
#include <string>
#include <thread>
#include <utility>
#include <variant>

#include <catch2/catch.hpp>

#include "server/http/http_types.h"
#include "server/plans/plan_service.h"
#include "server/routes/router.h"

namespace vigil::test {

// Deferred work run inline, then the request's finish (Vary, rate limits, If-None-Match) applied.
inline server::HttpResponse as_sent(server::Routed routed) {
  server::HttpResponse response;
  if (auto* d = std::get_if<server::DeferredWork>(&routed.action)) {
    response = d->work();
  } else {
    REQUIRE(std::holds_alternative<server::HttpResponse>(routed.action));
    response = std::get<server::HttpResponse>(routed.action);
  }
  return server::finish_response(std::move(response), routed.finish);
}

// The value of header `name` (exact case), empty when absent.
inline std::string header(const server::HttpResponse& r, const std::string& name) {
  for (const auto& [n, v] : r.headers)
    if (n == name) return v;
  return "";
}

// Waits up to 30 s for plan `id` to reach a final status.
inline void wait_until_finished(server::PlanService& plans, const std::string& id) {
  for (int i = 0; i < 300 && !server::is_finished(plans.get(id)->status); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  REQUIRE(server::is_finished(plans.get(id)->status));
}

}  // namespace vigil::test
