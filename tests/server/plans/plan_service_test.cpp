// The plan jobs behind POST /v1/plans (server/plans/plan_service.h), through the real optimizer: queue,
// thread pool, progress, cancellation, watches, listing, shutdown, the store seam, two services
// sharing one store as replicas, lease rescue and an unreachable store.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <future>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "api/iso_time.h"
#include "api/optimize.h"
#include "api/problem.h"
#include "api/wall_clock.h"
#include "server/plans/plan_service.h"
#include "server/store/plan_store.h"
#include "server/store/memory/memory_plan_store.h"
#include "server/plans/status_document.h"
#include "tests/support/sanitizer.h"
#include "tests/support/scripted_webhook_sender.h"
#include "tests/support/switchable_store.h"

using nlohmann::json;
using namespace std::chrono_literals;
using vigil::server::AlreadyFinished;
using vigil::server::Cancelled;
using vigil::server::InMemoryPlanStore;
using vigil::server::PlanNotFound;
using vigil::server::PlanRecord;
using vigil::server::PlanService;
using vigil::server::PlanServiceOptions;
using vigil::server::PlanStatus;
using vigil::server::Submitted;
using Clock = std::chrono::steady_clock;

namespace {

constexpr double kStart = 1772438400.0;  // 2026-03-02T08:00:00Z, the horizons' start

std::string at_hours(double hours) { return vigil::api::format_iso_time(kStart + hours * 3600.0, 0); }

json night_shift(int night) {  // 23:00 to 07:00 UTC, the first starting on March 2
  return {{"start", at_hours(15.0 + 24.0 * night)}, {"end", at_hours(23.0 + 24.0 * night)}};
}

json worker(const std::string& id, int nights, double tau = 24.2) {
  json shifts = json::array();
  for (int d = 0; d < nights; ++d) shifts.push_back(night_shift(d));
  return {{"id", id}, {"tau_hours", tau}, {"shifts", shifts}};
}

json plan_request(std::vector<json> workers, int days) {
  return {{"horizon", {{"start", at_hours(0.0)}, {"end", at_hours(24.0 * days)}}}, {"workers", workers}};
}

// One worker, two night shifts over two days: about 0.1-0.3 s of optimization.
json small_request(const std::string& id = "nurse-1") { return plan_request({worker(id, 2)}, 2); }
// 30 days of night shifts: around a second, for cancelling and stopping while it runs.
json long_request() { return plan_request({worker("long", 29)}, 30); }

PlanServiceOptions options(int threads, std::size_t queue_limit = 64) {
  PlanServiceOptions o;
  o.threads = threads;
  o.queue_limit = queue_limit;
  o.progress_interval = 10ms;  // so that a running plan shows progress early, however fast it is
  return o;
}

// Submits without an Idempotency-Key or owner; the plan must be accepted.
PlanRecord accept(PlanService& service, const json& request) {
  auto outcome = service.submit(request, std::nullopt, std::nullopt);
  REQUIRE(std::holds_alternative<Submitted>(outcome));
  CHECK_FALSE(std::get<Submitted>(outcome).replayed);
  return std::get<Submitted>(outcome).record;
}

// The record of a cancel() that must say Cancelled, or of one that must say AlreadyFinished.
template <typename Outcome>
PlanRecord cancel_as(PlanService& service, const std::string& id) {
  auto outcome = service.cancel(id);
  REQUIRE(std::holds_alternative<Outcome>(outcome));
  return std::get<Outcome>(outcome).record;
}

PlanRecord wait_until(const PlanService& service, const std::string& id,
                      const std::function<bool(const PlanRecord&)>& done, std::chrono::milliseconds timeout = 20s) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    std::optional<PlanRecord> r = service.get(id);
    REQUIRE(r);
    if (done(*r)) return *r;
    if (Clock::now() > deadline)
      FAIL("timed out waiting for plan " << id << " (status " << to_string(r->status) << ")");
    std::this_thread::sleep_for(2ms);
  }
}

PlanRecord wait_finished(const PlanService& service, const std::string& id, std::chrono::milliseconds timeout = 20s) {
  return wait_until(
      service, id, [](const PlanRecord& r) { return vigil::server::is_finished(r.status); }, timeout);
}

bool iterating(const PlanRecord& r) {
  return r.status == PlanStatus::kRunning && !r.workers.empty() && r.workers[0].iteration > 0;
}

// Next version of a record through watch(), or nullopt after `timeout`.
std::optional<std::optional<PlanRecord>> next_version(PlanService& service, const std::string& id, std::uint64_t seen,
                                                      std::chrono::milliseconds timeout = 10s) {
  auto promise = std::make_shared<std::promise<std::optional<PlanRecord>>>();
  auto future = promise->get_future();
  auto handle = service.watch(id, seen, [promise](std::optional<PlanRecord> r) { promise->set_value(std::move(r)); });
  if (future.wait_for(timeout) != std::future_status::ready) return std::nullopt;
  return future.get();
}

