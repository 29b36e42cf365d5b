#include "server/sqlite_plan_store.h"

#include <cmath>
#include <system_error>

#include <spdlog/spdlog.h>
#include <sqlite3.h>

namespace vigil::server {

namespace {

// A prepared statement, finalized on scope exit.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK)
      throw PlanStoreError(std::string("SQLite: ") + sqlite3_errmsg(db));
  }
  ~Stmt() { sqlite3_finalize(stmt_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  void bind(int i, const std::string& s) { sqlite3_bind_text(stmt_, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT); }
  void bind(int i, std::int64_t v) { sqlite3_bind_int64(stmt_, i, v); }
  void bind(int i, double v) { sqlite3_bind_double(stmt_, i, v); }
  void bind_null(int i) { sqlite3_bind_null(stmt_, i); }
  // true: a row is available.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw PlanStoreError(std::string("SQLite: ") + sqlite3_errmsg(db_));
  }
  std::string text(int i) const {
    const unsigned char* p = sqlite3_column_text(stmt_, i);
    return p ? std::string(reinterpret_cast<const char*>(p), sqlite3_column_bytes(stmt_, i)) : std::string();
  }
  bool is_null(int i) const { return sqlite3_column_type(stmt_, i) == SQLITE_NULL; }
  std::int64_t int64(int i) const { return sqlite3_column_int64(stmt_, i); }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

// The owner column: "" for a plan without an owner (the schema predates Owner).
std::string owner_column(const Owner& owner) { return owner.value_or(""); }

// A record from a row's record JSON and owner columns.
PlanRecord read_record(const Stmt& s, int record_column, int owner_column) {
  PlanRecord r = record_from_json(nlohmann::json::parse(s.text(record_column)));
  if (!s.is_null(owner_column) && !s.text(owner_column).empty()) r.owner = s.text(owner_column);
  return r;
}

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

nlohmann::json record_to_json(const PlanRecord& r) {
  nlohmann::json workers = nlohmann::json::array();
  for (const WorkerProgress& w : r.workers) {
    nlohmann::json o = {{"id", w.id}, {"iteration", w.iteration}, {"done", w.done}};
    if (w.objective) o["objective"] = *w.objective;
    workers.push_back(std::move(o));
  }
  nlohmann::json j = {{"id", r.id},
                      {"status", to_string(r.status)},
                      {"workers_done", r.workers_done},
                      {"workers_total", r.workers_total},
                      {"workers", std::move(workers)},
                      {"created_at", r.created_at},
                      {"version", r.version}};
  if (r.started_at) j["started_at"] = *r.started_at;
  if (r.finished_at) j["finished_at"] = *r.finished_at;
  if (r.error) j["error"] = *r.error;
  return j;
}

PlanRecord record_from_json(const nlohmann::json& j) {
  PlanRecord r;
  r.id = j.at("id").get<std::string>();
  const auto status = parse_plan_status(j.at("status").get<std::string>());
  if (!status) throw std::invalid_argument("unknown plan status " + j.at("status").dump());
  r.status = *status;
  r.workers_done = j.at("workers_done").get<int>();
  r.workers_total = j.at("workers_total").get<int>();
  for (const nlohmann::json& w : j.at("workers")) {
    WorkerProgress p;
    p.id = w.at("id").get<std::string>();
    p.iteration = w.at("iteration").get<int>();
    p.done = w.at("done").get<bool>();
    if (w.contains("objective")) p.objective = w.at("objective").get<double>();
    r.workers.push_back(std::move(p));
  }
  r.created_at = j.at("created_at").get<double>();
  if (j.contains("started_at")) r.started_at = j.at("started_at").get<double>();
  if (j.contains("finished_at")) r.finished_at = j.at("finished_at").get<double>();
  if (j.contains("error")) r.error = j.at("error");
  r.version = j.at("version").get<std::uint64_t>();
  return r;
}

void SqlitePlanStore::fail(const std::string& what) const {
  throw PlanStoreError("plan store " + path_.string() + ": " + what);
}

void SqlitePlanStore::exec(const char* sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : sqlite3_errmsg(db_);
    sqlite3_free(err);
    throw PlanStoreError("SQLite: " + msg);
  }
}

void SqlitePlanStore::prepare_schema() {
  sqlite3_busy_timeout(db_, 5000);
  if (sqlite3_db_readonly(db_, "main") == 1) fail("the database is read-only");
  {
    Stmt wal(db_, "PRAGMA journal_mode=WAL");
    if (!wal.step() || wal.text(0) != "wal") fail("cannot switch the database to WAL mode");
  }
  exec("PRAGMA synchronous=NORMAL");
  int version = 0;
  {
    Stmt v(db_, "PRAGMA user_version");
    if (v.step()) version = static_cast<int>(v.int64(0));
  }
  if (version > kSchemaVersion)
    fail("schema version " + std::to_string(version) + " was written by a newer vigil (this one knows " +
         std::to_string(kSchemaVersion) + ")");
  {
    Stmt check(db_, "PRAGMA quick_check");
    if (!check.step() || check.text(0) != "ok") fail("the database is corrupt (quick_check failed)");
  }
  if (version < 1) {
    exec("BEGIN IMMEDIATE");
    exec("CREATE TABLE IF NOT EXISTS plans ("
         "  id TEXT PRIMARY KEY,"
         "  created_us INTEGER NOT NULL,"
         "  status TEXT NOT NULL,"
         "  finished_at REAL,"
         "  record TEXT NOT NULL,"
         "  request TEXT NOT NULL,"
         "  result TEXT,"
         "  idempotency_key TEXT,"
         "  owner TEXT)");
    exec("CREATE INDEX IF NOT EXISTS plans_order ON plans(created_us DESC, id DESC)");
    exec("CREATE INDEX IF NOT EXISTS plans_finished ON plans(finished_at) WHERE finished_at IS NOT NULL");
    exec("CREATE UNIQUE INDEX IF NOT EXISTS plans_idempotency ON plans(owner, idempotency_key) "
         "WHERE idempotency_key IS NOT NULL");
    exec("PRAGMA user_version=1");
    exec("COMMIT");
  }
}

SqlitePlanStore::SqlitePlanStore(const std::filesystem::path& data_dir, std::chrono::seconds retention)
    : path_(data_dir / "plans.sqlite3"), retention_(retention) {
  std::error_code ec;
  if (std::filesystem::exists(data_dir, ec) && !std::filesystem::is_directory(data_dir, ec))
    throw PlanStoreError("the data dir " + data_dir.string() + " is not a directory");
  std::filesystem::create_directories(data_dir, ec);
  if (ec) throw PlanStoreError("cannot create the data dir " + data_dir.string() + ": " + ec.message());
  // A file SQLite may only read is opened read-only (sqlite3_db_readonly says so below).
  if (sqlite3_open_v2(path_.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw PlanStoreError("cannot open the plan store " + path_.string() + ": " + msg);
  }
  try {
    prepare_schema();
  } catch (const PlanStoreError& e) {
    sqlite3_close(db_);
    db_ = nullptr;
    const std::string what = e.what();
    if (what.rfind("plan store ", 0) == 0) throw;
    throw PlanStoreError("plan store " + path_.string() + ": " + what);
  }
  if (retention_.count() > 0) {
    const std::size_t n = purge_expired();
    if (n) spdlog::info("plan store: deleted {} plans finished more than {} s ago", n, retention_.count());
    purger_ = std::thread([this] {
      std::unique_lock<std::mutex> lock(purge_mutex_);
      while (!purge_cv_.wait_for(lock, std::chrono::hours(1), [this] { return stopping_; })) {
        lock.unlock();
        try {
          const std::size_t n = purge_expired();
          if (n) spdlog::info("plan store: deleted {} expired plans", n);
        } catch (const std::exception& e) {
          spdlog::error("plan store: deleting expired plans: {}", e.what());
        }
        lock.lock();
      }
    });
  }
}

SqlitePlanStore::~SqlitePlanStore() {
  {
    std::lock_guard<std::mutex> lock(purge_mutex_);
    stopping_ = true;
  }
  purge_cv_.notify_all();
  if (purger_.joinable()) purger_.join();
  std::lock_guard<std::mutex> lock(mutex_);
  if (db_) sqlite3_close(db_);
}

std::size_t SqlitePlanStore::purge_expired() {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "DELETE FROM plans WHERE finished_at IS NOT NULL AND finished_at < ?");
  s.bind(1, now_seconds() - static_cast<double>(retention_.count()));
  s.step();
  return static_cast<std::size_t>(sqlite3_changes(db_));
}

void SqlitePlanStore::insert(const PlanRecord& record, const nlohmann::json& request,
                             const std::optional<std::string>& idempotency_key) {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_,
         "INSERT INTO plans(id, created_us, status, record, request, idempotency_key, owner) "
         "VALUES(?, ?, ?, ?, ?, ?, ?)");
  s.bind(1, record.id);
  s.bind(2, plan_key(record).created_us);
  s.bind(3, std::string(to_string(record.status)));
  s.bind(4, record_to_json(record).dump());
  s.bind(5, request.dump());
  if (idempotency_key) s.bind(6, *idempotency_key);
  else s.bind_null(6);
  s.bind(7, owner_column(record.owner));
  s.step();
}

