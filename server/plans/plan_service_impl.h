// The plan service's state and threads, shared by its files (plan_service.cpp: the public
// members; plan_runner.cpp: the task threads, the supervisor, the notifier and the background
// loops). Internal to server/plans/.
#pragma once

#include "server/plans/plan_service.h"

#include <sys/random.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <limits>
#include <mutex>
#include <random>
#include <set>
#include <stdexcept>
#include <thread>
#include <unordered_map>
#include <utility>

#include <spdlog/spdlog.h>

#include "api/continue_from.h"
#include "api/iso_time.h"
#include "api/optimize.h"
#include "api/problem.h"
#include "api/wall_clock.h"
#include "server/store/plan_store.h"
#include "server/maintenance/background_loop.h"
#include "server/maintenance/delivery_lease_rescuer.h"
#include "server/maintenance/lease_rescuer.h"
#include "server/maintenance/retention_purger.h"
#include "server/webhooks/webhook_delivery.h"
#include "server/store/memory/memory_plan_store.h"

namespace vigil::server {

using nlohmann::json;

namespace plan_service_detail {

using Clock = std::chrono::steady_clock;

// How often a running task asks the store whether it is still current (a cancel or a lost lease
// elsewhere), and so the longest it runs on after that, besides the optimizer iteration.
inline constexpr std::chrono::milliseconds kCurrentCheck{250};
// Prepared requests kept for claiming further tasks of the same plans (claims are oldest plan first,
// so consecutive claims mostly share one).
inline constexpr std::size_t kPreparedCacheSize = 16;
// How often the store is contacted for readiness (PlanStore::probe), so that /readyz follows it
// within a second.
inline constexpr std::chrono::milliseconds kStoreProbeInterval{500};

// Unix time in whole microseconds (the precision of list cursors).
inline double unix_now() {
  const auto us =
      std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count();
  return static_cast<double>(us) / 1e6;
}

inline double thread_cpu_seconds() {
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0.0;
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

// `n` bytes from the kernel's CSPRNG (getrandom, i.e. /dev/urandom), as 2n lowercase hex digits.
inline std::string random_hex(std::size_t n) {
  std::vector<unsigned char> bytes(n);
  std::size_t got = 0;
  while (got < n) {
    const ssize_t r = getrandom(bytes.data() + got, n - got, 0);
    if (r > 0) {
      got += static_cast<std::size_t>(r);
    } else if (r < 0 && errno != EINTR) {
      std::random_device device("/dev/urandom");  // same source, through the standard library
      for (; got < n; ++got) bytes[got] = static_cast<unsigned char>(device());
    }
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex(2 * n, '0');
  for (std::size_t i = 0; i < n; ++i) {
    hex[2 * i] = kHex[bytes[i] >> 4];
    hex[2 * i + 1] = kHex[bytes[i] & 15];
  }
  return hex;
}

// 128 random bits.
inline std::string new_plan_id() { return random_hex(16); }

// This process as the owner of its leases: host and pid, and random bits because pids repeat across
// containers and restarts.
inline std::string lease_owner() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  return std::string(host) + ":" + std::to_string(getpid()) + ":" + random_hex(4);
}

// A worker's failure as the plan's problem document: the pointer names the worker.
inline json worker_problem(const api::ProblemError& e, int worker, const std::string& worker_id) {
  json p = e.to_json();
  const std::string pointer = api::pointer_append("/workers", static_cast<std::size_t>(worker));
  for (json& err : p["errors"])
    if (err.value("pointer", "").empty()) err["pointer"] = pointer;
  p["detail"] = "worker \"" + worker_id + "\": " + p.value("detail", std::string(e.what()));
  return p;
}

// A plan's failure that is vigil's fault; `worker` -1: not one worker's.
inline json internal_problem(const std::string& what, int worker, const std::string& worker_id) {
  const std::string pointer = worker >= 0 ? api::pointer_append("/workers", static_cast<std::size_t>(worker)) : "";
  json p = api::ProblemError(api::problem_types::kPlanInternalError, {{pointer, what}}).to_json();
  if (worker >= 0) p["detail"] = "worker \"" + worker_id + "\": " + what;
  return p;
}

// One registered watch. The mutex is held while `notify` runs, so that the handle's destructor can
// wait for a call in progress; it is recursive so that `notify` may destroy its own handle.
struct WatchState {
  std::recursive_mutex mutex;
  bool active = true;
  std::function<void(std::optional<PlanRecord>)> notify;

  void fire(std::optional<PlanRecord> record) {
    std::lock_guard<std::recursive_mutex> lock(mutex);
    if (!active) return;
    active = false;
    auto f = std::move(notify);
    notify = nullptr;
    try {
      if (f) f(std::move(record));
    } catch (...) {
      // A watcher's failure is its own business.
    }
  }
};

class WatchHandle final : public PlanService::Watch {
 public:
  explicit WatchHandle(std::shared_ptr<WatchState> state) : state_(std::move(state)) {}
  ~WatchHandle() override {
    std::lock_guard<std::recursive_mutex> lock(state_->mutex);
    state_->active = false;
    state_->notify = nullptr;  // releases the callback's captures now (a running call holds its own copy)
  }

 private:
  std::shared_ptr<WatchState> state_;
};

struct Watcher {
  std::shared_ptr<WatchState> state;  // the only other owner is the handle
  std::uint64_t seen_version = 0;
};

// A plan's workers before any has started.
inline std::vector<WorkerProgress> fresh_workers(const api::PreparedPlan& prepared) {
  std::vector<WorkerProgress> workers;
  for (int i = 0; i < prepared.worker_count(); ++i)
    workers.push_back(
        WorkerProgress{prepared.worker_id(i), 0, std::nullopt, false, 0.0, prepared.request.window_hours() / 24.0});
  return workers;
}

// A task this process runs: written by the thread running its optimizer, read by the supervisor
// that renews its lease and notices when it is no longer current.
struct LocalRun {
  TaskRef ref;
  std::string worker_id;
  std::atomic<bool> cancel{false};  // polled by the optimizer
  std::atomic<int> iteration{0};
  std::atomic<double> objective{std::numeric_limits<double>::quiet_NaN()};
  std::atomic<double> days_planned{0.0};
  std::atomic<double> days_total{0.0};
  // The supervisor's own:
  Clock::time_point last_heartbeat;  // the claim counts as one
  int written_iteration = 0;         // the progress of the last heartbeat
};

inline WorkerProgress progress_of(const LocalRun& run) {
  const double objective = run.objective.load(std::memory_order_relaxed);
  return {run.worker_id,
          run.iteration.load(std::memory_order_relaxed),
          std::isnan(objective) ? std::nullopt : std::optional<double>(objective),
          false,
          run.days_planned.load(std::memory_order_relaxed),
          run.days_total.load(std::memory_order_relaxed)};
}

}  // namespace plan_service_detail

using namespace plan_service_detail;  // internal header: the service's files only

// All the service's state. Shared with its threads, so that a thread stop() gives up on (detaches)
// can still finish safely. No store call is made with `mu` held.
struct PlanService::Impl {
  struct State {
    PlanServiceOptions options;
    std::shared_ptr<PlanStore> store;
    Lease lease;