json without_timings(json plan) {
  for (json& w : plan["workers"]) w["optimizer"].erase("seconds");
  return plan;
}

double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

}  // namespace

TEST_CASE("plan service: status names and the status document", "[server][plans]") {
  using vigil::server::parse_plan_status;
  for (PlanStatus s :
       {PlanStatus::kQueued, PlanStatus::kRunning, PlanStatus::kSucceeded, PlanStatus::kFailed, PlanStatus::kCancelled})
    CHECK(parse_plan_status(to_string(s)) == s);
  CHECK_FALSE(parse_plan_status("done"));
  CHECK_FALSE(parse_plan_status("Queued"));

  PlanRecord r;
  r.id = "0123456789abcdef0123456789abcdef";
  r.status = PlanStatus::kRunning;
  r.workers_total = 2;
  r.workers_done = 1;
  r.workers = {{"a", 12, -3.5, true, 2.5, 2.5}, {"b", 0, std::nullopt, false, 0.0, 2.5}};
  r.created_at = 1772438400.25;  // 2026-03-02T08:00:00.25Z
  r.started_at = 1772438401.0;
  r.error = json{{"title", "ignored unless failed"}};
  const json doc = vigil::server::status_document(r);
  CHECK(
      doc ==
      json{{"id", r.id},
           {"status", "running"},
           {"progress",
            {{"workers_done", 1},
             {"workers_total", 2},
             {"workers",
              {{{"id", "a"}, {"iteration", 12}, {"days_planned", 2.5}, {"days_total", 2.5}, {"objective", -3.5}},
               {{"id", "b"}, {"iteration", 0}, {"days_planned", 0.0}, {"days_total", 2.5}, {"objective", nullptr}}}}}},
           {"created_at", "2026-03-02T08:00:00+00:00"},
           {"started_at", "2026-03-02T08:00:01+00:00"},
           {"finished_at", nullptr}});
  r.status = PlanStatus::kFailed;
  r.finished_at = 1772438402.0;
  const json failed = vigil::server::status_document(r);
  CHECK(failed["error"] == r.error);
  CHECK(failed["finished_at"] == "2026-03-02T08:00:02+00:00");
}

// A replica parses a plan posted to another replica first on its worker threads, and the HTTP
// server's request threads (started after the service) parse assessments: time zones are looked up
// first on threads started after the service, which reads the tz database before it starts its own
// (api::WallClock::load_zones). Two threads
// started after the service look Berlin up one after the other; under ThreadSanitizer this test
// fails (a data race in memcmp, libdate-tz's zone list) when the constructor does not read it.
TEST_CASE("plan service: time zones looked up first on threads started after the service", "[server][plans][timezone]") {
  PlanServiceOptions options;
  options.threads = 1;
  PlanService service(options);
  const auto berlin_offset = [](std::chrono::milliseconds after) {
    std::this_thread::sleep_for(after);  // no happens-before between the two threads
    return vigil::api::WallClock::zone("Europe/Berlin").offset_minutes_at(1774746000.0);  // spring forward
  };
  auto first = std::async(std::launch::async, berlin_offset, 0ms);
  auto second = std::async(std::launch::async, berlin_offset, 200ms);
  CHECK(first.get() == 120);
  CHECK(second.get() == 120);
}

TEST_CASE("plan service: a plan runs to success and its result is the optimize operation's", "[server][plans]") {
  PlanService service(options(2));
  REQUIRE(service.ready());
  const json request = small_request();
  const PlanRecord submitted = accept(service, request);
  CHECK(submitted.status == PlanStatus::kQueued);
  CHECK(submitted.id.size() == 32);
  CHECK(submitted.id.find_first_not_of("0123456789abcdef") == std::string::npos);
  CHECK(submitted.workers_total == 1);
  REQUIRE(submitted.workers.size() == 1);
  CHECK(submitted.workers[0].id == "nurse-1");
  CHECK_FALSE(submitted.started_at);

  const PlanRecord done = wait_finished(service, submitted.id);
  REQUIRE(done.status == PlanStatus::kSucceeded);
  CHECK(done.workers_done == 1);
  CHECK(done.workers[0].done);
  CHECK(done.workers[0].iteration > 0);
  REQUIRE(done.workers[0].objective);
  REQUIRE(done.started_at);
  REQUIRE(done.finished_at);
  CHECK(*done.started_at >= done.created_at);
  CHECK(*done.finished_at >= *done.started_at);
  CHECK_FALSE(done.error);
  CHECK(done.version > submitted.version);

  const std::optional<json> result = service.result(submitted.id);
  REQUIRE(result);
  const json direct = vigil::api::run_optimization(request);
  CHECK(result->at("workers")[0]["summary"]["objective"].get<double>() ==
        Approx(direct["workers"][0]["summary"]["objective"].get<double>()).margin(1e-9));
  CHECK(without_timings(*result) == without_timings(direct));

  const auto m = service.metrics();
  CHECK(m.succeeded == 1);
  CHECK(m.failed == 0);
  CHECK(m.cancelled == 0);
  CHECK(m.queue_depth == 0);
  CHECK(m.running == 0);
  CHECK(m.optimizer_seconds > 0.0);

  // Ids are fresh random 128-bit values.
  std::set<std::string> ids{submitted.id};
  for (int i = 0; i < 3; ++i) ids.insert(accept(service, small_request()).id);
  CHECK(ids.size() == 4);
}

