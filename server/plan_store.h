// Where plan records, their requests and results live: the seam between the plan service (queue,
// threads, cancellation, watches) and persistence. PlanService writes every change of a record
// through to its store and answers get/result/list from it.
//
// The contract every store keeps (tests/server/plan_store_contract_test.cpp checks it for each):
// - Writes. insert() of a new plan, then update()s of its unfinished versions, then one finish().
//   A read that starts after a write has returned sees it (or, for a durable store, a restarted
//   process does: a durable store has committed the write when the call returns). update() and
//   finish() of an unknown id are ignored; insert() of a known id, or with an Idempotency-Key the
//   owner already used, throws.
// - Reads return the last version written. get() and result() of an unknown id, and result() of a
//   plan finished without one, are nullopt.
// - Order. list() is newest first by PlanKey (created_at in whole microseconds, then id); a page
//   holds the `limit` records after `after` that pass the filters, next_cursor set exactly when
//   more follow. unfinished() is oldest first.
// - Restarts. For a durable store, unfinished() after a restart returns every queued or running
//   plan with its request: what PlanService re-queues. A store that is not durable starts empty.
// - Idempotency keys are unique per owner (an ownerless plan's key is scoped to ownerless plans)
//   and are found as long as their plan is stored.
// - Retention. Unfinished plans are never removed. Finished ones may be: InMemoryPlanStore keeps
//   the `retained_plans` most recently finished, SqlitePlanStore those finished within its
//   retention.
//
// Thread-safety: every member function may be called from any thread. PlanService serializes its
// writes for one plan and calls them with its own lock held, so they should be quick; reads come
// from the HTTP threads concurrently with writes.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/plan_service.h"

namespace vigil::server {

struct StoredPlan {
  PlanRecord record;
  nlohmann::json request;  // as submitted (validated)
};

class PlanStore {
 public:
  virtual ~PlanStore() = default;

  // Whether records survive a restart. A durable store's unfinished plans are re-queued when a
  // PlanService starts on it, and PlanService::stop() leaves interrupted plans queued in it instead
  // of recording them as cancelled.
  virtual bool durable() const = 0;

  // A newly accepted plan (status queued, owned by record.owner), with the Idempotency-Key it was
  // submitted with, if any.
  virtual void insert(const PlanRecord& record, const nlohmann::json& request,
                      const std::optional<std::string>& idempotency_key) = 0;
  // A new version of a known, unfinished record (started, progress, re-queued). Called at most
  // about ten times a second per running plan.
  virtual void update(const PlanRecord& record) = 0;
  // The final version of a record (succeeded, failed or cancelled) and, when succeeded, its result.
  virtual void finish(const PlanRecord& record, std::optional<nlohmann::json> result) = 0;

  virtual std::optional<PlanRecord> get(const std::string& id) const = 0;
  virtual std::optional<nlohmann::json> result(const std::string& id) const = 0;
  // Newest first, optionally only those with `status` and those `viewer` may see (visible_to); at
  // most `limit` records older than `after` (the last record of the previous page), with
  // next_cursor set when more follow.
  virtual PlanPage list(std::optional<PlanStatus> status, std::size_t limit, const std::optional<PlanKey>& after,
                        const Owner& viewer) const = 0;
  // Queued and running plans with their requests, oldest first: what a restart must plan again.
  virtual std::vector<StoredPlan> unfinished() const = 0;
  // The stored plan `owner` submitted with this Idempotency-Key, if any.
  virtual std::optional<StoredPlan> find_by_idempotency_key(const Owner& owner, const std::string& key) const = 0;
};

// Records in memory: not durable. Keeps at most `retained_plans` finished plans, evicting the
// earliest finished first; unfinished plans are never evicted.
class InMemoryPlanStore : public PlanStore {
 public:
  explicit InMemoryPlanStore(std::size_t retained_plans = 10000) : retained_(retained_plans) {}

  bool durable() const override { return false; }
  void insert(const PlanRecord& record, const nlohmann::json& request,
              const std::optional<std::string>& idempotency_key) override;
  void update(const PlanRecord& record) override;
  void finish(const PlanRecord& record, std::optional<nlohmann::json> result) override;
  std::optional<PlanRecord> get(const std::string& id) const override;
  std::optional<nlohmann::json> result(const std::string& id) const override;
  PlanPage list(std::optional<PlanStatus> status, std::size_t limit, const std::optional<PlanKey>& after,
                const Owner& viewer) const override;
  std::vector<StoredPlan> unfinished() const override;
  std::optional<StoredPlan> find_by_idempotency_key(const Owner& owner, const std::string& key) const override;

  std::size_t size() const;

 private:
  struct Entry {
    PlanRecord record;
    nlohmann::json request;
    std::optional<nlohmann::json> result;
    std::optional<std::string> idempotency_key;
  };
  mutable std::mutex mutex_;
  std::size_t retained_;
  std::unordered_map<std::string, Entry> plans_;
  std::set<PlanKey, std::greater<>> order_;  // newest first
  std::deque<std::string> finished_;                      // in finishing order, for eviction
  std::map<std::pair<Owner, std::string>, std::string> by_key_;  // (owner, Idempotency-Key) -> id
};

}  // namespace vigil::server