    mutable std::mutex mu;
    std::condition_variable work_cv;    // tasks may be claimable, or the threads exit
    std::condition_variable done_cv;    // a local run ended
    std::uint64_t work_generation = 0;  // bumped whenever tasks may have become claimable
    std::vector<std::shared_ptr<LocalRun>> runs;
    std::unordered_map<std::string, std::vector<Watcher>> watches;                          // by plan id
    std::deque<std::pair<std::string, std::shared_ptr<const api::PreparedPlan>>> prepared;  // newest last
    std::uint64_t succeeded = 0, failed = 0, cancelled = 0;
    double optimizer_seconds = 0.0;
    double task_seconds = 0.0;  // moving average of one worker's wall time, 0 before the first
    bool accepting = false, stopped = false, threads_exit = false;
    std::vector<std::thread> threads;  // the task threads and the supervisor

    // Plans that changed, for the notifier thread, which re-reads them and fires their watches
    // (never under `mu`).
    std::mutex notify_mu;
    std::condition_variable notify_cv;
    std::set<std::string> changed;
    bool notify_exit = false;
    std::thread notifier;

    // Sends the webhooks of finished plans; null without a webhook sender. Set before the other
    // threads start (and the store's change listener); stopped by stop().
    std::unique_ptr<WebhookDelivery> delivery;

    // The background work (server/maintenance/background_loop.h), each a pass on a loop of its
    // own: the lease rescuer, the retention purger (durable stores), and with webhooks the
    // delivery loop and its lease rescuer. Started by the constructor, stopped by stop(); the
    // passes use the state directly, which outlives them.
    std::unique_ptr<LeaseRescuer> rescuer;
    std::unique_ptr<RetentionPurger> purger;
    std::unique_ptr<DeliveryLeaseRescuer> delivery_rescuer;
    std::vector<std::unique_ptr<BackgroundLoop>> loops;  // in start order
    BackgroundLoop* delivery_loop = nullptr;             // one of `loops`, with webhooks

    // A plan may have finished: its webhook is due.
    void wake_delivery() {
      if (delivery_loop) delivery_loop->wake();
    }

    void wake_workers() {
      {
        std::lock_guard<std::mutex> lock(mu);
        ++work_generation;
      }
      work_cv.notify_all();
    }

    void note_change(const std::string& id) {
      {
        std::lock_guard<std::mutex> lock(notify_mu);
        changed.insert(id);
      }
      notify_cv.notify_one();
    }