TEST_CASE("plan service: an invalid request is refused with pointers and leaves no record", "[server][plans]") {
  PlanService service(options(1));
  json bad = small_request();
  bad["workers"][0]["shifts"][1]["end"] = "2026-03-03T07:00:00";  // no offset
  bad["objective"] = "speed";
  try {
    service.submit(bad, std::nullopt, std::nullopt);
    FAIL("accepted an invalid request");
  } catch (const vigil::api::InvalidRequest& e) {
    CHECK(e.status() == 422);
    std::set<std::string> pointers;
    for (const auto& err : e.errors()) pointers.insert(err.pointer);
    CHECK(pointers.count("/workers/0/shifts/1/end") == 1);
    CHECK(pointers.count("/objective") == 1);
  }
  CHECK_THROWS_AS(service.submit(json::array(), std::nullopt, std::nullopt), vigil::api::InvalidRequest);
  CHECK(service.list(std::nullopt, 100, std::nullopt, std::nullopt).items.empty());
  CHECK(service.metrics().queue_depth == 0);
}

TEST_CASE("plan service: a full queue refuses plans, cancel of queued, running and finished plans", "[server][plans]") {
  PlanService service(options(1, 1));
  const PlanRecord running = accept(service, long_request());
  wait_until(service, running.id, iterating);
  const PlanRecord queued = accept(service, small_request());
  CHECK(service.metrics().queue_depth == 1);
  CHECK(service.metrics().running == 1);
  const auto refused = service.submit(small_request(), std::nullopt, std::nullopt);
  REQUIRE(std::holds_alternative<vigil::server::QueueFull>(refused));
  CHECK(std::get<vigil::server::QueueFull>(refused).retry_after >= 1s);
  CHECK(std::get<vigil::server::QueueFull>(refused).retry_after <= 3600s);
  // the refused plan left nothing
  CHECK(service.list(std::nullopt, 100, std::nullopt, std::nullopt).items.size() == 2);

  // Queued: cancelled at once, never started.
  PlanRecord r = cancel_as<Cancelled>(service, queued.id);
  CHECK(r.status == PlanStatus::kCancelled);
  CHECK_FALSE(r.started_at);
  CHECK(r.finished_at);
  CHECK(service.get(queued.id)->status == PlanStatus::kCancelled);
  CHECK_FALSE(service.result(queued.id));
  CHECK(service.metrics().queue_depth == 0);

  // Running: the optimizer stops between iterations, well within 200 ms (in Release).
  const auto t0 = Clock::now();
  r = cancel_as<Cancelled>(service, running.id);
  const double latency_ms = ms_since(t0);
  INFO("cancel latency " << latency_ms << " ms");
  CHECK(r.status == PlanStatus::kCancelled);
  CHECK(latency_ms < vigil::test::latency_bound_ms(200.0));
  CHECK(r.finished_at);
  CHECK(service.get(running.id)->status == PlanStatus::kCancelled);
  CHECK_FALSE(service.result(running.id));
  CHECK(service.metrics().running == 0);
  CHECK(service.metrics().cancelled == 2);

  // Finished and unknown plans.
  CHECK(cancel_as<AlreadyFinished>(service, running.id).status == PlanStatus::kCancelled);
  CHECK(std::holds_alternative<PlanNotFound>(service.cancel("ffffffffffffffffffffffffffffffff")));

  // The pool is free again: the next plan runs to the end, and a succeeded plan cannot be cancelled.
  const PlanRecord next = accept(service, small_request());
  CHECK(wait_finished(service, next.id).status == PlanStatus::kSucceeded);
  CHECK(cancel_as<AlreadyFinished>(service, next.id).status == PlanStatus::kSucceeded);
  CHECK(service.result(next.id));
}

