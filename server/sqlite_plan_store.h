// A durable PlanStore in one SQLite database, DATA_DIR/plans.sqlite3 (WAL journal, synchronous=NORMAL:
// a committed write survives a crash of the process; a power cut may lose the last transactions but
// never corrupts the file). Every accepted plan's request, record (status, progress, error) and
// result are stored; finished plans older than the retention are deleted at start and hourly.
//
// Schema (PRAGMA user_version 1): plans(id PRIMARY KEY, created_us, status, finished_at, record JSON,
// request JSON, result JSON, idempotency_key, owner: "" for none). A database of a newer schema is
// refused.
//
// Thread-safety: one connection behind a mutex; every member may be called from any thread.
#pragma once

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include "server/plan_store.h"

struct sqlite3;

namespace vigil::server {

// The data dir cannot be created or written, or its database is unreadable, corrupt or newer.
struct PlanStoreError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class SqlitePlanStore : public PlanStore {
 public:
  static constexpr int kSchemaVersion = 1;

  // Creates `data_dir` if missing and opens (or creates) data_dir/plans.sqlite3; throws
  // PlanStoreError with a message naming the path when it cannot. retention <= 0: keep forever.
  SqlitePlanStore(const std::filesystem::path& data_dir, std::chrono::seconds retention);
  ~SqlitePlanStore() override;
  SqlitePlanStore(const SqlitePlanStore&) = delete;
  SqlitePlanStore& operator=(const SqlitePlanStore&) = delete;

  bool durable() const override { return true; }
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

  // Deletes finished plans that finished more than `retention` before now; returns how many.
  std::size_t purge_expired();
  const std::filesystem::path& path() const { return path_; }

 private:
  // Settings (WAL, synchronous=NORMAL), the version and integrity checks, and the tables of a new
  // database; throws PlanStoreError.
  void prepare_schema();
  void exec(const char* sql) const;
  [[noreturn]] void fail(const std::string& what) const;

  std::filesystem::path path_;
  std::chrono::seconds retention_;
  mutable std::mutex mutex_;
  sqlite3* db_ = nullptr;
  std::mutex purge_mutex_;
  std::condition_variable purge_cv_;
  bool stopping_ = false;
  std::thread purger_;
};

// The record as stored (all fields but the owner, which has its column; plain numbers for times);
// record_from_json inverts it.
nlohmann::json record_to_json(const PlanRecord& record);
PlanRecord record_from_json(const nlohmann::json& j);

}  // namespace vigil::server
