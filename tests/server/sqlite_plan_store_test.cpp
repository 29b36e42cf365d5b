// What only the SQLite plan store does: retention by age, and the start-up failures (unwritable
// dir, corrupt file). The PlanStore contract is checked by plan_store_contract_test.cpp.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <catch2/catch.hpp>

#include "server/sqlite_plan_store.h"
#include "tests/support/temp_dir.h"

using nlohmann::json;
using vigil::server::PlanRecord;
using vigil::server::PlanStatus;
using vigil::server::PlanStoreError;
using vigil::server::SqlitePlanStore;
namespace fs = std::filesystem;

namespace {

struct TempDir : vigil::test::TempDir {
  TempDir() : vigil::test::TempDir("vigil-store-test-") {}
};

PlanRecord record(int i, double created_at) {
  PlanRecord r;
  r.id = std::string(31, '0') + std::to_string(i);
  r.created_at = created_at;
  r.workers_total = 1;
  r.workers.push_back({"w", 0, std::nullopt, false});
  r.version = 1;
  return r;
}

double now() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

}  // namespace

TEST_CASE("sqlite plan store: retention deletes finished plans only", "[server][store]") {
  TempDir dir;
  SqlitePlanStore store(dir.path, std::chrono::seconds(60));
  const double t = now();
  store.insert(record(0, t - 1000), json::object(), std::nullopt);
  store.insert(record(1, t - 1000), json::object(), std::nullopt);
  store.insert(record(2, t - 1000), json::object(), std::nullopt);
  PlanRecord old = record(0, t - 1000);
  old.status = PlanStatus::kSucceeded;
  old.finished_at = t - 120;
  store.finish(old, json::object());
  PlanRecord fresh = record(1, t - 1000);
  fresh.status = PlanStatus::kFailed;
  fresh.finished_at = t - 10;
  store.finish(fresh, std::nullopt);
  CHECK(store.purge_expired() == 1);
  CHECK_FALSE(store.get(old.id));
  CHECK(store.get(fresh.id));
  CHECK(store.get(std::string(31, '0') + "2"));  // unfinished: never expires
}

TEST_CASE("sqlite plan store: bad data dirs fail with a message naming the path", "[server][store]") {
  TempDir dir;
  const fs::path file = dir.path / "a-file";
  std::ofstream(file) << "x";
  CHECK_THROWS_AS(SqlitePlanStore(file / "sub", std::chrono::seconds(0)), PlanStoreError);
  CHECK_THROWS_WITH(SqlitePlanStore(file, std::chrono::seconds(0)), Catch::Contains("not a directory"));
  const fs::path corrupt = dir.path / "corrupt";
  fs::create_directories(corrupt);
  {
    std::ofstream out(corrupt / "plans.sqlite3", std::ios::binary);
    std::mt19937 rng(5);
    for (int i = 0; i < 16384; ++i) out.put(static_cast<char>(rng()));
  }
  CHECK_THROWS_WITH(SqlitePlanStore(corrupt, std::chrono::seconds(0)), Catch::Contains("plans.sqlite3"));
}
