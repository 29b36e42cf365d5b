#include "server/plan_service.h"

#include <sys/random.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <limits>
#include <mutex>
#include <random>
#include <stdexcept>
#include <thread>
#include <unordered_map>
#include <utility>

#include "api/iso_time.h"
#include "api/optimize.h"
#include "api/problem.h"
#include "server/plan_store.h"

namespace vigil::server {

using nlohmann::json;

const char* to_string(PlanStatus status) {
  switch (status) {
    case PlanStatus::kQueued: return "queued";
    case PlanStatus::kRunning: return "running";
    case PlanStatus::kSucceeded: return "succeeded";
    case PlanStatus::kFailed: return "failed";
    case PlanStatus::kCancelled: return "cancelled";
  }
  return "unknown";
}

std::optional<PlanStatus> parse_plan_status(const std::string& text) {
  for (PlanStatus s : {PlanStatus::kQueued, PlanStatus::kRunning, PlanStatus::kSucceeded, PlanStatus::kFailed,
                       PlanStatus::kCancelled})
    if (text == to_string(s)) return s;
  return std::nullopt;
}

json status_document(const PlanRecord& r) {
  const auto time_or_null = [](const std::optional<double>& t) -> json {
    return t ? json(api::format_iso_time(*t, 0)) : json(nullptr);
  };
  json workers = json::array();
  for (const WorkerProgress& w : r.workers)
    workers.push_back({{"id", w.id},
                       {"iteration", w.iteration},
                       {"objective", w.objective && std::isfinite(*w.objective) ? json(*w.objective) : json(nullptr)}});
  json doc = {{"id", r.id},
              {"status", to_string(r.status)},
              {"progress", {{"workers_done", r.workers_done}, {"workers_total", r.workers_total}, {"workers", workers}}},
              {"created_at", api::format_iso_time(r.created_at, 0)},
              {"started_at", time_or_null(r.started_at)},
              {"finished_at", time_or_null(r.finished_at)}};
  if (r.status == PlanStatus::kFailed && r.error) doc["error"] = *r.error;
  return doc;
}

namespace {

using Clock = std::chrono::steady_clock;

// Unix time in whole microseconds (the precision of list cursors).
double unix_now() {
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(
                      std::chrono::system_clock::now().time_since_epoch())
                      .count();
  return static_cast<double>(us) / 1e6;
}

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

double thread_cpu_seconds() {
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0.0;
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

// 128 bits from the kernel's CSPRNG (getrandom, i.e. /dev/urandom), as 32 lowercase hex digits.
std::string new_plan_id() {
  unsigned char bytes[16];
  std::size_t got = 0;
  while (got < sizeof bytes) {
    const ssize_t n = getrandom(bytes + got, sizeof bytes - got, 0);
    if (n > 0) {
      got += static_cast<std::size_t>(n);
    } else if (n < 0 && errno != EINTR) {
      std::random_device device("/dev/urandom");  // same source, through the standard library
      for (; got < sizeof bytes; ++got) bytes[got] = static_cast<unsigned char>(device());
    }
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string id(32, '0');
  for (std::size_t i = 0; i < sizeof bytes; ++i) {
    id[2 * i] = kHex[bytes[i] >> 4];
    id[2 * i + 1] = kHex[bytes[i] & 15];
  }
  return id;
}

// A worker's failure as the plan's problem document: the pointer names the worker.
json worker_problem(const api::ProblemError& e, int worker, const std::string& worker_id) {
  json p = e.to_json();
  const std::string pointer = api::pointer_append("/workers", static_cast<std::size_t>(worker));
  for (json& err : p["errors"])
    if (err.value("pointer", "").empty()) err["pointer"] = pointer;
  p["detail"] = "worker \"" + worker_id + "\": " + p.value("detail", std::string(e.what()));
  return p;
}

// A plan's failure that is vigil's fault; `worker` -1: not one worker's.
json internal_problem(const std::string& what, int worker, const std::string& worker_id) {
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

WorkerProgress fresh_progress(const std::string& id) {
  WorkerProgress w;
  w.id = id;
  return w;
}

// A plan's workers before any has started.
std::vector<WorkerProgress> fresh_workers(const api::PreparedPlan& prepared) {
  std::vector<WorkerProgress> workers;
  for (int i = 0; i < prepared.worker_count(); ++i) workers.push_back(fresh_progress(prepared.worker_id(i)));
  return workers;
}

struct ProgressSlot {
  std::atomic<int> iteration{0};
  std::atomic<double> objective{std::numeric_limits<double>::quiet_NaN()};
};

// A plan that is queued or running in this process.
struct Job {
  PlanRecord record;  // authoritative; written through to the store at every version
  std::shared_ptr<const api::PreparedPlan> prepared;
  std::vector<std::optional<json>> results;  // per worker
  std::unique_ptr<ProgressSlot[]> slots;     // per worker, written by the optimizer threads
  std::atomic<bool> cancel{false};           // polled by the optimizers
  std::atomic<std::int64_t> last_publish_ns{0};
  int next_worker = 0;      // workers not yet handed to a thread: [next_worker, workers_total)
  int running_tasks = 0;
  bool interrupted = false;       // by stop()
  bool finalized = false;
  std::optional<json> error;
  std::vector<std::shared_ptr<WatchState>> watchers;
};

}  // namespace

// All the service's state. Shared with its threads, so that a thread stop() gives up on (detaches)
// can still finish safely.
struct PlanService::Impl {
  struct State {
    PlanServiceOptions options;
    std::shared_ptr<PlanStore> store;

    mutable std::mutex mu;
    std::condition_variable work_cv;  // tasks for the CPU threads, or stop
    std::condition_variable done_cv;  // a plan finished, or a thread went idle
    std::unordered_map<std::string, std::shared_ptr<Job>> live;
    std::deque<std::shared_ptr<Job>> dispatch;  // plans with workers not yet started, FIFO
    std::size_t queued = 0, running = 0;        // plans by status
    int busy_threads = 0;
    std::uint64_t succeeded = 0, failed = 0, cancelled = 0;
    double optimizer_seconds = 0.0;
    double task_seconds = 0.0;  // moving average of one worker's wall time, 0 before the first
    bool accepting = false, stopped = false, threads_exit = false;
    std::vector<std::thread> threads;

    // Watch notifications run on their own thread, never under `mu`.
    std::mutex notify_mu;
    std::condition_variable notify_cv;
    std::deque<std::pair<std::shared_ptr<WatchState>, std::optional<PlanRecord>>> notify_queue;
    bool notify_exit = false;
    std::thread notifier;

    // --- everything below runs with `mu` held ---

    void enqueue_notification(std::shared_ptr<WatchState> w, std::optional<PlanRecord> record) {
      {
        std::lock_guard<std::mutex> lock(notify_mu);
        notify_queue.emplace_back(std::move(w), std::move(record));
      }
      notify_cv.notify_one();
    }

    void fire_watchers(Job& job) {
      for (auto& w : job.watchers)
        if (w.use_count() > 1) enqueue_notification(std::move(w), job.record);  // else: handle gone
      job.watchers.clear();
    }

    void copy_progress(Job& job) {
      for (int i = 0; i < job.record.workers_total; ++i) {
        WorkerProgress& w = job.record.workers[i];
        w.iteration = job.slots[i].iteration.load(std::memory_order_relaxed);
        const double o = job.slots[i].objective.load(std::memory_order_relaxed);
        w.objective = std::isnan(o) ? std::nullopt : std::optional<double>(o);
      }
    }

    // A new version of an unfinished record.
    void publish(Job& job) {
      copy_progress(job);
      ++job.record.version;
      job.last_publish_ns.store(steady_ns(), std::memory_order_relaxed);
      store->update(job.record);
      fire_watchers(job);
    }

    void remove_from_dispatch(const std::shared_ptr<Job>& job) {
      dispatch.erase(std::remove(dispatch.begin(), dispatch.end(), job), dispatch.end());
      job->next_worker = job->record.workers_total;
    }

    // Ends a plan that has no running task: succeeded, failed, cancelled, or (interrupted by
    // stop() on a durable store) queued again for the next start.
    void finalize(const std::shared_ptr<Job>& job) {
      Job& j = *job;
      if (j.finalized) return;
      j.finalized = true;
      remove_from_dispatch(job);
      const PlanStatus before = j.record.status;
      if (before == PlanStatus::kQueued) --queued;
      if (before == PlanStatus::kRunning) --running;
      copy_progress(j);
      ++j.record.version;

      if (j.interrupted && !j.error && store->durable()) {
        // Not cancelled by anyone: the next start plans it again from scratch.
        j.record.status = PlanStatus::kQueued;
        j.record.started_at.reset();
        j.record.workers_done = 0;
        for (WorkerProgress& w : j.record.workers) w = fresh_progress(w.id);
        store->update(j.record);
      } else {
        std::optional<json> result;
        if (!j.error && !j.cancel.load() && j.record.workers_done == j.record.workers_total) {
          try {
            std::vector<json> workers;
            for (auto& r : j.results) workers.push_back(std::move(*r));
            result = api::assemble_plan(*j.prepared, std::move(workers));
          } catch (const std::exception& e) {
            j.error = internal_problem(std::string("assembling the plan: ") + e.what(), -1, "");
          }
        }
        j.record.finished_at = unix_now();
        if (result) {
          j.record.status = PlanStatus::kSucceeded;
          ++succeeded;
        } else if (j.error) {
          j.record.status = PlanStatus::kFailed;
          j.record.error = j.error;
          ++failed;
        } else {
          j.record.status = PlanStatus::kCancelled;
          ++cancelled;
        }
        store->finish(j.record, std::move(result));
      }
      j.results.clear();
      fire_watchers(j);
      live.erase(j.record.id);
      done_cv.notify_all();
    }

    std::chrono::seconds retry_after() const {
      // Time until the oldest queued plan starts: the workers ahead of it over the threads.
      std::size_t ahead = static_cast<std::size_t>(busy_threads);
      for (const auto& job : dispatch) {
        if (job->record.status == PlanStatus::kQueued) break;
        ahead += static_cast<std::size_t>(job->record.workers_total - job->next_worker);
      }
      const double per_task = task_seconds > 0.0 ? task_seconds : 1.0;
      const double estimate = per_task * static_cast<double>(std::max<std::size_t>(ahead, 1)) /
                              static_cast<double>(std::max(options.threads, 1));
      return std::chrono::seconds(static_cast<long long>(std::clamp(std::ceil(estimate), 1.0, 3600.0)));
    }

    // Makes `record` (with its request) a queued job.
    std::shared_ptr<Job> enqueue(PlanRecord record, std::shared_ptr<const api::PreparedPlan> prepared) {
      auto job = std::make_shared<Job>();
      const int n = record.workers_total;
      job->record = std::move(record);
      job->prepared = std::move(prepared);
      job->results.resize(n);
      job->slots = std::make_unique<ProgressSlot[]>(n);
      live.emplace(job->record.id, job);
      dispatch.push_back(job);
      ++queued;
      work_cv.notify_all();
      return job;
    }
  };

  std::shared_ptr<State> state;

  // One worker's optimization, on a plan thread without the lock: its plan or its failure.
  struct WorkerRun {
    std::optional<json> plan;
    std::optional<json> error;  // the plan's problem document
    double cpu_seconds = 0.0, wall_seconds = 0.0;
  };
  static WorkerRun run_worker(State& state, Job& job, int w, const std::string& worker_id);
  static void worker_loop(std::shared_ptr<State> s);
  static void notifier_loop(std::shared_ptr<State> s);
};

void PlanService::Impl::notifier_loop(std::shared_ptr<State> s) {
  for (;;) {
    std::unique_lock<std::mutex> lock(s->notify_mu);
    s->notify_cv.wait(lock, [&] { return s->notify_exit || !s->notify_queue.empty(); });
    if (s->notify_queue.empty()) return;  // exiting, and everything delivered
    auto [watch, record] = std::move(s->notify_queue.front());
    s->notify_queue.pop_front();
    lock.unlock();
    watch->fire(std::move(record));
  }
}

PlanService::Impl::WorkerRun PlanService::Impl::run_worker(State& state, Job& job, int w,
                                                          const std::string& worker_id) {
  const std::int64_t interval_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(state.options.progress_interval).count();
  api::WorkerHooks hooks;
  hooks.cancel = &job.cancel;
  hooks.abandon_on_cancel = true;
  hooks.progress = [s = &state, j = &job, w, interval_ns](const PlanProgress& p) {
    j->slots[w].iteration.store(p.iteration, std::memory_order_relaxed);
    j->slots[w].objective.store(p.objective, std::memory_order_relaxed);
    const std::int64_t now = steady_ns();
    std::int64_t last = j->last_publish_ns.load(std::memory_order_relaxed);
    if (now - last < interval_ns) return;
    if (!j->last_publish_ns.compare_exchange_strong(last, now)) return;  // another worker publishes
    std::lock_guard<std::mutex> guard(s->mu);
    if (!j->finalized && !j->cancel.load() && j->record.status == PlanStatus::kRunning) s->publish(*j);
  };

  WorkerRun run;
  const double cpu_start = thread_cpu_seconds();
  const Clock::time_point wall_start = Clock::now();
  try {
    run.plan = api::plan_worker(*job.prepared, w, &hooks);
  } catch (const api::PlanCancelled&) {
    // abandoned: the plan is cancelled, failed or interrupted
  } catch (const api::ProblemError& e) {
    run.error = worker_problem(e, w, worker_id);
  } catch (const std::exception& e) {
    run.error = internal_problem(e.what(), w, worker_id);
  } catch (...) {
    run.error = internal_problem("unknown exception", w, worker_id);
  }
  run.cpu_seconds = thread_cpu_seconds() - cpu_start;
  run.wall_seconds = std::chrono::duration<double>(Clock::now() - wall_start).count();
  return run;
}

void PlanService::Impl::worker_loop(std::shared_ptr<State> s) {
  std::unique_lock<std::mutex> lock(s->mu);
  for (;;) {
    s->work_cv.wait(lock, [&] { return s->threads_exit || !s->dispatch.empty(); });
    if (s->threads_exit) return;
    std::shared_ptr<Job> job = s->dispatch.front();
    const int w = job->next_worker++;
    if (job->next_worker >= job->record.workers_total) s->dispatch.pop_front();
    ++job->running_tasks;
    ++s->busy_threads;
    if (job->record.status == PlanStatus::kQueued) {
      --s->queued;
      ++s->running;
      job->record.status = PlanStatus::kRunning;
      job->record.started_at = unix_now();
      s->publish(*job);
    }
    const std::string worker_id = job->record.workers[w].id;
    lock.unlock();

    WorkerRun run = run_worker(*s, *job, w, worker_id);

    lock.lock();
    --s->busy_threads;
    --job->running_tasks;
    s->optimizer_seconds += run.cpu_seconds;
    if (run.plan)
      s->task_seconds = s->task_seconds > 0.0 ? 0.8 * s->task_seconds + 0.2 * run.wall_seconds : run.wall_seconds;
    const bool stopping = job->cancel.load();
    if (run.plan && !stopping) {
      job->results[w] = std::move(run.plan);
      job->record.workers[w].done = true;
      ++job->record.workers_done;
    } else if (run.error && !stopping) {
      job->error = std::move(run.error);
      job->cancel = true;  // the plan has failed: its other workers need not finish
      s->remove_from_dispatch(job);
    }
    if (job->running_tasks == 0 &&
        (job->cancel.load() || job->record.workers_done == job->record.workers_total)) {
      s->finalize(job);
    } else if (!stopping && !job->cancel.load()) {
      s->publish(*job);  // a worker finished
    }
    s->done_cv.notify_all();
  }
}

PlanService::PlanService(const PlanServiceOptions& options) : impl_(std::make_unique<Impl>()) {
  if (options.threads < 1) throw std::invalid_argument("PlanService needs at least one thread");
  auto s = std::make_shared<Impl::State>();
  impl_->state = s;
  s->options = options;
  s->store = options.store ? options.store : std::make_shared<InMemoryPlanStore>(options.retained_plans);

  std::lock_guard<std::mutex> lock(s->mu);
  if (s->store->durable()) {
    // Plans accepted by an earlier process and not finished there: plan them again.
    for (StoredPlan& p : s->store->unfinished()) {
      PlanRecord r = std::move(p.record);
      try {
        auto prepared = std::make_shared<const api::PreparedPlan>(api::prepare_optimization(p.request));
        r.status = PlanStatus::kQueued;
        r.started_at.reset();
        r.finished_at.reset();
        r.error.reset();
        r.workers_done = 0;
        r.workers_total = prepared->worker_count();
        r.workers = fresh_workers(*prepared);
        ++r.version;
        s->store->update(r);
        s->enqueue(std::move(r), std::move(prepared));
      } catch (const std::exception& e) {
        r.status = PlanStatus::kFailed;
        r.finished_at = unix_now();
        r.error = internal_problem(std::string("re-queueing the stored plan: ") + e.what(), -1, "");
        ++r.version;
        s->store->finish(r, std::nullopt);
        ++s->failed;
      }
    }
  }
  s->notifier = std::thread(&Impl::notifier_loop, s);
  for (int i = 0; i < options.threads; ++i) s->threads.emplace_back(&Impl::worker_loop, s);
  s->accepting = true;
}

PlanService::~PlanService() {
  stop();
  auto& s = impl_->state;
  {
    std::lock_guard<std::mutex> lock(s->notify_mu);
    s->notify_exit = true;
  }
  s->notify_cv.notify_all();
  if (s->notifier.joinable()) s->notifier.join();
}

SubmitOutcome PlanService::submit(const json& request, const std::optional<std::string>& idempotency_key,
                                  const Owner& owner) {
  // Validation first, off the lock: an invalid request never becomes a record.
  auto prepared = std::make_shared<const api::PreparedPlan>(api::prepare_optimization(request));
  auto& s = impl_->state;
  std::lock_guard<std::mutex> lock(s->mu);
  if (idempotency_key) {
    // Under the lock, so that concurrent retries with one key make one plan.
    if (std::optional<StoredPlan> earlier = s->store->find_by_idempotency_key(owner, *idempotency_key)) {
      if (earlier->request != request) return IdempotencyConflict{earlier->record.id};
      auto live = s->live.find(earlier->record.id);
      return Submitted{live != s->live.end() ? live->second->record : earlier->record, true};
    }
  }
  if (!s->accepting) return ServiceUnavailable{};
  if (s->queued >= s->options.queue_limit) return QueueFull{s->retry_after()};

  PlanRecord r;
  do {
    r.id = new_plan_id();
  } while (s->live.count(r.id) || s->store->get(r.id));
  r.status = PlanStatus::kQueued;
  r.workers_total = prepared->worker_count();
  r.workers = fresh_workers(*prepared);
  r.created_at = unix_now();
  r.version = 1;
  r.owner = owner;
  s->store->insert(r, request, idempotency_key);
  s->enqueue(r, std::move(prepared));
  return Submitted{r, false};
}

std::optional<PlanRecord> PlanService::get(const std::string& id) const { return impl_->state->store->get(id); }

std::optional<json> PlanService::result(const std::string& id) const {
  auto& s = impl_->state;
  std::optional<PlanRecord> r = s->store->get(id);
  if (!r || r->status != PlanStatus::kSucceeded) return std::nullopt;
  return s->store->result(id);
}

CancelOutcome PlanService::cancel(const std::string& id) {
  auto& s = impl_->state;
  std::unique_lock<std::mutex> lock(s->mu);
  auto it = s->live.find(id);
  if (it == s->live.end()) {
    std::optional<PlanRecord> r = s->store->get(id);
    if (!r) return PlanNotFound{};
    if (is_finished(r->status)) return AlreadyFinished{std::move(*r)};
    // Left queued in a durable store by stop(): not live in this process, cancelled here.
    r->status = PlanStatus::kCancelled;
    r->finished_at = unix_now();
    ++r->version;
    s->store->finish(*r, std::nullopt);
    ++s->cancelled;
    return Cancelled{std::move(*r)};
  }
  std::shared_ptr<Job> job = it->second;
  job->cancel = true;
  s->remove_from_dispatch(job);
  if (job->running_tasks == 0) {
    s->finalize(job);
  } else {
    s->done_cv.wait_for(lock, s->options.cancel_wait, [&] { return job->finalized; });
  }
  return Cancelled{job->record};
}

PlanPage PlanService::list(std::optional<PlanStatus> status, std::size_t limit, const std::optional<PlanKey>& after,
                           const Owner& viewer) const {
  return impl_->state->store->list(status, std::clamp<std::size_t>(limit, 1, 1000), after, viewer);
}

std::unique_ptr<PlanService::Watch> PlanService::watch(const std::string& id, std::uint64_t seen_version,
                                                       std::function<void(std::optional<PlanRecord>)> notify) {
  auto w = std::make_shared<WatchState>();
  w->notify = std::move(notify);
  auto handle = std::make_unique<WatchHandle>(w);
  auto& s = impl_->state;
  std::lock_guard<std::mutex> lock(s->mu);
  auto it = s->live.find(id);
  if (it != s->live.end()) {
    Job& job = *it->second;
    if (job.record.version > seen_version) {
      s->enqueue_notification(std::move(w), job.record);
    } else {
      // Drop the watches whose handles are gone, then wait for the next version.
      std::erase_if(job.watchers, [](const std::shared_ptr<WatchState>& x) { return x.use_count() == 1; });
      job.watchers.push_back(std::move(w));
    }
  } else {
    std::optional<PlanRecord> r = s->store->get(id);
    if (!r || r->version > seen_version) s->enqueue_notification(std::move(w), std::move(r));
    // else: a finished (or, after stop(), parked) plan that was seen already: nothing will change.
  }
  return handle;
}

PlanServiceMetrics PlanService::metrics() const {
  auto& s = impl_->state;
  std::lock_guard<std::mutex> lock(s->mu);
  PlanServiceMetrics m;
  m.queue_depth = s->queued;
  m.running = s->running;
  m.succeeded = s->succeeded;
  m.failed = s->failed;
  m.cancelled = s->cancelled;
  m.optimizer_seconds = s->optimizer_seconds;
  return m;
}

bool PlanService::ready() const {
  auto& s = impl_->state;
  std::lock_guard<std::mutex> lock(s->mu);
  return s->accepting && !s->threads.empty();
}

void PlanService::stop(std::chrono::milliseconds grace) {
  auto& s = impl_->state;
  std::unique_lock<std::mutex> lock(s->mu);
  if (s->stopped) return;
  s->stopped = true;
  s->accepting = false;
  const auto deadline = Clock::now() + grace;
  std::vector<std::shared_ptr<Job>> jobs;
  for (auto& [id, job] : s->live) jobs.push_back(job);
  for (auto& job : jobs) {
    job->interrupted = true;
    job->cancel = true;
    s->remove_from_dispatch(job);
    if (job->running_tasks == 0) s->finalize(job);
  }
  const bool idle = s->done_cv.wait_until(lock, deadline, [&] { return s->busy_threads == 0; });
  s->threads_exit = true;
  s->work_cv.notify_all();
  std::vector<std::thread> threads = std::move(s->threads);
  s->threads.clear();
  lock.unlock();
  for (std::thread& t : threads) {
    if (idle)
      t.join();
    else
      t.detach();  // still in an optimization past the grace period; it holds the state it needs
  }
}

}  // namespace vigil::server
