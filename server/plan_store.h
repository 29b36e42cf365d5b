// Where plan records, their requests and results live: the seam between the plan service (queue,
// threads, cancellation, watches) and persistence. PlanService writes every change of a record
// through to its store and answers get/result/list from it, so a durable store (SQLite, issue 5)
// or a networked one replaces InMemoryPlanStore without touching the service's callers.
//
// Thread-safety: every member function may be called from any thread. PlanService serializes its
// writes for one plan (insert, then updates, then finish) and calls them with its own lock held, so
// they should be quick; reads come from the HTTP threads concurrently with writes.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/plan_service.h"

namespace vigil::server {

// The order of list(): newest first by (created_at in whole microseconds, id).
struct PlanKey {
  std::int64_t created_us = 0;
  std::string id;
  friend auto operator<=>(const PlanKey&, const PlanKey&) = default;
};
PlanKey plan_key(const PlanRecord& record);
// next_cursor of a page ending with `last`: 16 hex digits of created_us, then the id.
std::string encode_cursor(const PlanKey& last);
// Throws std::invalid_argument for anything encode_cursor cannot have produced.
PlanKey decode_cursor(const std::string& cursor);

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

  // A newly accepted plan (status queued), with the Idempotency-Key it was submitted with, if any
  // (unique among one owner's stored plans), and its owner (the API key's name; "" without keys).
  virtual void insert(const PlanRecord& record, const nlohmann::json& request,
                      const std::optional<std::string>& idempotency_key = std::nullopt,
                      const std::string& owner = "") = 0;
  // A new version of a known, unfinished record (started, progress, re-queued). Called at most
  // about ten times a second per running plan.
  virtual void update(const PlanRecord& record) = 0;
  // The final version of a record (succeeded, failed or cancelled) and, when succeeded, its result.
  virtual void finish(const PlanRecord& record, std::optional<nlohmann::json> result) = 0;

  virtual std::optional<PlanRecord> get(const std::string& id) const = 0;
  virtual std::optional<nlohmann::json> result(const std::string& id) const = 0;
  // Newest first, optionally only those with `status`; at most `limit` records older than `after`
  // (the last record of the previous page), with next_cursor set when more follow.
  // With `owner`, only that owner's plans.
  virtual PlanPage list(std::optional<PlanStatus> status, std::size_t limit, const std::optional<PlanKey>& after,
                        const std::optional<std::string>& owner = std::nullopt) const = 0;
  // Queued and running plans with their requests, oldest first: what a restart must plan again.
  virtual std::vector<StoredPlan> unfinished() const = 0;
  // The stored plan `owner` submitted with this Idempotency-Key, if any.
  virtual std::optional<StoredPlan> find_by_idempotency_key(const std::string& owner,
                                                            const std::string& key) const = 0;
  // The owner a plan was inserted with; nullopt for an unknown plan.
  virtual std::optional<std::string> owner(const std::string& id) const = 0;
};

// Records in memory: not durable. Keeps at most `retained_plans` finished plans, evicting the
// earliest finished first; unfinished plans are never evicted.
class InMemoryPlanStore : public PlanStore {
 public:
  explicit InMemoryPlanStore(std::size_t retained_plans = 10000) : retained_(retained_plans) {}

  bool durable() const override { return false; }
  void insert(const PlanRecord& record, const nlohmann::json& request,
              const std::optional<std::string>& idempotency_key = std::nullopt,
              const std::string& owner = "") override;
  void update(const PlanRecord& record) override;
  void finish(const PlanRecord& record, std::optional<nlohmann::json> result) override;
  std::optional<PlanRecord> get(const std::string& id) const override;
  std::optional<nlohmann::json> result(const std::string& id) const override;
  PlanPage list(std::optional<PlanStatus> status, std::size_t limit, const std::optional<PlanKey>& after,
                const std::optional<std::string>& owner = std::nullopt) const override;
  std::vector<StoredPlan> unfinished() const override;
  std::optional<StoredPlan> find_by_idempotency_key(const std::string& owner, const std::string& key) const override;
  std::optional<std::string> owner(const std::string& id) const override;

  std::size_t size() const;

 private:
  struct Entry {
    PlanRecord record;
    nlohmann::json request;
    std::optional<nlohmann::json> result;
    std::optional<std::string> idempotency_key;
    std::string owner;
  };
  mutable std::mutex mutex_;
  std::size_t retained_;
  std::unordered_map<std::string, Entry> plans_;
  std::set<PlanKey, std::greater<>> order_;  // newest first
  std::deque<std::string> finished_;                      // in finishing order, for eviction
  std::unordered_map<std::string, std::string> by_key_;   // owner '\n' Idempotency-Key -> id
};

}  // namespace vigil::server
