// The PlanStore contract (server/plan_store.h), checked with the same cases against every store.
// A new store joins by one line in kStores.
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "server/plan_store.h"
#include "server/sqlite_plan_store.h"
#include "tests/support/temp_dir.h"

using nlohmann::json;
using vigil::server::InMemoryPlanStore;
using vigil::server::Owner;
using vigil::server::PlanKey;
using vigil::server::PlanRecord;
using vigil::server::PlanStatus;
using vigil::server::PlanStore;

namespace {

// A store implementation under test. open() gives a store over this fixture's data: for a durable
// store, every call opens the same data again (as a restarted process would).
class StoreFixture {
 public:
  virtual ~StoreFixture() = default;
  virtual std::unique_ptr<PlanStore> open() = 0;
};

class MemoryFixture : public StoreFixture {
 public:
  std::unique_ptr<PlanStore> open() override { return std::make_unique<InMemoryPlanStore>(1000); }
};

class SqliteFixture : public StoreFixture {
 public:
  std::unique_ptr<PlanStore> open() override {
    // No retention: the cases' plans finished in the past, and must stay.
    return std::make_unique<vigil::server::SqlitePlanStore>(dir_.path, std::chrono::seconds(0));
  }

 private:
  vigil::test::TempDir dir_{"vigil-contract-"};
};

struct StoreKind {
  const char* name;
  std::function<std::unique_ptr<StoreFixture>()> make;
};

const std::vector<StoreKind> kStores = {
    {"memory", [] { return std::make_unique<MemoryFixture>(); }},
    {"sqlite", [] { return std::make_unique<SqliteFixture>(); }},
};

// Every case runs once per store kind.
std::unique_ptr<StoreFixture> each_store() {
  const StoreKind& kind = kStores[GENERATE(range(std::size_t{0}, kStores.size()))];
  UNSCOPED_INFO("store: " << kind.name);
  return kind.make();
}

const double kT0 = 1772438400.0;  // 2026-03-02T08:00:00Z

std::string plan_id(int i) {
  std::string n = std::to_string(i);
  return std::string(32 - n.size(), '0') + n;
}

PlanRecord queued(int i, double created_at, Owner owner = std::nullopt) {
  PlanRecord r;
  r.id = plan_id(i);
  r.created_at = created_at;
  r.workers_total = 1;
  r.workers.push_back({"w", 0, std::nullopt, false});
  r.version = 1;
  r.owner = std::move(owner);
  return r;
}

PlanRecord finished(PlanRecord r, PlanStatus status) {
  r.status = status;
  r.started_at = r.created_at + 0.5;
  r.finished_at = r.created_at + 0.75;
  if (status == PlanStatus::kSucceeded) r.workers_done = 1;
  if (status == PlanStatus::kFailed) r.error = json{{"title", "Internal error"}};
  ++r.version;
  return r;
}

std::vector<std::string> ids_of(const vigil::server::PlanPage& page) {
  std::vector<std::string> out;
  for (const PlanRecord& r : page.items) out.push_back(r.id);
  return out;
}

}  // namespace