TEST_CASE("plan service: watches fire on progress and completion, throttled, and never after their handle",
          "[server][plans]") {
  PlanServiceOptions o = options(1);
  o.progress_interval = 50ms;
  PlanService service(o);

  SECTION("progress and completion") {
    const auto t0 = Clock::now();
    const PlanRecord submitted = accept(service, long_request());
    std::vector<PlanRecord> seen{submitted};
    while (!vigil::server::is_finished(seen.back().status)) {
      auto next = next_version(service, submitted.id, seen.back().version);
      REQUIRE(next);   // fired
      REQUIRE(*next);  // the plan is known
      CHECK((*next)->version > seen.back().version);
      seen.push_back(**next);
    }
    const double elapsed_s = ms_since(t0) / 1000.0;
    CHECK(seen.back().status == PlanStatus::kSucceeded);
    int progress = 0;
    for (const PlanRecord& r : seen)
      if (r.status == PlanStatus::kRunning && r.workers_done == 0 && r.workers[0].iteration > 0) ++progress;
    INFO(seen.size() << " versions seen in " << elapsed_s << " s, " << progress << " with progress");
    CHECK(progress >= 3);
    // At most one progress version per 50 ms, besides submitted, started and finished.
    CHECK(seen.back().version <= static_cast<std::uint64_t>(elapsed_s / 0.05) + 4);
    const double objective = *seen.back().workers[0].objective;
    CHECK(std::isfinite(objective));

    // Already newer: at once. Seen the final version of a finished plan: never.
    auto old = next_version(service, submitted.id, 0, 2s);
    REQUIRE(old);
    REQUIRE(*old);
    CHECK((*old)->status == PlanStatus::kSucceeded);
    CHECK_FALSE(next_version(service, submitted.id, seen.back().version, 50ms));
  }

  SECTION("unknown plan") {
    auto r = next_version(service, "00000000000000000000000000000000", 0, 2s);
    REQUIRE(r);
    CHECK_FALSE(*r);
  }

  SECTION("a destroyed handle never fires") {
    // A plan kept queued behind a running one, so that its version stays put while watched.
    const PlanRecord blocker = accept(service, long_request());
    wait_until(service, blocker.id, iterating);
    const PlanRecord submitted = accept(service, small_request());
    std::atomic<int> calls{0};
    {
      auto handle = service.watch(submitted.id, submitted.version, [&](std::optional<PlanRecord>) { ++calls; });
    }
    // Racing destruction against delivery: the callback may run before reset() returns, never after.
    std::atomic<int> late{0}, early{0};
    for (int i = 0; i < 300; ++i) {
      auto alive = std::make_shared<std::atomic<bool>>(true);
      auto handle = service.watch(submitted.id, 0, [alive, &late, &early](std::optional<PlanRecord>) {
        if (!alive->load()) ++late;
        ++early;
        std::this_thread::sleep_for(std::chrono::microseconds(50));
        if (!alive->load()) ++late;
      });
      if (i % 2) std::this_thread::yield();
      handle.reset();
      alive->store(false);
    }
    cancel_as<Cancelled>(service, blocker.id);
    CHECK(wait_finished(service, submitted.id).status == PlanStatus::kSucceeded);
    std::this_thread::sleep_for(20ms);
    CHECK(calls == 0);
    CHECK(late == 0);
    INFO(early << " of 300 racing watches fired before their handle was destroyed");
    SUCCEED();
  }
}

TEST_CASE("plan service: listing is newest first, filtered and paginated by cursor", "[server][plans]") {
  PlanService service(options(1, 64));
  const PlanRecord blocker = accept(service, long_request());
  wait_until(service, blocker.id, iterating);
  std::vector<std::string> ids{blocker.id};  // oldest first
  for (int i = 0; i < 5; ++i) {
    ids.push_back(accept(service, small_request(std::string("n").append(std::to_string(i)))).id);
    std::this_thread::sleep_for(1ms);
  }
  cancel_as<Cancelled>(service, ids[2]);
  cancel_as<Cancelled>(service, ids[4]);

  // Pages of two, newest first, until next_cursor is absent.
  std::vector<std::string> listed;
  std::optional<vigil::server::PlanKey> after;
  int pages = 0;
  for (;;) {
    const auto page = service.list(std::nullopt, 2, after, std::nullopt);
    ++pages;
    CHECK(page.items.size() <= 2);
    for (const PlanRecord& r : page.items) listed.push_back(r.id);
    if (!page.next_cursor) break;
    after = vigil::server::decode_cursor(*page.next_cursor);
    REQUIRE(after);
    REQUIRE(pages < 10);
  }
  CHECK(pages == 3);
  std::vector<std::string> newest_first(ids.rbegin(), ids.rend());
  CHECK(listed == newest_first);

  const auto cancelled = service.list(PlanStatus::kCancelled, 100, std::nullopt, std::nullopt);
  REQUIRE(cancelled.items.size() == 2);
  CHECK(cancelled.items[0].id == ids[4]);
  CHECK(cancelled.items[1].id == ids[2]);
  CHECK_FALSE(cancelled.next_cursor);
  const auto queued = service.list(PlanStatus::kQueued, 1, std::nullopt, std::nullopt);
  REQUIRE(queued.items.size() == 1);
  CHECK(queued.items[0].id == ids[5]);
  REQUIRE(queued.next_cursor);
  const auto queued2 =
      service.list(PlanStatus::kQueued, 10, vigil::server::decode_cursor(*queued.next_cursor), std::nullopt);
  REQUIRE(queued2.items.size() == 2);
  CHECK(queued2.items[0].id == ids[3]);
  CHECK(queued2.items[1].id == ids[1]);
  CHECK(service.list(PlanStatus::kRunning, 10, std::nullopt, std::nullopt).items.size() == 1);
  CHECK(service.list(PlanStatus::kSucceeded, 10, std::nullopt, std::nullopt).items.empty());
  service.stop(2s);
}