    // Fires the watches of plan `id` that have not seen its current version.
    void refresh_watches(const std::string& id) {
      {
        std::lock_guard<std::mutex> lock(mu);
        if (!watches.count(id)) return;
      }
      std::optional<PlanRecord> record;
      try {
        record = store->get(id);
      } catch (const StoreUnavailable&) {
        return;  // the next poll tries again
      }
      std::vector<std::shared_ptr<WatchState>> due;
      {
        std::lock_guard<std::mutex> lock(mu);
        auto it = watches.find(id);
        if (it == watches.end()) return;
        std::erase_if(it->second, [&](Watcher& w) {
          if (w.state.use_count() == 1) return true;  // its handle is gone
          if (!record || record->version > w.seen_version) {
            due.push_back(std::move(w.state));
            return true;
          }
          return is_finished(record->status);  // seen its final version: nothing will change
        });
        if (it->second.empty()) watches.erase(it);
      }
      for (auto& w : due) w->fire(record);
    }

    // The prepared request of plan `id`, from the cache or prepared now from its stored form
    // (throws as api::prepare_stored_optimization does).
    std::shared_ptr<const api::PreparedPlan> prepared_plan(const std::string& id, const json& request) {
      {
        std::lock_guard<std::mutex> lock(mu);
        for (const auto& [plan_id, plan] : prepared)
          if (plan_id == id) return plan;
      }
      auto plan = std::make_shared<const api::PreparedPlan>(api::prepare_stored_optimization(request));
      remember_prepared(id, plan);
      return plan;
    }

    void remember_prepared(const std::string& id, std::shared_ptr<const api::PreparedPlan> plan) {
      std::lock_guard<std::mutex> lock(mu);
      prepared.emplace_back(id, std::move(plan));
      if (prepared.size() > kPreparedCacheSize) prepared.pop_front();
    }

    // Runs a write of a claimed task until the store answers it; while the store cannot be reached,
    // tries again every poll_interval until the threads exit (nullopt: given up; the lease expires
    // and the task is planned again).
    std::optional<TaskWrite> write_task(const std::function<TaskWrite()>& write) {
      for (;;) {
        try {
          return write();
        } catch (const StoreUnavailable& e) {
          spdlog::warn("plan store unavailable, retrying: {}", e.what());
        }
        std::unique_lock<std::mutex> lock(mu);
        if (work_cv.wait_for(lock, options.poll_interval, [&] { return threads_exit; })) return std::nullopt;
      }
    }

    // A task claimed while the service stopped: back to the queue (durable store) or its plan
    // cancelled, as stop() does with the running ones.
    void give_back(const TaskRef& task) {
      try {
        if (store->durable()) {
          store->release(task);
        } else if (auto r = store->cancel(task.plan_id); r && r->status == PlanStatus::kCancelled) {
          std::lock_guard<std::mutex> lock(mu);
          ++cancelled;
        }
      } catch (const StoreUnavailable&) {
        // The lease expires and the task is rescued.
      }
      note_change(task.plan_id);
    }

    std::chrono::seconds retry_after(const QueueCounts& counts) const {
      // Time until the oldest queued plan starts, at most: the tasks ahead of it over the threads.
      std::lock_guard<std::mutex> lock(mu);
      const std::size_t ahead = std::max<std::size_t>(counts.running_tasks + counts.queued_tasks, 1);
      const double per_task = task_seconds > 0.0 ? task_seconds : 1.0;
      const double estimate = per_task * static_cast<double>(ahead) / static_cast<double>(std::max(options.threads, 1));
      return std::chrono::seconds(static_cast<long long>(std::clamp(std::ceil(estimate), 1.0, 3600.0)));
    }
  };

  std::shared_ptr<State> state;

  // One worker's optimization, on a task thread: its plan or its failure.
  struct WorkerRun {
    std::optional<json> plan;
    std::optional<json> error;  // the plan's problem document
    double cpu_seconds = 0.0, wall_seconds = 0.0;
  };
  static WorkerRun run_worker(const api::PreparedPlan& prepared, LocalRun& run);
  static void run_task(State& s, ClaimedTask task);
  static void finish_task(State& s, const LocalRun& run, const api::PreparedPlan& prepared, WorkerRun result);
  static void worker_loop(std::shared_ptr<State> s);
  static void supervise(State& s, LocalRun& run, Clock::time_point now);
  static void supervisor_loop(std::shared_ptr<State> s);
  // The loops of `loops`: made before the store's listener, started last by the constructor,
  // stopped last by stop().
  // Made before the store's change listener can call wake_delivery() (delivery_loop is set once,
  // before any thread reads it); started last.
  static void make_background_work(State& s);
  static void start_background_work(State& s);
  static void stop_background_work(State& s);
  static void notifier_loop(std::shared_ptr<State> s);
};

}  // namespace vigil::server
