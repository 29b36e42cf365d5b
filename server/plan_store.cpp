#include "server/plan_store.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace vigil::server {

namespace {

bool is_lower_hex(std::string_view s) {
  for (char c : s)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  return true;
}

}  // namespace

PlanKey plan_key(const PlanRecord& record) {
  return {static_cast<std::int64_t>(std::llround(record.created_at * 1e6)), record.id};
}

std::string encode_cursor(const PlanKey& last) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(last.created_us));
  return std::string(buf) + last.id;
}

std::optional<PlanKey> decode_cursor(std::string_view cursor) {
  // 16 hex digits of a non-negative microsecond count, then a 32-hex-digit plan id.
  if (cursor.size() != 48 || !is_lower_hex(cursor)) return std::nullopt;
  const unsigned long long us = std::stoull(std::string(cursor.substr(0, 16)), nullptr, 16);
  if (us > static_cast<unsigned long long>(INT64_MAX)) return std::nullopt;
  return PlanKey{static_cast<std::int64_t>(us), std::string(cursor.substr(16))};
}

void InMemoryPlanStore::insert(const PlanRecord& record, const nlohmann::json& request,
                               const std::optional<std::string>& idempotency_key) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (idempotency_key && by_key_.count({record.owner, *idempotency_key}))
    throw std::logic_error("Idempotency-Key " + *idempotency_key + " is already stored");
  auto [it, inserted] = plans_.try_emplace(record.id, Entry{record, request, std::nullopt, idempotency_key});
  if (!inserted) throw std::logic_error("plan " + record.id + " is already stored");
  order_.insert(plan_key(record));
  if (idempotency_key) by_key_[{record.owner, *idempotency_key}] = record.id;
}

void InMemoryPlanStore::update(const PlanRecord& record) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = plans_.find(record.id);
  if (it != plans_.end()) it->second.record = record;
}

void InMemoryPlanStore::finish(const PlanRecord& record, std::optional<nlohmann::json> result) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = plans_.find(record.id);
  if (it == plans_.end()) return;
  const bool was_finished = is_finished(it->second.record.status);
  it->second.record = record;
  it->second.result = std::move(result);
  if (!was_finished) finished_.push_back(record.id);
  while (finished_.size() > retained_) {
    auto old = plans_.find(finished_.front());
    if (old != plans_.end()) {
      order_.erase(plan_key(old->second.record));
      if (old->second.idempotency_key) by_key_.erase({old->second.record.owner, *old->second.idempotency_key});
      plans_.erase(old);
    }
    finished_.pop_front();
  }
}

std::optional<PlanRecord> InMemoryPlanStore::get(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = plans_.find(id);
  if (it == plans_.end()) return std::nullopt;
  return it->second.record;
}

std::optional<nlohmann::json> InMemoryPlanStore::result(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = plans_.find(id);
  if (it == plans_.end()) return std::nullopt;
  return it->second.result;
}

PlanPage InMemoryPlanStore::list(std::optional<PlanStatus> status, std::size_t limit,
                                 const std::optional<PlanKey>& after, const Owner& viewer) const {
  PlanPage page;
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = after ? order_.upper_bound(*after) : order_.begin();  // strictly older than `after`
  for (; it != order_.end(); ++it) {
    const PlanRecord& r = plans_.at(it->id).record;
    if (status && r.status != *status) continue;
    if (!visible_to(r, viewer)) continue;
    if (page.items.size() == limit) {
      page.next_cursor = encode_cursor(plan_key(page.items.back()));
      break;
    }
    page.items.push_back(r);
  }
  return page;
}

std::vector<StoredPlan> InMemoryPlanStore::unfinished() const {
  std::vector<StoredPlan> out;
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto it = order_.rbegin(); it != order_.rend(); ++it) {
    const Entry& e = plans_.at(it->id);
    if (!is_finished(e.record.status)) out.push_back({e.record, e.request});
  }
  return out;
}

std::optional<StoredPlan> InMemoryPlanStore::find_by_idempotency_key(const Owner& owner,
                                                                     const std::string& key) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto k = by_key_.find({owner, key});
  if (k == by_key_.end()) return std::nullopt;
  const Entry& e = plans_.at(k->second);
  return StoredPlan{e.record, e.request};
}

std::size_t InMemoryPlanStore::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return plans_.size();
}

}  // namespace vigil::server