TEST_CASE("plan service: the workers of one roster are planned in parallel", "[server][plans]") {
  PlanServiceOptions o = options(2);
  o.progress_interval = 5ms;
  PlanService service(o);
  const json request = plan_request({worker("a", 10), worker("b", 10, 24.4)}, 11);
  const PlanRecord submitted = accept(service, request);
  bool both_iterating = false;
  for (PlanRecord r = submitted; !vigil::server::is_finished(r.status);) {
    auto next = next_version(service, submitted.id, r.version);
    REQUIRE(next);
    REQUIRE(*next);
    r = **next;
    if (r.status == PlanStatus::kRunning && r.workers[0].iteration > 0 && !r.workers[0].done &&
        r.workers[1].iteration > 0 && !r.workers[1].done)
      both_iterating = true;
  }
  CHECK(both_iterating);
  const PlanRecord done = *service.get(submitted.id);
  REQUIRE(done.status == PlanStatus::kSucceeded);
  CHECK(done.workers_done == 2);
  const std::optional<json> result = service.result(submitted.id);
  REQUIRE(result);
  REQUIRE(result->at("workers").size() == 2);
  CHECK(result->at("workers")[0]["id"] == "a");
  CHECK(result->at("workers")[1]["id"] == "b");
  CHECK(without_timings(*result) == without_timings(vigil::api::run_optimization(request)));
}

TEST_CASE("plan service: stop() cancels everything promptly and refuses new plans", "[server][plans]") {
  std::unique_ptr<PlanService::Watch> outliving;  // destroyed after the service
  PlanService service(options(1));
  const PlanRecord running = accept(service, long_request());
  const PlanRecord queued = accept(service, small_request());
  wait_until(service, running.id, iterating);
  outliving = service.watch(queued.id, 1000, [](std::optional<PlanRecord>) {});

  const auto t0 = Clock::now();
  service.stop(10s);
  const double stop_ms = ms_since(t0);
  INFO("stop took " << stop_ms << " ms");
  CHECK(stop_ms < vigil::test::latency_bound_ms(500.0));
  CHECK_FALSE(service.ready());
  CHECK(service.get(running.id)->status == PlanStatus::kCancelled);
  CHECK(service.get(queued.id)->status == PlanStatus::kCancelled);
  CHECK(service.metrics().running == 0);
  CHECK(service.metrics().queue_depth == 0);
  CHECK(service.metrics().cancelled == 2);
  CHECK(std::holds_alternative<vigil::server::ServiceUnavailable>(
      service.submit(small_request(), std::nullopt, std::nullopt)));
  service.stop();  // idempotent
  // Watches still answer after stop().
  auto final_record = next_version(service, running.id, 0, 2s);
  REQUIRE(final_record);
  REQUIRE(*final_record);
  CHECK((*final_record)->status == PlanStatus::kCancelled);
}

namespace {

// A store that claims to survive restarts: the service's restart behavior without a database file.
struct DurableMemoryStore : InMemoryPlanStore {
  bool durable() const override { return true; }
};

}  // namespace

TEST_CASE("plan service: on a durable store, interrupted plans stay queued and a new service plans them",
          "[server][plans]") {
  auto store = std::make_shared<DurableMemoryStore>();
  PlanServiceOptions o = options(1);
  o.store = store;
  o.progress_interval = 5ms;
  std::string interrupted, waiting;
  {
    PlanService first(o);
    interrupted = accept(first, small_request("first")).id;
    waiting = accept(first, small_request("second")).id;
    wait_until(first, interrupted, iterating);
    first.stop(5s);
    CHECK(first.get(interrupted)->status == PlanStatus::kQueued);
    CHECK(first.get(waiting)->status == PlanStatus::kQueued);
    CHECK_FALSE(first.get(interrupted)->started_at);
    CHECK(first.get(interrupted)->workers[0].iteration == 0);
  }
  CHECK(store->counts().queued_plans == 2);
  CHECK(store->counts().queued_tasks == 2);
  PlanService second(o);
  CHECK(wait_finished(second, interrupted).status == PlanStatus::kSucceeded);
  CHECK(wait_finished(second, waiting).status == PlanStatus::kSucceeded);
  CHECK(second.result(interrupted)->at("workers")[0]["id"] == "first");
  const auto counts = store->counts();
  CHECK(counts.queued_plans + counts.running_plans + counts.queued_tasks + counts.running_tasks == 0);
}

