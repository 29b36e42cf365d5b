#include "server/plans/plan_service_impl.h"

namespace vigil::server {

PlanService::PlanService(const PlanServiceOptions& options) : impl_(std::make_unique<Impl>()) {
  if (options.threads < 1) throw std::invalid_argument("PlanService needs at least one thread");
  if (options.heartbeat >= options.lease)
    throw std::invalid_argument("PlanService needs a heartbeat shorter than the lease");
  // spdlog builds its registry and default logger on first use, inside libspdlog.so, which the
  // thread sanitizer cannot see into: were a worker thread the first to log, the others would read
  // the logger without a visible happens-before. Building it here, before any thread starts, makes
  // every thread's first log ordered after it.
  spdlog::default_logger_raw();
  // The same holds for the tz database's list of zones (api/wall_clock.h), which libdate-tz reads
  // on the first lookup: the workers, and the HTTP server's request threads (started after this
  // service), parse requests naming a zone.
  if (api::WallClock::load_zones() == 0)
    spdlog::warn("no tz database in /usr/share/zoneinfo (Debian package tzdata): requests naming a time zone "
                 "are refused");
  auto s = std::make_shared<Impl::State>();
  impl_->state = s;
  s->options = options;
  s->store = options.store ? options.store : std::make_shared<InMemoryPlanStore>(options.retained_plans);
  s->lease = Lease{lease_owner(), options.lease};
  if (options.webhook_sender) {
    // The delivery loop ends in stop(), before the state can go: it may use the state directly.
    const auto changed = [state = s.get()](const std::string& plan_id) { state->note_change(plan_id); };
    s->delivery = std::make_unique<WebhookDelivery>(s->store, options.webhook_sender, options.webhook_delivery,
                                                    s->lease.owner, changed);
  }
  Impl::make_background_work(*s);
  s->store->set_change_listener([weak = std::weak_ptr<Impl::State>(s)](const std::string& plan_id) {
    if (auto state = weak.lock()) {
      state->note_change(plan_id);
      state->wake_workers();   // a new plan, or tasks queued again
      state->wake_delivery();  // or a plan finished there
    }
  });

  s->notifier = std::thread(&Impl::notifier_loop, s);
  std::lock_guard<std::mutex> lock(s->mu);
  for (int i = 0; i < options.threads; ++i) s->threads.emplace_back(&Impl::worker_loop, s);
  s->threads.emplace_back(&Impl::supervisor_loop, s);
  s->accepting = true;
  Impl::start_background_work(*s);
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
                                  const Owner& owner, const std::optional<std::string>& default_callback_url,
                                  const std::string& trace_id) {
  auto& s = impl_->state;
  const auto earlier_plan = [&](const StoredPlan& earlier) -> SubmitOutcome {
    if (api::without_resolved_states(earlier.request) != request) return IdempotencyConflict{earlier.record.id};
    return Submitted{earlier.record, true};
  };
  try {
    // Validation first, off any lock: an invalid request never becomes a record. A refused earlier
    // plan answers before the request's other errors.
    std::optional<SubmitOutcome> refusal;
    const api::EarlierPlanLookup lookup = [&](const std::string& plan_id) -> std::optional<api::EarlierPlan> {
      std::optional<PlanRecord> record = s->store->get(plan_id);
      if (!record) return std::nullopt;
      if (!visible_to(*record, owner)) {
        if (!refusal) refusal = EarlierPlanNotFound{plan_id};
        return std::nullopt;
      }
      if (!is_finished(record->status)) {
        if (!refusal) refusal = EarlierPlanUnfinished{std::move(*record)};
        return std::nullopt;
      }
      if (record->status != PlanStatus::kSucceeded) return std::nullopt;
      std::optional<json> stored_request = s->store->request(plan_id);
      std::optional<json> result = s->store->result(plan_id);
      if (!stored_request || !result) return std::nullopt;  // removed meanwhile
      return api::EarlierPlan{std::move(*stored_request), std::move(*result)};
    };
    std::shared_ptr<const api::PreparedPlan> prepared;
    try {
      prepared = std::make_shared<const api::PreparedPlan>(api::prepare_continued_optimization(request, lookup));
    } catch (const api::InvalidRequest&) {
      if (refusal) return *refusal;
      throw;
    }
    const std::optional<std::string> callback_url =
        prepared->request.callback_url ? prepared->request.callback_url : default_callback_url;
    if (callback_url) {
      const std::optional<std::string> refused =
          s->options.webhook_sender ? s->options.webhook_sender->refusal(*callback_url)
                                    : std::optional<std::string>("webhooks are not enabled on this server");
      if (refused) throw api::InvalidRequest({{"/callback/url", *refused}});
    }
    if (idempotency_key)
      if (std::optional<StoredPlan> earlier = s->store->find_by_idempotency_key(owner, *idempotency_key))
        return earlier_plan(*earlier);
    {
      std::lock_guard<std::mutex> lock(s->mu);
      if (!s->accepting) return ServiceUnavailable{};
    }
    const QueueCounts counts = s->store->counts();
    if (counts.queued_plans >= s->options.queue_limit) return QueueFull{s->retry_after(counts)};

    PlanRecord r;
    r.id = new_plan_id();
    r.status = PlanStatus::kQueued;
    r.workers_total = prepared->worker_count();
    r.workers = fresh_workers(*prepared);
    r.created_at = unix_now();
    r.version = 1;
    r.owner = owner;
    if (callback_url) {
      r.callback.emplace();
      r.callback->url = *callback_url;
      r.callback->trace_id = trace_id;
    }
    // The store makes concurrent submissions with one key (from any process) one plan.
    const InsertOutcome inserted = s->store->insert(r, api::with_resolved_states(request, *prepared), idempotency_key);
    if (const auto* exists = std::get_if<KeyExists>(&inserted)) return earlier_plan(exists->earlier);
    s->remember_prepared(r.id, std::move(prepared));
    s->wake_workers();
    return Submitted{r, false};
  } catch (const StoreUnavailable& e) {
    spdlog::warn("plan store unavailable, plan refused: {}", e.what());
    return StoreDown{kStoreRetryAfter};
  }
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
  std::optional<PlanRecord> before = s->store->get(id);
  if (!before) return PlanNotFound{};
  if (is_finished(before->status)) return AlreadyFinished{std::move(*before)};
  std::optional<PlanRecord> r = s->store->cancel(id);
  if (!r) return PlanNotFound{};
  if (r->status != PlanStatus::kCancelled) return AlreadyFinished{std::move(*r)};  // it finished meanwhile
  s->wake_delivery();
  {
    // This process's optimizers of the plan stop at their next iteration; wait for them.
    std::unique_lock<std::mutex> lock(s->mu);
    ++s->cancelled;
    const auto runs_of_plan = [&] {
      return std::any_of(s->runs.begin(), s->runs.end(), [&](const auto& run) { return run->ref.plan_id == id; });
    };
    for (const auto& run : s->runs)
      if (run->ref.plan_id == id) run->cancel = true;
    s->done_cv.wait_for(lock, s->options.cancel_wait, [&] { return !runs_of_plan(); });
  }
  s->note_change(id);
  return Cancelled{std::move(*r)};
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
  {
    std::lock_guard<std::mutex> lock(s->mu);
    auto& watchers = s->watches[id];
    std::erase_if(watchers, [](const Watcher& x) { return x.state.use_count() == 1; });  // handles gone
    watchers.push_back({std::move(w), seen_version});
  }
  s->note_change(id);  // compares the current version, from the notifier thread
  return handle;
}

PlanServiceMetrics PlanService::metrics() const {
  auto& s = impl_->state;
  PlanServiceMetrics m;
  {
    std::lock_guard<std::mutex> lock(s->mu);
    m.succeeded = s->succeeded;
    m.failed = s->failed;
    m.cancelled = s->cancelled;
    m.optimizer_seconds = s->optimizer_seconds;
  }
  try {
    const QueueCounts counts = s->store->counts();
    m.queue_depth = counts.queued_plans;
    m.running = counts.running_plans;
  } catch (const StoreUnavailable&) {
    // Unknown while the store cannot be reached: reported as 0 (readiness says why).
  }
  return m;
}

bool PlanService::ready() const {
  auto& s = impl_->state;
  {
    std::lock_guard<std::mutex> lock(s->mu);
    if (!s->accepting || s->threads.empty()) return false;
  }
  return s->store->available();
}

bool PlanService::store_available() const { return impl_->state->store->available(); }

namespace {

// Cancels every queued and running plan of `store`; answers the ids of those it cancelled.
std::vector<std::string> cancel_unfinished(PlanStore& store) {
  std::vector<std::string> cancelled;
  for (PlanStatus status : {PlanStatus::kQueued, PlanStatus::kRunning}) {
    std::optional<PlanKey> after;
    do {
      const PlanPage page = store.list(status, 1000, after, std::nullopt);
      for (const PlanRecord& r : page.items)
        if (auto c = store.cancel(r.id); c && c->status == PlanStatus::kCancelled) cancelled.push_back(r.id);
      after = page.next_cursor ? decode_cursor(*page.next_cursor) : std::nullopt;
    } while (after);
  }
  return cancelled;
}

}  // namespace

void PlanService::stop(std::chrono::milliseconds grace) {
  auto& s = impl_->state;
  const auto deadline = Clock::now() + grace;
  std::vector<std::shared_ptr<LocalRun>> runs;
  {
    std::lock_guard<std::mutex> lock(s->mu);
    if (s->stopped) return;
    s->stopped = true;
    s->accepting = false;
    s->threads_exit = true;  // no new claims
    runs = s->runs;
  }
  s->work_cv.notify_all();
  std::set<std::string> plans;
  try {
    if (s->store->durable()) {
      for (const auto& run : runs) s->store->release(run->ref);  // the next process plans them
    } else {
      const std::vector<std::string> cancelled = cancel_unfinished(*s->store);
      plans.insert(cancelled.begin(), cancelled.end());
      std::lock_guard<std::mutex> lock(s->mu);
      s->cancelled += cancelled.size();
    }
  } catch (const StoreUnavailable& e) {
    spdlog::warn("plan store unavailable while stopping; running tasks are rescued after their lease: {}", e.what());
  }
  for (const auto& run : runs) {
    run->cancel = true;
    plans.insert(run->ref.plan_id);
  }
  for (const std::string& id : plans) s->note_change(id);

  std::unique_lock<std::mutex> lock(s->mu);
  const bool idle = s->done_cv.wait_until(lock, deadline, [&] { return s->runs.empty(); });
  std::vector<std::thread> threads = std::move(s->threads);
  s->threads.clear();
  lock.unlock();
  for (std::thread& t : threads) {
    if (idle) t.join();
    else t.detach();  // still in an optimization past the grace period; it holds the state it needs
  }
  Impl::stop_background_work(*s);
}

}  // namespace vigil::server