TEST_CASE("plan store contract: reads return the last version written", "[server][store]") {
  auto fixture = each_store();
  auto store = fixture->open();
  store->insert(queued(1, kT0), json{{"n", 1}}, std::nullopt);
  CHECK(store->get(plan_id(1))->status == PlanStatus::kQueued);
  CHECK_FALSE(store->result(plan_id(1)));

  PlanRecord running = queued(1, kT0);
  running.status = PlanStatus::kRunning;
  running.started_at = kT0 + 1.5;
  running.workers[0] = {"w", 7, -3.25, false};
  running.version = 2;
  store->update(running);
  const auto r = store->get(plan_id(1));
  REQUIRE(r);
  CHECK(r->status == PlanStatus::kRunning);
  CHECK(r->version == 2);
  CHECK(r->workers[0].iteration == 7);
  CHECK(*r->workers[0].objective == -3.25);
  CHECK(*r->started_at == kT0 + 1.5);
  CHECK(r->created_at == kT0);

  store->finish(finished(running, PlanStatus::kSucceeded), json{{"plan", 1}});
  CHECK(store->get(plan_id(1))->status == PlanStatus::kSucceeded);
  CHECK(store->get(plan_id(1))->finished_at == kT0 + 0.75);
  CHECK(store->result(plan_id(1)) == json{{"plan", 1}});

  store->insert(queued(2, kT0 + 1), json::object(), std::nullopt);
  const PlanRecord failed = finished(queued(2, kT0 + 1), PlanStatus::kFailed);
  store->finish(failed, std::nullopt);
  CHECK(store->get(plan_id(2))->error == failed.error);
  CHECK_FALSE(store->result(plan_id(2)));

  // Unknown ids: nothing to read, and writes to them are ignored.
  CHECK_FALSE(store->get(plan_id(9)));
  CHECK_FALSE(store->result(plan_id(9)));
  store->update(queued(9, kT0));
  store->finish(finished(queued(9, kT0), PlanStatus::kCancelled), std::nullopt);
  CHECK_FALSE(store->get(plan_id(9)));
  // A known id is not inserted twice.
  CHECK_THROWS(store->insert(queued(1, kT0), json::object(), std::nullopt));
}

TEST_CASE("plan store contract: lists are newest first, filtered, and paged by cursor", "[server][store]") {
  auto fixture = each_store();
  auto store = fixture->open();
  // Plans 3 and 4 share a microsecond: the id breaks the tie.
  const std::vector<double> created = {kT0, kT0 + 1, kT0 + 2, kT0 + 3, kT0 + 3};
  for (int i = 0; i < 5; ++i)
    store->insert(queued(i, created[i], i % 2 ? Owner("alice") : std::nullopt), json::object(), std::nullopt);
  store->finish(finished(queued(2, created[2]), PlanStatus::kCancelled), std::nullopt);

  std::vector<std::string> listed;
  std::optional<PlanKey> after;
  int pages = 0;
  for (;;) {
    const auto page = store->list(std::nullopt, 2, after, std::nullopt);
    ++pages;
    CHECK(page.items.size() <= 2);
    for (const std::string& id : ids_of(page)) listed.push_back(id);
    if (!page.next_cursor) break;
    CHECK(page.items.size() == 2);  // next_cursor only when more follow
    after = vigil::server::decode_cursor(*page.next_cursor);
    REQUIRE(after);
    REQUIRE(pages < 10);
  }
  CHECK(pages == 3);
  CHECK(listed == std::vector<std::string>{plan_id(4), plan_id(3), plan_id(2), plan_id(1), plan_id(0)});
  // A page that ends exactly at the last record has no next_cursor.
  CHECK_FALSE(store->list(std::nullopt, 5, std::nullopt, std::nullopt).next_cursor);

  CHECK(ids_of(store->list(PlanStatus::kCancelled, 10, std::nullopt, std::nullopt)) ==
        std::vector<std::string>{plan_id(2)});
  CHECK(ids_of(store->list(PlanStatus::kQueued, 10, std::nullopt, Owner("alice"))) ==
        std::vector<std::string>{plan_id(3), plan_id(1)});
  CHECK(store->list(std::nullopt, 10, std::nullopt, Owner("bob")).items.empty());
  for (const PlanRecord& r : store->list(std::nullopt, 10, std::nullopt, std::nullopt).items)
    CHECK(r.owner == (r.id == plan_id(1) || r.id == plan_id(3) ? Owner("alice") : std::nullopt));
}

TEST_CASE("plan store contract: unfinished plans come oldest first with their requests", "[server][store]") {
  auto fixture = each_store();
  auto store = fixture->open();
  for (int i = 0; i < 4; ++i) store->insert(queued(i, kT0 + 10 - i, Owner("o")), json{{"n", i}}, std::nullopt);
  PlanRecord running = queued(1, kT0 + 9, Owner("o"));
  running.status = PlanStatus::kRunning;
  running.version = 2;
  store->update(running);
  store->finish(finished(queued(2, kT0 + 8, Owner("o")), PlanStatus::kSucceeded), json::object());

  const auto unfinished = store->unfinished();
  REQUIRE(unfinished.size() == 3);
  CHECK(unfinished[0].record.id == plan_id(3));
  CHECK(unfinished[0].request == json{{"n", 3}});
  CHECK(unfinished[1].record.id == plan_id(1));
  CHECK(unfinished[1].record.status == PlanStatus::kRunning);
  CHECK(unfinished[2].record.id == plan_id(0));
  CHECK(unfinished[2].record.owner == Owner("o"));
}

