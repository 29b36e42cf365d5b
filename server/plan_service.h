// The asynchronous plan jobs behind POST /v1/plans: validation, a bounded queue, a thread pool of
// CPU workers (never the HTTP I/O threads), progress, cancellation, and change notifications for
// long-polling and Server-Sent Events. No HTTP and no Beast here: the HTTP layer (server/http_*.cpp)
// calls this interface and turns its answers into responses.
//
// Thread-safety: every member function may be called from any thread at any time.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/problem.h"

namespace vigil::server {

class PlanStore;  // server/plan_store.h

enum class PlanStatus { kQueued, kRunning, kSucceeded, kFailed, kCancelled };

// "queued", "running", ...; parse_plan_status returns nullopt for anything else.
const char* to_string(PlanStatus status);
std::optional<PlanStatus> parse_plan_status(const std::string& text);
inline bool is_finished(PlanStatus s) {
  return s == PlanStatus::kSucceeded || s == PlanStatus::kFailed || s == PlanStatus::kCancelled;
}

struct WorkerProgress {
  std::string id;
  int iteration = 0;
  std::optional<double> objective;  // best so far; none before the first iteration
  bool done = false;
};

// What GET /v1/plans/{id} shows. Times are Unix seconds (fractional).
struct PlanRecord {
  std::string id;                  // 128 random bits, 32 lowercase hex digits
  PlanStatus status = PlanStatus::kQueued;
  int workers_done = 0;
  int workers_total = 0;
  std::vector<WorkerProgress> workers;
  double created_at = 0.0;
  std::optional<double> started_at, finished_at;
  std::optional<nlohmann::json> error;  // an RFC 9457 problem document when failed
  std::uint64_t version = 0;            // increases with every change of the record
};

// The status document: {id, status, progress: {workers_done, workers_total, workers: [{id,
// iteration, objective}]}, created_at, started_at, finished_at, error?} with ISO-8601 UTC times.
nlohmann::json status_document(const PlanRecord& record);

struct PlanServiceOptions {
  // CPU threads that run plans; the workers of one roster are planned in parallel on them.
  int threads = 2;
  // Plans accepted but not yet started. When full, submit() throws QueueFull (HTTP 503).
  std::size_t queue_limit = 64;
  // Finished plans kept in memory (oldest evicted first; issue 5 makes this durable).
  std::size_t retained_plans = 10000;
  // Progress (optimizer iterations) bumps a record's version at most once per interval; status
  // changes and finished workers always do.
  std::chrono::milliseconds progress_interval{100};
  // How long cancel() waits for a running plan's optimizers to return so that the record it hands
  // back already says "cancelled" (they poll between iterations: normally a few milliseconds).
  std::chrono::milliseconds cancel_wait{200};
  // Where records, requests and results live. Null: an in-memory store keeping retained_plans
  // finished plans. A durable store (PlanStore::durable()) makes the service re-queue the plans it
  // finds unfinished when it starts, and stop() leave running plans queued instead of cancelling them.
  std::shared_ptr<PlanStore> store;
};

// submit() on a full queue. `retry_after` is a hint for the Retry-After header.
struct QueueFull : std::runtime_error {
  explicit QueueFull(std::chrono::seconds retry_after)
      : std::runtime_error("the plan queue is full"), retry_after(retry_after) {}
  std::chrono::seconds retry_after;
};

// submit() after stop() (HTTP 503): the service is shutting down.
struct ServiceUnavailable : api::ProblemError {
  ServiceUnavailable();
};

// submit() with an Idempotency-Key already used for a different request (HTTP 422).
struct IdempotencyKeyReused : api::ProblemError {
  explicit IdempotencyKeyReused(const std::string& plan_id);
};

enum class CancelResult { kCancelled, kAlreadyFinished, kNotFound };

struct PlanPage {
  std::vector<PlanRecord> items;   // newest first
  std::optional<std::string> next_cursor;
};

// Counters for GET /metrics.
struct PlanServiceMetrics {
  std::size_t queue_depth = 0;
  std::size_t running = 0;
  std::uint64_t succeeded = 0, failed = 0, cancelled = 0;
  double optimizer_seconds = 0.0;  // total CPU time spent in optimization
};

class PlanService {
 public:
  explicit PlanService(const PlanServiceOptions& options);
  ~PlanService();  // stop(): running plans are cancelled, threads joined
  PlanService(const PlanService&) = delete;
  PlanService& operator=(const PlanService&) = delete;