namespace {

// Options for services sharing one store as replicas: short polls so that each notices the
// other's work promptly.
PlanServiceOptions replica_options(const std::shared_ptr<InMemoryPlanStore>& store, int threads) {
  PlanServiceOptions o = options(threads);
  o.store = store;
  o.poll_interval = 100ms;
  return o;
}

}  // namespace

TEST_CASE("plan service: two services sharing one store act as replicas", "[server][plans][replicas]") {
  auto store = std::make_shared<InMemoryPlanStore>();

  SECTION("a roster's workers spread over both") {
    PlanService a(replica_options(store, 2));
    PlanService b(replica_options(store, 2));
    const json request =
        plan_request({worker("a", 29), worker("b", 29, 24.4), worker("c", 29, 24.0), worker("d", 29, 24.6)}, 30);
    const PlanRecord submitted = accept(a, request);
    // Four workers on four threads of two cores: slow under the sanitizers on a loaded machine.
    const PlanRecord done = wait_finished(b, submitted.id, 120s);
    REQUIRE(done.status == PlanStatus::kSucceeded);
    CHECK(done.workers_done == 4);
    INFO("optimizer seconds: a " << a.metrics().optimizer_seconds << ", b " << b.metrics().optimizer_seconds);
    CHECK(a.metrics().optimizer_seconds > 0.0);
    CHECK(b.metrics().optimizer_seconds > 0.0);
    CHECK(a.metrics().succeeded + b.metrics().succeeded == 1);
    const std::optional<json> result = b.result(submitted.id);
    REQUIRE(result);
    CHECK(*result == *a.result(submitted.id));
    CHECK(without_timings(*result) == without_timings(vigil::api::run_optimization(request)));
  }

  SECTION("a watch on one sees the other's progress, and a cancel on one stops the other's task") {
    PlanService a(replica_options(store, 1));
    const PlanRecord submitted = accept(a, long_request());
    const PlanRecord started = wait_until(a, submitted.id, iterating);
    PlanService b(replica_options(store, 1));  // after the claim: the task runs on a

    auto next = next_version(b, submitted.id, started.version, 3s);
    REQUIRE(next);
    REQUIRE(*next);
    CHECK((*next)->version > started.version);
    CHECK((*next)->workers[0].iteration >= started.workers[0].iteration);

    const double cpu_before = a.metrics().optimizer_seconds;
    const auto t0 = Clock::now();
    CHECK(cancel_as<Cancelled>(b, submitted.id).status == PlanStatus::kCancelled);
    while (a.metrics().optimizer_seconds == cpu_before && ms_since(t0) < 5000.0) std::this_thread::sleep_for(2ms);
    const double stopped_ms = ms_since(t0);
    INFO("the task on a stopped " << stopped_ms << " ms after the cancel on b");
    CHECK(stopped_ms < vigil::test::latency_bound_ms(1000.0));
    CHECK(a.get(submitted.id)->status == PlanStatus::kCancelled);
    CHECK_FALSE(a.result(submitted.id));
    CHECK(b.metrics().cancelled == 1);
  }
}

TEST_CASE("plan service: a task whose process died is rescued after its lease and planned", "[server][plans]") {
  auto store = std::make_shared<InMemoryPlanStore>();
  PlanServiceOptions o = options(1);
  o.store = store;
  o.lease = 300ms;
  o.heartbeat = 100ms;
  o.retry_backoff = 10ms;
  o.rescue_interval = 100ms;
  o.poll_interval = 100ms;
  // A plan claimed by a process that then vanished (no heartbeats), inserted as a service would.
  vigil::server::PlanRecord r;
  r.id = "0123456789abcdef0123456789abcdef";
  r.workers_total = 1;
  r.workers = {{"nurse-1", 0, std::nullopt, false}};
  r.created_at = 1772438400.0;
  r.version = 1;
  store->insert(r, small_request(), std::nullopt);
  REQUIRE(store->claim({"gone:1:0", 300ms}));
  PlanService service(o);
  const PlanRecord done = wait_finished(service, r.id);
  CHECK(done.status == PlanStatus::kSucceeded);
  CHECK(service.result(r.id)->at("workers")[0]["id"] == "nurse-1");
  CHECK(service.metrics().succeeded == 1);
}