TEST_CASE("plan store contract: Idempotency-Keys are unique per owner", "[server][store]") {
  auto fixture = each_store();
  auto store = fixture->open();
  store->insert(queued(1, kT0), json{{"n", 1}}, "key-1");
  store->insert(queued(2, kT0 + 1, Owner("alice")), json{{"n", 2}}, "key-1");
  store->insert(queued(3, kT0 + 2, Owner("bob")), json{{"n", 3}}, "key-1");

  const auto ownerless = store->find_by_idempotency_key(std::nullopt, "key-1");
  REQUIRE(ownerless);
  CHECK(ownerless->record.id == plan_id(1));
  CHECK(ownerless->request == json{{"n", 1}});
  const auto alice = store->find_by_idempotency_key(Owner("alice"), "key-1");
  REQUIRE(alice);
  CHECK(alice->record.id == plan_id(2));
  CHECK(alice->record.owner == Owner("alice"));
  CHECK_FALSE(store->find_by_idempotency_key(Owner("alice"), "key-2"));
  CHECK_FALSE(store->find_by_idempotency_key(Owner("carol"), "key-1"));

  // The key follows its plan to the end.
  store->finish(finished(queued(2, kT0 + 1, Owner("alice")), PlanStatus::kSucceeded), json::object());
  CHECK(store->find_by_idempotency_key(Owner("alice"), "key-1")->record.status == PlanStatus::kSucceeded);
  CHECK_THROWS(store->insert(queued(4, kT0 + 3, Owner("alice")), json::object(), "key-1"));
}

TEST_CASE("plan store contract: a durable store keeps everything across a restart", "[server][store]") {
  auto fixture = each_store();
  if (!fixture->open()->durable()) return;  // nothing survives by design
  {
    auto store = fixture->open();
    store->insert(queued(1, kT0, Owner("alice")), json{{"n", 1}}, "key");
    store->insert(queued(2, kT0 + 1), json{{"n", 2}}, std::nullopt);
    store->finish(finished(queued(2, kT0 + 1), PlanStatus::kSucceeded), json{{"plan", 2}});
  }
  auto store = fixture->open();
  const auto unfinished = store->unfinished();
  REQUIRE(unfinished.size() == 1);
  CHECK(unfinished[0].record.id == plan_id(1));
  CHECK(unfinished[0].record.owner == Owner("alice"));
  CHECK(unfinished[0].request == json{{"n", 1}});
  CHECK(store->result(plan_id(2)) == json{{"plan", 2}});
  CHECK(store->find_by_idempotency_key(Owner("alice"), "key")->record.id == plan_id(1));
  CHECK(ids_of(store->list(std::nullopt, 10, std::nullopt, std::nullopt)) ==
        std::vector<std::string>{plan_id(2), plan_id(1)});
}

TEST_CASE("in-memory plan store: retention evicts the earliest finished plans", "[server][store]") {
  InMemoryPlanStore store(2);
  std::vector<PlanRecord> records;
  for (int i = 0; i < 4; ++i) {
    records.push_back(queued(i, 1000.0 + i));
    store.insert(records.back(), json::object(), std::nullopt);
  }
  CHECK(store.size() == 4);
  for (int i : {2, 0, 1}) store.finish(finished(records[i], PlanStatus::kSucceeded), json{{"plan", i}});
  // Finished in the order 2, 0, 1 with room for two: plan 2 went; plan 3, unfinished, stays.
  CHECK(store.size() == 3);
  CHECK_FALSE(store.get(records[2].id));
  CHECK(store.result(records[0].id) == json{{"plan", 0}});
  CHECK(store.get(records[3].id)->status == PlanStatus::kQueued);
  CHECK(store.list(std::nullopt, 10, std::nullopt, std::nullopt).items.size() == 3);
}