  // Validates the plan request (throws api::ProblemError: InvalidRequest 422 naming each field)
  // and queues it. Throws QueueFull when the queue holds queue_limit plans, ServiceUnavailable
  // after stop(). Invalid or refused requests leave no record.
  //
  // With an idempotency_key (the Idempotency-Key header): when a stored plan was submitted with the
  // same key and an equal request, that plan's current record is returned (and *replayed set)
  // instead of queueing another; with a different request, throws IdempotencyKeyReused (422).
  // Keys live as long as their plans (in a durable store, across restarts).
  // `owner` (the API key's name, "" without keys) is stored with the plan; keys are per owner.
  PlanRecord submit(const nlohmann::json& request, const std::optional<std::string>& idempotency_key = std::nullopt,
                    bool* replayed = nullptr, const std::string& owner = "");
  // The owner a plan was submitted by; nullopt for an unknown plan.
  std::optional<std::string> owner(const std::string& id) const;

  std::optional<PlanRecord> get(const std::string& id) const;
  // The plan JSON (api::run_optimization's document) of a succeeded plan; nullopt otherwise.
  std::optional<nlohmann::json> result(const std::string& id) const;
  // A queued plan is cancelled at once; a running one stops between optimizer iterations (well
  // within 200 ms) and is recorded as cancelled; `record` receives the updated record. For a
  // running plan cancel() blocks until its optimizers have returned, at most cancel_wait (normally
  // a few ms); should they take longer, `record` still says "running" and the "cancelled" record
  // follows (watch it). kAlreadyFinished fills `record` with the finished record.
  CancelResult cancel(const std::string& id, PlanRecord* record);
  // limit in 1..1000 (clamped); cursor "" for the first page, else a previous page's next_cursor
  // (opaque; next_cursor is absent on the last page). Throws std::invalid_argument for a
  // malformed cursor.
  // With `owner`, only the plans that owner submitted.
  PlanPage list(std::optional<PlanStatus> status, std::size_t limit, const std::string& cursor,
                const std::optional<std::string>& owner = std::nullopt) const;

  // Calls `notify` once, from some internal thread, as soon as the record's version is greater
  // than `seen_version` (at once if it already is), or with nullopt if the plan is unknown. The
  // returned handle cancels the watch when destroyed (use it when a long-poll times out or an SSE
  // client disconnects). `notify` must be quick and must not call back into the service
  // synchronously (post to your own executor instead). After the handle's destructor returns,
  // `notify` never runs (the destructor waits for a call in progress, so do not destroy the handle
  // while holding a lock that `notify` takes; destroying it inside `notify` is fine). A watch on a
  // finished plan whose version was seen never fires. Handles may outlive the service.
  class Watch {
   public:
    virtual ~Watch() = default;
  };
  std::unique_ptr<Watch> watch(const std::string& id, std::uint64_t seen_version,
                               std::function<void(std::optional<PlanRecord>)> notify);

  PlanServiceMetrics metrics() const;
  bool ready() const;  // threads are up and the service accepts plans

  // Stops accepting plans; cancels queued and running ones and joins the threads, waiting at most
  // `grace` for running optimizations to reach their next iteration (a thread still busy after
  // that is detached, never blocking the caller longer). Idempotent. Watches keep working: the
  // final "cancelled" records are delivered.
  void stop(std::chrono::milliseconds grace = std::chrono::seconds(10));

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vigil::server