TEST_CASE("plan service: while the store is down, plans are refused and reads throw; then all resumes",
          "[server][plans]") {
  auto store = std::make_shared<vigil::test::SwitchableStore>();
  PlanServiceOptions o = options(1);
  o.store = store;
  o.poll_interval = 50ms;
  PlanService service(o);
  REQUIRE(service.ready());
  const PlanRecord accepted = accept(service, long_request());
  wait_until(service, accepted.id, iterating);

  store->down = true;
  CHECK_FALSE(service.ready());
  CHECK_FALSE(service.store_available());
  const auto refused = service.submit(small_request(), std::nullopt, std::nullopt);
  REQUIRE(std::holds_alternative<vigil::server::StoreDown>(refused));
  CHECK(std::get<vigil::server::StoreDown>(refused).retry_after == vigil::server::kStoreRetryAfter);
  CHECK(std::holds_alternative<vigil::server::StoreDown>(service.submit(small_request(), "key", std::nullopt)));
  CHECK_THROWS_AS(service.get(accepted.id), vigil::server::StoreUnavailable);
  CHECK_THROWS_AS(service.result(accepted.id), vigil::server::StoreUnavailable);
  CHECK(service.metrics().queue_depth == 0);  // unknown, not an exception
  std::this_thread::sleep_for(1500ms);        // the running plan's writes fail meanwhile

  store->down = false;
  CHECK(service.ready());
  CHECK(wait_finished(service, accepted.id).status == PlanStatus::kSucceeded);
  CHECK(service.result(accepted.id));
  const PlanRecord after = accept(service, small_request());
  CHECK(wait_finished(service, after.id).status == PlanStatus::kSucceeded);
  CHECK(service.list(std::nullopt, 10, std::nullopt, std::nullopt).items.size() == 2);
}

TEST_CASE("optimize in steps: prepare, plan each worker, assemble, an abandoned run throws",
          "[server][plans][optimize]") {
  using vigil::api::assemble_plan;
  using vigil::api::plan_worker;
  using vigil::api::prepare_optimization;
  const vigil::api::PreparedPlan prepared = prepare_optimization(small_request("solo"));
  REQUIRE(prepared.worker_count() == 1);
  CHECK(prepared.worker_id(0) == "solo");
  CHECK_THROWS_AS(plan_worker(prepared, 1), std::out_of_range);
  CHECK_THROWS_AS(assemble_plan(prepared, {}), std::invalid_argument);
  CHECK_THROWS_AS(prepare_optimization(json{{"workers", json::array()}}), vigil::api::InvalidRequest);

  std::atomic<bool> cancel{true};
  vigil::api::WorkerHooks hooks;
  hooks.cancel = &cancel;
  hooks.abandon_on_cancel = true;
  CHECK_THROWS_AS(plan_worker(prepared, 0, &hooks), vigil::api::PlanCancelled);
  // Without abandon_on_cancel a cancelled run still returns a complete plan, saying so.
  hooks.abandon_on_cancel = false;
  const json cancelled = plan_worker(prepared, 0, &hooks);
  CHECK(cancelled["optimizer"]["termination"] == "cancelled");
  CHECK(cancelled["light"].size() >= 1);
}

namespace {

// The single error of an InvalidRequest that `submit` throws, as "pointer: detail".
template <typename Submit>
std::string refusal_of(Submit submit) {
  try {
    submit();
  } catch (const vigil::api::InvalidRequest& e) {
    REQUIRE(e.errors().size() == 1);
    return e.errors()[0].pointer + ": " + e.errors()[0].detail;
  }
  FAIL("the request was accepted");
  return "";
}

json with_callback(json request, const std::string& url) {
  request["callback"] = {{"url", url}};
  return request;
}

}  // namespace

TEST_CASE("plan service: a callback is refused without a sender, and where the sender refuses it",
          "[server][plans][webhook]") {
  PlanService off(options(1));
  const json request = with_callback(small_request(), "https://hooks.example.com/vigil");
  CHECK(refusal_of([&] { off.submit(request, std::nullopt, std::nullopt); }) ==
        "/callback/url: webhooks are not enabled on this server");
  CHECK(refusal_of([&] { off.submit(small_request(), std::nullopt, std::nullopt, "https://hooks.example.com/k"); }) ==
        "/callback/url: webhooks are not enabled on this server");
  CHECK(refusal_of([&] { off.submit(with_callback(small_request(), "ftp://x/"), std::nullopt, std::nullopt); }) ==
        "/callback/url: must be an absolute http:// or https:// URL with a host");

  PlanServiceOptions o = options(1);
  o.webhook_sender = std::make_shared<vigil::test::ScriptedWebhookSender>(
      std::vector<vigil::server::DeliveryResult>{vigil::test::delivered()}, "10.0.0.1 is a private address");
  PlanService refusing(o);
  CHECK(refusal_of([&] { refusing.submit(request, std::nullopt, std::nullopt); }) ==
        "/callback/url: 10.0.0.1 is a private address");
  CHECK(refusing.list(std::nullopt, 100, std::nullopt, std::nullopt).items.empty());
}