void SqlitePlanStore::update(const PlanRecord& record) {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "UPDATE plans SET status = ?, record = ? WHERE id = ?");
  s.bind(1, std::string(to_string(record.status)));
  s.bind(2, record_to_json(record).dump());
  s.bind(3, record.id);
  s.step();
}

void SqlitePlanStore::finish(const PlanRecord& record, std::optional<nlohmann::json> result) {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "UPDATE plans SET status = ?, record = ?, finished_at = ?, result = ? WHERE id = ?");
  s.bind(1, std::string(to_string(record.status)));
  s.bind(2, record_to_json(record).dump());
  s.bind(3, record.finished_at.value_or(now_seconds()));
  if (result) s.bind(4, result->dump());
  else s.bind_null(4);
  s.bind(5, record.id);
  s.step();
}

std::optional<PlanRecord> SqlitePlanStore::get(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "SELECT record, owner FROM plans WHERE id = ?");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return read_record(s, 0, 1);
}

std::optional<nlohmann::json> SqlitePlanStore::result(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "SELECT result FROM plans WHERE id = ?");
  s.bind(1, id);
  if (!s.step() || s.is_null(0)) return std::nullopt;
  return nlohmann::json::parse(s.text(0));
}

PlanPage SqlitePlanStore::list(std::optional<PlanStatus> status, std::size_t limit,
                               const std::optional<PlanKey>& after, const Owner& viewer) const {
  PlanPage page;
  std::lock_guard<std::mutex> lock(mutex_);
  // One more than `limit` tells whether another page follows.
  Stmt s(db_,
         "SELECT record, owner FROM plans WHERE (?1 IS NULL OR status = ?1) AND "
         "(?2 IS NULL OR created_us < ?2 OR (created_us = ?2 AND id < ?3)) AND (?5 IS NULL OR owner = ?5) "
         "ORDER BY created_us DESC, id DESC LIMIT ?4");
  if (status) s.bind(1, std::string(to_string(*status)));
  else s.bind_null(1);
  if (after) {
    s.bind(2, after->created_us);
    s.bind(3, after->id);
  } else {
    s.bind_null(2);
    s.bind_null(3);
  }
  s.bind(4, static_cast<std::int64_t>(limit) + 1);
  if (viewer) s.bind(5, *viewer);
  else s.bind_null(5);
  while (s.step()) {
    if (page.items.size() == limit) {
      page.next_cursor = encode_cursor(plan_key(page.items.back()));
      break;
    }
    page.items.push_back(read_record(s, 0, 1));
  }
  return page;
}

std::vector<StoredPlan> SqlitePlanStore::unfinished() const {
  std::vector<StoredPlan> out;
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_,
         "SELECT record, request, owner FROM plans WHERE status IN ('queued', 'running') "
         "ORDER BY created_us ASC, id ASC");
  while (s.step()) out.push_back({read_record(s, 0, 2), nlohmann::json::parse(s.text(1))});
  return out;
}

std::optional<StoredPlan> SqlitePlanStore::find_by_idempotency_key(const Owner& owner, const std::string& key) const {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "SELECT record, request, owner FROM plans WHERE owner = ? AND idempotency_key = ?");
  s.bind(1, owner_column(owner));
  s.bind(2, key);
  if (!s.step()) return std::nullopt;
  return StoredPlan{read_record(s, 0, 2), nlohmann::json::parse(s.text(1))};
}

}  // namespace vigil::server