TEST_CASE("plan service: a finished plan's webhook is delivered and shown in its status", "[server][plans][webhook]") {
  PlanServiceOptions o = options(1);
  auto sender = std::make_shared<vigil::test::ScriptedWebhookSender>(
      std::vector<vigil::server::DeliveryResult>{vigil::test::delivered(204)});
  o.webhook_sender = sender;
  o.webhook_delivery.poll_interval = 50ms;
  PlanService service(o);
  const json request = with_callback(small_request(), "https://hooks.example.com/vigil");
  auto outcome =
      service.submit(request, std::string("key-1"), std::nullopt, std::nullopt, "0af7651916cd43dd8448eb211c80319c");
  REQUIRE(std::holds_alternative<Submitted>(outcome));
  const PlanRecord submitted = std::get<Submitted>(outcome).record;
  REQUIRE(submitted.callback);
  CHECK(vigil::server::status_document(submitted).at("callback") == json{{"url", "https://hooks.example.com/vigil"},
                                                                         {"state", "pending"},
                                                                         {"attempts", 0},
                                                                         {"last_status", nullptr},
                                                                         {"last_error", nullptr},
                                                                         {"next_attempt_at", nullptr}});
  // The same request and key replay the plan.
  auto replay = service.submit(request, std::string("key-1"), std::nullopt);
  REQUIRE(std::holds_alternative<Submitted>(replay));
  CHECK(std::get<Submitted>(replay).replayed);

  const auto sent = sender->wait_for(1, 30s);
  REQUIRE(sent.size() == 1);
  CHECK(sent[0].message.webhook_id == "msg_" + submitted.id);
  CHECK(sent[0].message.trace_id == "0af7651916cd43dd8448eb211c80319c");
  const json event = json::parse(sent[0].message.body);
  CHECK(event.at("type") == "plan.succeeded");
  CHECK(event.at("data").at("result_url") == "/v1/plans/" + submitted.id + "/result");
  const PlanRecord delivered = wait_until(service, submitted.id, [](const PlanRecord& r) {
    return r.callback && r.callback->state == vigil::server::PlanCallback::State::kDelivered;
  });
  const json block = vigil::server::status_document(delivered).at("callback");
  CHECK(block.at("attempts") == 1);
  CHECK(block.at("last_status") == 204);
  CHECK(block.at("next_attempt_at") == nullptr);
}

TEST_CASE("plan service: the API key's default callback serves plans without one", "[server][plans][webhook]") {
  PlanServiceOptions o = options(1);
  o.webhook_sender = std::make_shared<vigil::test::ScriptedWebhookSender>(
      std::vector<vigil::server::DeliveryResult>{vigil::test::delivered()});
  PlanService service(o);
  auto by_default = service.submit(small_request(), std::nullopt, std::nullopt, "https://keys.example.com/hook");
  REQUIRE(std::holds_alternative<Submitted>(by_default));
  CHECK(std::get<Submitted>(by_default).record.callback->url == "https://keys.example.com/hook");
  auto own = service.submit(with_callback(small_request(), "https://own.example.com/"), std::nullopt, std::nullopt,
                            "https://keys.example.com/hook");
  REQUIRE(std::holds_alternative<Submitted>(own));
  CHECK(std::get<Submitted>(own).record.callback->url == "https://own.example.com/");
  CHECK_FALSE(std::get<Submitted>(service.submit(small_request(), std::nullopt, std::nullopt)).record.callback);
}

namespace {

// A store whose available() is its last contact's outcome, as PostgreSQL's is, and which nothing
// but probe() contacts: readiness can only follow it through the service's probes.
struct LastContactStore : vigil::server::InMemoryPlanStore {
  std::atomic<bool> database_up{true};
  std::atomic<bool> last_contact{true};
  bool available() const override { return last_contact; }
  bool probe() override {
    last_contact = database_up.load();
    return last_contact;
  }
};

template <typename Done>
bool within(std::chrono::milliseconds limit, Done done) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!done() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  return done();
}

}  // namespace

TEST_CASE("plan service: readiness follows the store within a second while nothing else contacts it",
          "[server][plans]") {
  auto store = std::make_shared<LastContactStore>();
  vigil::server::PlanServiceOptions options;
  options.threads = 1;
  options.store = store;
  vigil::server::PlanService service(options);
  REQUIRE(within(std::chrono::seconds(1), [&] { return service.ready(); }));
  store->database_up = false;
  CHECK(within(std::chrono::seconds(1), [&] { return !service.ready(); }));
  CHECK_FALSE(service.store_available());
  store->database_up = true;
  CHECK(within(std::chrono::seconds(1), [&] { return service.ready(); }));
}
