#include "core/plan_optimizer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <optional>
#include <random>

#include <nlopt.h>

#include "core/internal/followable_light.h"
#include "core/internal/plan_context.h"
#include "core/internal/receding_horizon.h"
#include "core/plan_recovery.h"

namespace vigil {

namespace {

using Clock = std::chrono::steady_clock;

// The spans of the per-gap trials (Problem::focus): the free gaps that start within this many
// hours of the end of the trial's gap are searched with it, and the runs go on this many hours
// past the last of them. Measured on the bench's long rosters at 28 days against the whole-window
// trials they replace: 24 + 24 h fell 1.5-2.1 % short (night, rotating, 12-hour), 48 + 72 h still
// 1.5 % on the rotating roster, whose nights need most of its 8-day cycle of preparation;
// 144 + 96 h was within -0.3 % .. +0.6 % on every 3-28-day roster, at 1.6-2.4 times less CPU
// at 28 days (single plans, spans from just before the gap: see kSpanBackHours).
constexpr double kSpanFreeHours = 144.0;
constexpr double kSpanLookaheadHours = 96.0;
// ... and the span starts this many hours before the free gap before the trial's: the light and
// sleep that lead into the changed sleep are searched with it. Without it (span from the required
// wakefulness just before the gap) the paper's seven-night roster fell to -15.2 on average over
// vigil_ensemble_bench (tau + k 1e-12 h, k = 0 .. 5; one plan at -20.5) where the whole-window
// trials always reached -13.49, and fourteen nights 2.2 % short. With it, the ensemble means are
// within -0.4 .. +0.5 % of the previous release's on every bench roster of 7-28 days and every
// family roster, except the 14-day rotating roster: -1.1 % over sixteen plans
// (docs/benchmarks.md, "The search's spread"; kWholeWindowTrialsUpToDays now plans it without
// spans). It costs 15-25 % more CPU at 28 days.
constexpr double kSpanBackHours = 48.0;
// Plans searched whole up to this many days give every per-gap trial the whole window instead of
// its span. A span covers most of such a window (the hours before the previous gap, kSpanFreeHours
// of gaps after and kSpanLookaheadHours more), so at 14 days it saved only 9-23 % of the CPU, and
// the light and sleep it leaves out before it cost the 14-day rotating roster 1.6 % (ensemble means
// of six plans: 84.97 with spans, 86.31 without, 86.34 in the previous release). Without spans the
// 12-hour roster is 0.65 % lower (51.59 against 51.93; the previous release 51.89), the others
// within 0.4 %. 15 days takes in a two-week roster with a day before or after it; at 28 days spans
// are 1.4-2.0 times cheaper and within 0.5 % (15-28 days were not measured apart; the unseen
// 21-day rosters are within 0.4 %). Receding-horizon windows keep their spans (see span_trials).
constexpr double kWholeWindowTrialsUpToDays = 15.0;

// The optimization variables: per light group (followable_light.h: one cell, or consecutive cells
// of at least the minimum block) u = v / v_ref (v = lux^p, so u in [0, 1] for the brightest cell),
// then per intended episode its requested onset and wake [h]. While the problem is focused on a
// span (focus()), only the variables inside it are variables; the others keep their values.
class Problem {
 public:
  // `spans`: focus() focuses (span_trials below); off, every trial searches the whole window.
  Problem(const PlanContext& ctx, const PlanOptimizerOptions& o, bool spans)
      : ctx_(ctx),
        run_(ctx.run(o.optimization_step_hours, ctx.problem.duration_hours + 1)),
        gaps_(free_gaps(ctx.problem)),
        groups_(light_groups(ctx.problem)),
        spans_(spans) {
    for (const LightCell& c : ctx.problem.light)
      v_ref_ = std::max(v_ref_, TunableScheduleRun::drive_from_lux(c.max_lux, ctx.model));
    if (!(v_ref_ > 0)) v_ref_ = 1.0;
    unfocus();
  }

  // Variables <-> run input for a given structure (the intended episodes' gaps and kinds).
  std::vector<double> pack(const TunableInput& in) const {
    std::vector<double> z;
    for (int g : free_groups_) {
      double sum = 0.0;
      for (int c : groups_.cells[g]) sum += in.drive[c];
      z.push_back(sum / static_cast<double>(groups_.cells[g].size()) / v_ref_);
    }
    for (const IntendedEpisode& e : in.episodes) {
      if (!episode_free(e)) continue;
      z.push_back(e.onset);
      z.push_back(e.wake);
    }
    return z;
  }
  void unpack(const double* z, TunableInput& in) const {
    size_t i = 0;
    for (int g : free_groups_) {
      for (int c : groups_.cells[g]) in.drive[c] = z[i] * v_ref_;
      ++i;
    }
    for (IntendedEpisode& e : in.episodes) {
      if (!episode_free(e)) continue;
      e.onset = z[i++];
      e.wake = z[i++];
    }
  }
  void bounds(const TunableInput& in, std::vector<double>& lo, std::vector<double>& hi) const {
    lo.clear();
    hi.clear();
    // The wind-down caps of the episodes `in` leads to (they move with the onsets: recomputed for
    // every local run).
    std::vector<double> cap;
    if (ctx_.problem.light_advice.wind_down_hours > 0) {
      TunableInput scratch = in;
      make_light_followable(ctx_.problem, groups_, ctx_.model, effective(scratch), scratch.drive,
                            &cap);
    }
    const std::vector<double> z = pack(in);
    for (size_t i = 0; i < free_groups_.size(); ++i) {
      const std::vector<int>& cells = groups_.cells[free_groups_[i]];
      if (ctx_.problem.light[cells.back()].end <= frozen_until_ + 1e-9) {
        lo.push_back(z[i]);
        hi.push_back(z[i]);
        continue;
      }
      double min_lux = ctx_.problem.light[cells.front()].min_lux;
      double max_lux = ctx_.problem.light[cells.front()].max_lux;
      for (int k : cells) {
        min_lux = std::max(min_lux, ctx_.problem.light[k].min_lux);
        max_lux = std::min(max_lux, ctx_.problem.light[k].max_lux);
      }
      lo.push_back(TunableScheduleRun::drive_from_lux(min_lux, ctx_.model) / v_ref_);
      double top = TunableScheduleRun::drive_from_lux(max_lux, ctx_.model);
      if (!cap.empty()) top = std::min(top, cap[free_groups_[i]]);
      hi.push_back(std::max(lo.back(), top / v_ref_));
    }
    for (const IntendedEpisode& e : in.episodes) {
      if (!episode_free(e)) continue;
      const bool frozen = gaps_[e.gap].end <= frozen_until_ + 1e-9;
      for (int k = 0; k < 2; ++k) {
        lo.push_back(frozen ? (k ? e.wake : e.onset) : gaps_[e.gap].start);
        hi.push_back(frozen ? (k ? e.wake : e.onset) : gaps_[e.gap].end);
      }
    }
  }

  // The effective episodes of `base` over the whole window; keeps the states that `base` reaches
  // at every knot, from which focus() starts its spans.
  std::vector<PlannedEpisode> run_base(const TunableInput& base) {
    unfocus();
    std::vector<PlannedEpisode> eff;
    run_.forward(base, &eff, false);
    base_states_ = run_.knot_states();
    return eff;
  }

  // Focuses later runs on the span that the trials of free gap `gap` can change, from the state
  // that the last run_base() reached where the span starts: the variables are the light and sleep
  // from the start of the required wakefulness kSpanBackHours or more before the previous free
  // gap to the end of the last free gap that starts within kSpanFreeHours of the gap's end; the
  // runs cover that and kSpanLookaheadHours more. That is the terminal treatment: what a trial
  // does to the hours after the span is not seen by its search, only by whole_objective(), which
  // accepts or rejects what the search found.
  void focus(int gap) {
    if (!spans_) return;  // the whole window, every variable (span_trials)
    const std::vector<double>& knots = run_.knots();
    // The span starts kSpanBackHours before the previous free gap (the first gap: before itself) ...
    const double from = (gap > 0 ? gaps_[gap - 1].start : gaps_[gap].start) - kSpanBackHours;
    size_t first = 0;
    while (first + 1 < knots.size() && knots[first + 1] < from - 1e-9) ++first;
    // ... on a knot of required wakefulness, at the start of its stretch (knot 0 if none).
    while (first > 0 && !run_.in_required_wake(first)) --first;
    while (first > 0 && run_.in_required_wake(first - 1)) --first;
    size_t last_gap = static_cast<size_t>(gap);
    const double gap_end = gaps_[gap].end;
    while (last_gap + 1 < gaps_.size() && gaps_[last_gap + 1].start < gap_end + kSpanFreeHours)
      ++last_gap;
    const double free_until = gaps_[last_gap].end;
    size_t end = first + 1;
    while (end < run_.grid_steps() && knots[end] < free_until + kSpanLookaheadHours - 1e-9) ++end;
    run_.set_span(first, end, base_states_[first]);
    span_from_ = knots[first];
    span_until_ = free_until;
    set_free_groups();
  }
  void unfocus() {
    run_.clear_span();
    span_from_ = -std::numeric_limits<double>::infinity();
    span_until_ = std::numeric_limits<double>::infinity();
    set_free_groups();
  }
  bool focused() const { return std::isfinite(span_from_); }
  bool spans() const { return spans_; }
  // J over the whole window of `in`, which differs from the base of the focused span inside it
  // only: run from the span's start to the window's end.
  double whole_objective(const TunableInput& in) {
    const TunableScheduleRun::Span span = run_.span();  // first_knot 0 when not focused
    run_.set_span(span.first_knot, run_.grid_steps(), base_states_[span.first_knot], true);
    ++evaluations;
    const double J = run_.forward(in, nullptr, false);
    if (span.end_knot > 0) run_.set_span(span.first_knot, span.end_knot, span.start);
    else run_.clear_span();
    return J;
  }

  // J and its gradient with respect to the variables.
  double value_and_gradient(const double* z, double* grad, TunableInput& in) {
    unpack(z, in);
    ++evaluations;
    const double J = run_.forward(in, nullptr, grad != nullptr);
    if (grad) {
      const TunableGradient g = run_.gradient(in);
      size_t i = 0;
      for (int group : free_groups_) {
        grad[i] = 0.0;
        for (int c : groups_.cells[group]) grad[i] += g.drive[c] * v_ref_;
        ++i;
      }
      for (size_t e = 0; e < in.episodes.size(); ++e) {
        if (!episode_free(in.episodes[e])) continue;
        grad[i++] = g.onset[e];
        grad[i++] = g.wake[e];
      }
    }
    return J;
  }

  // The effective episodes of `in` become the requested ones (the projection onto the comfort
  // windows); intended episodes that did not happen are dropped, forced ones are adopted.
  // The episodes that happen when `in` is run (with their causes and drives).
  std::vector<PlannedEpisode> effective(const TunableInput& in) const {
    std::vector<PlannedEpisode> eff;
    run_.forward(in, &eff, false);
    return eff;
  }

  // (Focused, only the free gaps' episodes are replaced, and only the free light is changed.)
  TunableInput project(const TunableInput& in) {
    std::vector<PlannedEpisode> eff = effective(in);
    TunableInput out;
    out.drive = in.drive;
    for (const IntendedEpisode& e : in.episodes)
      if (!episode_free(e)) out.episodes.push_back(e);
    for (const PlannedEpisode& e : eff) {
      int gap = -1;
      for (size_t g = 0; g < gaps_.size(); ++g)
        if (e.onset >= gaps_[g].start - 1e-9 && e.onset < gaps_[g].end) gap = static_cast<int>(g);
      if (gap < 0) continue;
      const EpisodeKind kind = e.source >= 0 ? in.episodes[e.source].kind : EpisodeKind::kMain;
      const IntendedEpisode adopted{gap, e.onset, e.wake, kind};
      if (episode_free(adopted)) out.episodes.push_back(adopted);
    }
    std::stable_sort(out.episodes.begin(), out.episodes.end(),
                     [](const IntendedEpisode& a, const IntendedEpisode& b) {
                       return a.gap != b.gap ? a.gap < b.gap : a.onset < b.onset;
                     });
    if (!ctx_.problem.naps) out.episodes = drop_naps(ctx_.problem, out.episodes);
    // The light advice rules for the episodes as they happen (no-op for the free problem).
    if (has_light_advice_constraints(ctx_.problem)) {
      label_naps(ctx_.problem, eff);  // the wind-down is before main sleeps only
      make_light_followable(ctx_.problem, groups_, ctx_.model, eff, out.drive);
      if (focused())
        for (size_t c = 0; c < out.drive.size(); ++c)
          if (!group_free(groups_.group_of_cell[c])) out.drive[c] = in.drive[c];
    }
    return out;
  }

  // `in` with the light advice rules applied for the episodes `sleeps` it leads to.
  void make_followable(TunableInput& in, const std::vector<PlannedEpisode>& sleeps) const {
    make_light_followable(ctx_.problem, groups_, ctx_.model, sleeps, in.drive);
  }
  size_t light_variables() const { return free_groups_.size(); }
  // Every variable wholly before `t` keeps its value in later local runs (the recovery phase).
  void freeze_before(double t) { frozen_until_ = t; }

  // `in` with the light of every cell wholly inside the first half of one of its sleeps (`sleeps`:
  // effective(in)) set to the light of the last cell awake before it (within the cell's bounds).
  // Light does not reach a sleeper, so the objective at `in` stays the same; but when a later
  // onset frees those hours, the evening's light goes on into them instead of whatever the cells
  // held while asleep.
  TunableInput light_continued_into_sleep(const TunableInput& in,
                                          const std::vector<PlannedEpisode>& sleeps) const {
    TunableInput out = in;
    const std::vector<LightCell>& cells = ctx_.problem.light;
    for (const PlannedEpisode& e : sleeps) {
      size_t first = 0;  // the first cell that starts at or after the onset
      while (first < cells.size() && cells[first].start < e.onset - 1e-9) ++first;
      if (first == 0) continue;  // asleep from the window's start: no light before it
      const double light = in.drive[first - 1];
      const double middle = 0.5 * (e.onset + e.wake);
      for (size_t k = first; k < cells.size() && cells[k].end <= e.wake + 1e-9 &&
                             0.5 * (cells[k].start + cells[k].end) < middle;
           ++k)
        out.drive[k] =
            std::clamp(light, TunableScheduleRun::drive_from_lux(cells[k].min_lux, ctx_.model),
                       TunableScheduleRun::drive_from_lux(cells[k].max_lux, ctx_.model));
    }
    return out;
  }

  const PlanContext& context() const { return ctx_; }
  int evaluations = 0;  // forward runs so far (with or without the adjoint)

 private:
  const PlanContext& ctx_;
  mutable TunableScheduleRun run_;
  std::vector<FreeGap> gaps_;
  LightGroups groups_;
  double v_ref_ = 0.0;
  double frozen_until_ = -std::numeric_limits<double>::infinity();
  // The focused span's free hours [span_from_, span_until_] (infinite: not focused) and the light
  // groups wholly inside them.
  double span_from_ = 0.0, span_until_ = 0.0;
  std::vector<int> free_groups_;
  std::vector<TunableScheduleRun::SpanStart> base_states_;  // of the last run_base()
  bool spans_;  // focus() focuses (span_trials)

  bool group_free(int g) const {
    return ctx_.problem.light[groups_.cells[g].front()].start >= span_from_ - 1e-9 &&
           ctx_.problem.light[groups_.cells[g].back()].end <= span_until_ + 1e-9;
  }
  bool episode_free(const IntendedEpisode& e) const {
    return gaps_[e.gap].start >= span_from_ - 1e-9 && gaps_[e.gap].end <= span_until_ + 1e-9;
  }
  void set_free_groups() {
    free_groups_.clear();
    for (size_t g = 0; g < groups_.cells.size(); ++g)
      if (group_free(static_cast<int>(g))) free_groups_.push_back(static_cast<int>(g));
  }
};

// Shared state of a whole optimization: budget, progress, cancellation, best point.
struct Search {
  explicit Search(const PlanOptimizerOptions& options) : o(options) {}
  const PlanOptimizerOptions& o;
  int limit = o.max_total_iterations;  // iterations over all starts
  Clock::time_point started = Clock::now();
  int iterations = 0;
  double best = -std::numeric_limits<double>::infinity();
  TunableInput best_input;
  bool cancelled = false;
  bool hit_limit = false;

  bool should_stop() {
    if (o.cancel && o.cancel->load(std::memory_order_relaxed)) cancelled = true;
    if (iterations >= limit) hit_limit = true;
    return cancelled || iterations >= limit;
  }
  // The best point of the current local search (begin_local() resets it).
  double local_best = -std::numeric_limits<double>::infinity();
  TunableInput local_input;

  // While the problem is focused on a span (gap_by_gap), the values offered are of the span only:
  // they count for the local search, not as the window's best.
  bool span_only = false;

  void begin_local() { local_best = -std::numeric_limits<double>::infinity(); }
  void offer(double J, const TunableInput& in) {
    if (!span_only && J > best) {
      best = J;
      best_input = in;
    }
    if (J > local_best) {
      local_best = J;
      local_input = in;
    }
  }
  void tick() {
    ++iterations;
    if (o.progress) o.progress({iterations, best, days_planned, days_total});
  }
  double days_total = 0.0;  // the plan window's length, for the progress [days]
  // The progress's days planned: in the last per-gap pass, the days before the gap it searches
  // (what remains after it is the light-by-gradient-sign pass and the final pass).
  double days_planned = 0.0;
};

// --- the default method: MMA (NLopt, Svanberg's method of moving asymptotes) within bounds,
// re-projected between rounds. On these problems it reached better optima than NLopt's L-BFGS
// (89.47 vs 89.40 on the paper's cumulative day) with a similar number of evaluations. ---

struct NloptData {
  Problem* problem;
  Search* search;
  TunableInput* input;
  nlopt_opt opt;
  int local_evaluations;
  int budget;
};

double nlopt_objective(unsigned n, const double* z, double* grad, void* data) {
  NloptData& d = *static_cast<NloptData*>(data);
  const double J = d.problem->value_and_gradient(z, grad, *d.input);
  if (std::isfinite(J)) d.search->offer(J, *d.input);
  d.search->tick();
  ++d.local_evaluations;
  if (d.search->should_stop() || d.local_evaluations >= d.budget) nlopt_force_stop(d.opt);
  return std::isfinite(J) ? J : -1e30;
}

// One bound-constrained MMA run from `in`; returns the best point it found and whether it met
// its tolerance.
double bounded_run(Problem& problem, Search& search, TunableInput& in, int budget,
                   bool* converged) {
  std::vector<double> z = problem.pack(in), lo, hi;
  problem.bounds(in, lo, hi);
  for (size_t i = 0; i < z.size(); ++i) z[i] = std::clamp(z[i], lo[i], hi[i]);
  nlopt_opt opt = nlopt_create(NLOPT_LD_MMA, static_cast<unsigned>(z.size()));
  NloptData data{&problem, &search, &in, opt, 0, budget};
  nlopt_set_max_objective(opt, nlopt_objective, &data);
  nlopt_set_lower_bounds(opt, lo.data());
  nlopt_set_upper_bounds(opt, hi.data());
  nlopt_set_ftol_rel(opt, search.o.relative_tolerance);
  double f = 0.0;
  const nlopt_result r = nlopt_optimize(opt, z.data(), &f);
  nlopt_destroy(opt);
  *converged = r == NLOPT_FTOL_REACHED || r == NLOPT_XTOL_REACHED || r == NLOPT_SUCCESS;
  // NLopt leaves its best point in z; the objective callback has seen it too.
  problem.unpack(z.data(), in);
  return f;
}

// A local search from one start: MMA, then the projection of the requested times onto the
// effective ones (which restores gradients that a comfort limit had zeroed), until a round no
// longer improves.
double local_search(Problem& problem, Search& search, TunableInput& in, int budget,
                    bool* converged) {
  double previous = -std::numeric_limits<double>::infinity();
  *converged = false;
  for (int round = 0; round < 4 && budget > 0 && !search.should_stop(); ++round) {
    const int before = problem.evaluations;
    bool c = false;
    const double J = bounded_run(problem, search, in, budget, &c);
    budget -= problem.evaluations - before;
    in = problem.project(in);
    if (J <= previous + std::fabs(previous) * search.o.relative_tolerance * 10) {
      *converged = c;
      break;
    }
    previous = J;
    *converged = c;
  }
  return search.local_best;
}

// --- the paper's projected gradient descent ---

void gradient_descent(Problem& problem, Search& search, TunableInput in, bool* converged) {
  std::vector<double> etas = {0.0};
  for (int k = 0; k <= 60; ++k) etas.push_back(std::pow(10.0, -10.0 + 0.2 * k));
  *converged = false;
  for (int it = 0; it < search.o.max_iterations_per_start && !search.should_stop(); ++it) {
    in = problem.project(in);
    std::vector<double> z = problem.pack(in), g(z.size()), lo, hi;
    problem.bounds(in, lo, hi);
    const double J = problem.value_and_gradient(z.data(), g.data(), in);
    search.offer(J, in);
    double best_J = J, best_eta = 0.0;
    std::vector<double> trial(z.size());
    TunableInput scratch = in;
    for (double eta : etas) {
      if (eta == 0.0) continue;
      for (size_t i = 0; i < z.size(); ++i) trial[i] = std::clamp(z[i] + eta * g[i], lo[i], hi[i]);
      const double Jt = problem.value_and_gradient(trial.data(), nullptr, scratch);
      if (Jt > best_J) {
        best_J = Jt;
        best_eta = eta;
      }
    }
    search.tick();
    if (best_eta == 0.0 || best_J - J <= std::fabs(J) * search.o.relative_tolerance) {
      *converged = true;
      break;
    }
    for (size_t i = 0; i < z.size(); ++i) z[i] = std::clamp(z[i] + best_eta * g[i], lo[i], hi[i]);
    problem.unpack(z.data(), in);
    search.offer(best_J, in);
  }
}

// --- starts: sleep structures and light guesses ---

struct Start {
  std::string name;
  TunableInput input;
};

std::vector<IntendedEpisode> with_naps(const PlanProblem& p, std::vector<IntendedEpisode> eps) {
  const std::vector<FreeGap> gaps = free_gaps(p);
  for (size_t g = 0; g < gaps.size(); ++g) {
    if (!gaps[g].before_shift || gaps[g].end - gaps[g].start < 4.0) continue;
    const double nap_onset = gaps[g].end - 2.0;
    // Wake from the gap's earlier sleep in time for a nap to become possible.
    for (IntendedEpisode& e : eps)
      if (e.gap == static_cast<int>(g) && e.wake > nap_onset - 6.0)
        e.wake = std::max(e.onset + 1.0, nap_onset - 6.0);
    eps.push_back({static_cast<int>(g), nap_onset, gaps[g].end, EpisodeKind::kNap});
  }
  std::sort(eps.begin(), eps.end(), [](const IntendedEpisode& a, const IntendedEpisode& b) {
    return a.gap != b.gap ? a.gap < b.gap : a.onset < b.onset;
  });
  return eps;
}

std::vector<Start> make_starts(const PlanContext& ctx, const PlanOptimizerOptions& o) {
  const PlanProblem& p = ctx.problem;
  auto intervals = [](const PlanSchedule& s) {
    std::vector<Interval> v;
    for (const PlannedEpisode& e : s.episodes) v.push_back({e.onset, e.wake});
    return v;
  };
  std::vector<double> habitual;
  for (double lux : habitual_lux(p))
    habitual.push_back(TunableScheduleRun::drive_from_lux(lux, ctx.model));
  const PlanSchedule periodic = periodic_guess_schedule(p, o.optimization_step_hours);
  const PlanSchedule spontaneous = spontaneous_schedule(p, o.optimization_step_hours);
  std::vector<Start> starts;
  starts.push_back({"periodic guess", {habitual, intended_from_intervals(p, intervals(periodic))}});
  if (o.method == PlanMethod::kGradientDescent) {
    // The paper's runs: the periodic guess, with a late nap before each shift when naps are
    // allowed ("late nap begins when H = H+ and ends when H = H- or work time is reached").
    starts[0].input.episodes =
        p.naps ? with_naps(p, starts[0].input.episodes) : drop_naps(p, starts[0].input.episodes);
    return starts;
  }
  starts.push_back(
      {"spontaneous sleep", {habitual, intended_from_intervals(p, intervals(spontaneous))}});
  // No intended sleep: the worker sleeps only when D_v reaches 3.43 and wakes at 1.45 (or at the
  // next shift); the projection then adopts those episodes as intended ones.
  starts.push_back({"latest sleep", {habitual, {}}});
  if (p.naps) {
    starts.push_back(
        {"spontaneous sleep + naps",
         {habitual, with_naps(p, intended_from_intervals(p, intervals(spontaneous)))}});
    starts.push_back({"periodic guess + naps",
                      {habitual, with_naps(p, intended_from_intervals(p, intervals(periodic)))}});
  }
  if (!p.naps)
    for (Start& s : starts) s.input.episodes = drop_naps(p, s.input.episodes);
  if (o.single_start >= 0 && static_cast<size_t>(o.single_start) < starts.size())
    starts = {starts[static_cast<size_t>(o.single_start)]};
  // (A mid-range light start per structure was tried: it never won on the paper's scenarios and
  // doubled the cost.)
  return starts;
}

// The starts of a receding-horizon window after the first: the window before's plan over the
// overlap, with the latest sleep after it, or with the model's own sleep (habitual light) after it.
std::vector<Start> warm_starts(const PlanContext& ctx, const PlanOptimizerOptions& o,
                               const WindowScope& warm) {
  const PlanProblem& p = ctx.problem;
  std::vector<Start> starts = {{"previous window + latest sleep", *warm.overlap_plan}};
  std::vector<Interval> after;
  for (const PlannedEpisode& e : spontaneous_schedule(p, o.optimization_step_hours).episodes)
    if (e.onset >= warm.searched_until) after.push_back({e.onset, e.wake});
  TunableInput own = *warm.overlap_plan;
  for (const IntendedEpisode& e : intended_from_intervals(p, after)) own.episodes.push_back(e);
  std::sort(own.episodes.begin(), own.episodes.end(),
            [](const IntendedEpisode& a, const IntendedEpisode& b) {
              return a.gap != b.gap ? a.gap < b.gap : a.onset < b.onset;
            });
  if (!p.naps) own.episodes = drop_naps(p, own.episodes);
  starts.push_back({"previous window + spontaneous sleep", own});
  return starts;
}

// Successive halving over the starts: every start gets a short local search, the better half
// continues with twice the budget, and so on until one is left. Returns the last two candidates
// (the final pass may prefer the runner-up) and, through the pointers, whether the winner met its
// tolerance and which start it came from.
// A candidate for the final pass, with the name of the search that produced it (the report's
// `structure`).
struct NamedInput {
  TunableInput input;
  std::string name;
};

std::vector<NamedInput> successive_halving(Problem& problem, Search& search,
                                           const std::vector<Start>& starts, bool* converged,
                                           std::string* best_name) {
  struct Candidate {
    size_t start;
    TunableInput input;
    double J;
    bool converged;
  };
  std::vector<Candidate> pool, finalists;
  for (size_t i = 0; i < starts.size(); ++i) pool.push_back({i, starts[i].input, -INFINITY, false});
  int budget = std::max(10, search.o.max_iterations_per_start / 8);
  // A start alone (PlanOptimizerOptions::single_start) gets what a winner gets over the rounds of
  // five starts: 1 + 2 + 4 + 8 first-round budgets.
  if (starts.size() == 1) budget *= 15;
  *converged = true;
  bool first_round = true;
  while (!pool.empty() && !search.should_stop()) {
    for (Candidate& c : pool) {
      if (search.should_stop()) break;
      // A start whose local search met its tolerance stays where it is: a second run from the
      // same point only spends evaluations (measured: ~15% of the default's on the bench rosters).
      if (!first_round && c.converged) continue;
      const double before = search.best;
      search.begin_local();
      local_search(problem, search, c.input, budget, &c.converged);
      if (search.local_best > -std::numeric_limits<double>::infinity()) {
        c.J = search.local_best;
        c.input = problem.project(search.local_input);
      }
      if (search.best > before) *best_name = starts[c.start].name;
    }
    std::sort(pool.begin(), pool.end(),
              [](const Candidate& a, const Candidate& b) { return a.J > b.J; });
    if (pool.size() <= 2) finalists.assign(pool.begin(), pool.end());
    if (pool.size() == 1) {
      *converged = pool[0].converged;
      break;
    }
    pool.resize((pool.size() + 1) / 2);
    budget *= 2;
    first_round = false;
  }
  std::vector<NamedInput> out;
  for (const Candidate& c : finalists) out.push_back({c.input, starts[c.start].name});
  return out;
}

// The default's per-gap pass (see optimize_plan): per free gap, one structure (no intended sleep)
// with a short local search of this many evaluations.
constexpr int kLatestSleepBudget = 40;

// The default's last pass: from the best plan, every light cell at the bound its gradient points
// to (cells whose gradient is zero keep their light), then a local search of this many
// evaluations. The local search leaves most cells strictly inside their bounds where the objective
// is flat in them; this start reaches a neighbouring light basin (split shifts: gain 0.693 -> 0.805
// alertness h on the second family roster) for about a tenth of the default's cost.
constexpr int kSignLightBudget = 60;

// The recovery pass (the recovery term): from the best plan, the free gap after the last shift
// replaced by the habitual routine, with and without a short sleep first (after a night shift
// the worker sleeps a few hours, then stays up until the habitual bedtime), each with a local
// search of this many evaluations.
constexpr int kRecoveryBudget = 60;
constexpr double kRecoveryFirstSleepHours = 3.5;

// The two structures of the last free gap (empty when it has no room for a habitual night).
std::vector<std::vector<IntendedEpisode>> recovery_structures(const PlanProblem& p) {
  std::vector<std::vector<IntendedEpisode>> out;
  const std::vector<FreeGap> gaps = free_gaps(p);
  const std::optional<HabitualSleep> habitual = habitual_sleep(p);
  if (gaps.empty() || !habitual || p.shifts.empty() || !gaps.back().after_shift) return out;
  const int g = static_cast<int>(gaps.size()) - 1;
  const FreeGap& gap = gaps.back();
  std::vector<IntendedEpisode> nights;
  const double length = std::fmod(habitual->wake_clock - habitual->onset_clock + 24.0, 24.0);
  for (double m : local_midnights(p)) {
    const double onset = m + habitual->onset_clock, wake = onset + length;
    if (onset < gap.start + 1.0 || onset >= gap.end) continue;
    nights.push_back({g, onset, std::min(wake, gap.end), EpisodeKind::kMain});
  }
  if (nights.empty()) return out;
  out.push_back(nights);
  if (nights.front().onset - gap.start > kRecoveryFirstSleepHours + 6.0) {
    std::vector<IntendedEpisode> with_first = nights;
    with_first.insert(with_first.begin(),
                      {g, gap.start, gap.start + kRecoveryFirstSleepHours, EpisodeKind::kMain});
    out.push_back(with_first);
  }
  return out;
}

// The recovery phase for one plan: with `problem` frozen before the last free gap, a local search
// of the gap as it is, and one from each recovery structure; the best by the objective with the
// recovery term.
TunableInput recovery_tail(Problem& problem, Search& search, const TunableInput& in);

// `in` with its light at the bounds that the gradient of the objective at `in` points to.
TunableInput light_by_gradient_sign(Problem& problem, const TunableInput& in) {
  TunableInput out = in;
  std::vector<double> z = problem.pack(out), grad(z.size()), lo, hi;
  problem.bounds(out, lo, hi);
  problem.value_and_gradient(z.data(), grad.data(), out);
  for (size_t i = 0; i < problem.light_variables(); ++i)
    if (grad[i] != 0.0) z[i] = grad[i] > 0 ? hi[i] : lo[i];
  problem.unpack(z.data(), out);
  return out;
}

// --- the thorough method: the default's search, then every sleep structure of each free gap in
// turn, then random bang-bang light ---

// Sleep structures for one free gap: none; one to three sleeps where each gets at least
// kMinStructureSleepHours with kMinStructureWakeHours awake between them, placed early or late in
// their share of the gap; and, before a shift when naps are allowed, each of those followed by a
// two-hour nap that the shift ends. The forward run moves every onset and wake onto its comfort
// window, so the placements only need to start the local search in the right basin.
constexpr double kMinStructureSleepHours = 2.0;
constexpr double kMinStructureWakeHours = 4.0;
constexpr double kStructureNapHours = 2.0;

std::vector<std::vector<IntendedEpisode>> gap_structures(const FreeGap& g, int gap, bool naps) {
  std::vector<std::vector<IntendedEpisode>> out = {{}};
  const bool with_nap_options = naps && g.before_shift;
  for (bool nap : {false, true}) {
    if (nap && !with_nap_options) continue;
    // The main sleeps share [g.start, end); a nap takes the gap's last kStructureNapHours.
    const double end = nap ? g.end - kStructureNapHours - kMinStructureWakeHours : g.end;
    const IntendedEpisode nap_episode{gap, g.end - kStructureNapHours, g.end, EpisodeKind::kNap};
    if (nap && end - g.start < 0) continue;
    if (nap) out.push_back({nap_episode});
    for (int k = 1; k <= 3; ++k) {
      const double share = (end - g.start) / k;
      if (share < kMinStructureSleepHours + kMinStructureWakeHours) break;
      for (bool early : {true, false}) {
        std::vector<IntendedEpisode> eps;
        for (int i = 0; i < k; ++i) {
          const double a = g.start + share * i, b = a + share;
          const double sleep = std::max(kMinStructureSleepHours, 0.5 * share);
          eps.push_back(early ? IntendedEpisode{gap, a, a + sleep, EpisodeKind::kMain}
                              : IntendedEpisode{gap, b - sleep, b, EpisodeKind::kMain});
        }
        if (nap) eps.push_back(nap_episode);
        out.push_back(eps);
      }
    }
  }
  return out;
}

// `base` with the episodes of free gap `gap` replaced by `structure`.
TunableInput with_gap_structure(const TunableInput& base, int gap,
                                const std::vector<IntendedEpisode>& structure) {
  TunableInput out = base;
  out.episodes.clear();
  for (const IntendedEpisode& e : base.episodes)
    if (e.gap != gap) out.episodes.push_back(e);
  out.episodes.insert(out.episodes.end(), structure.begin(), structure.end());
  std::sort(out.episodes.begin(), out.episodes.end(),
            [](const IntendedEpisode& a, const IntendedEpisode& b) {
              return a.gap != b.gap ? a.gap < b.gap : a.onset < b.onset;
            });
  return out;
}

constexpr int kThoroughBudgetFactor = 10;     // its total budget, in max_total_iterations
constexpr int kThoroughLocalBudget = 60;      // evaluations of each structure's local search
constexpr int kThoroughRandomStarts = 8;      // bang-bang light starts
constexpr double kBangBangBlockHours = 2.0;   // the random light switches at most this often
constexpr unsigned kThoroughSeed = 20261217;  // fixed: the same request gives the same plan

// One local search from `in`; replaces `best` (and its objective) if it found better.
void try_start(Problem& problem, Search& search, const TunableInput& in, int budget,
               TunableInput* best, double* best_J) {
  if (search.should_stop()) return;
  TunableInput x = in;
  if (!problem.context().problem.naps)
    x.episodes = drop_naps(problem.context().problem, x.episodes);
  search.begin_local();
  bool converged = false;
  local_search(problem, search, x, budget, &converged);
  if (search.local_best > *best_J) {
    *best_J = search.local_best;
    *best = problem.project(search.local_input);
  }
}

TunableInput recovery_tail(Problem& problem, Search& search, const TunableInput& in) {
  const PlanProblem& p = problem.context().problem;
  const TunableInput base = problem.project(in);
  TunableInput best = base;
  double best_J = -std::numeric_limits<double>::infinity();
  search.limit = search.iterations + 4 * kRecoveryBudget;
  search.hit_limit = false;
  try_start(problem, search, base, kRecoveryBudget, &best, &best_J);
  for (const std::vector<IntendedEpisode>& st : recovery_structures(p))
    if (!st.empty())
      try_start(problem, search, with_gap_structure(base, st.front().gap, st), kRecoveryBudget,
                &best, &best_J);
  return best;
}

// Improves `best` free gap by free gap: a local search of `budget` evaluations from each of
// trials(gap, base), where base is the plan reached so far; a trial that improves becomes the base
// of the next gap's trials. Each trial's search covers only the span it can change
// (Problem::focus), so a pass costs about gaps x span rather than gaps x horizon; what it found is
// then run over the whole window, and kept only if the whole window's objective improved.
template <class Trials>
TunableInput gap_by_gap(Problem& problem, Search& search, TunableInput best, double* best_J,
                        int budget, const Trials& trials) {
  const PlanProblem& p = problem.context().problem;
  const size_t gaps = free_gaps(p).size();
  std::vector<PlannedEpisode> sleeps;  // of `best`, run again only when a trial replaced it
  bool ran_best = false;
  for (size_t g = 0; g < gaps && !search.should_stop(); ++g) {
    const TunableInput base = best;
    if (!ran_best) sleeps = problem.run_base(base);
    ran_best = true;
    const std::vector<TunableInput> starts = trials(static_cast<int>(g), base, sleeps);
    if (starts.empty()) continue;
    problem.focus(static_cast<int>(g));
    for (const TunableInput& start : starts) {
      if (search.should_stop()) break;
      TunableInput x = start;
      if (!p.naps) x.episodes = drop_naps(p, x.episodes);
      search.begin_local();
      search.span_only = true;
      bool converged = false;
      local_search(problem, search, x, budget, &converged);
      search.span_only = false;
      if (!(search.local_best > -std::numeric_limits<double>::infinity())) continue;
      const TunableInput candidate = problem.project(search.local_input);
      const double J = problem.whole_objective(candidate);
      if (J > *best_J) {
        *best_J = J;
        best = candidate;
        search.offer(J, candidate);
        ran_best = false;
      }
    }
    problem.unfocus();
  }
  return best;
}

// Improves `best` gap by gap over the sleep structures of gap_structures, then from random
// bang-bang light with the best structure found. Returns the candidates for the final pass (the
// first one `best` itself, named `best_name`).
std::vector<NamedInput> thorough_search(Problem& problem, Search& search, TunableInput best,
                                        const std::string& best_name) {
  const PlanProblem& p = problem.context().problem;
  const std::vector<FreeGap> gaps = free_gaps(p);
  double best_J = search.best;
  std::vector<NamedInput> candidates = {{best, best_name}};
  best = gap_by_gap(
      problem, search, best, &best_J, kThoroughLocalBudget,
      [&](int g, const TunableInput& base, const std::vector<PlannedEpisode>&) {
        std::vector<TunableInput> trials;
        for (const std::vector<IntendedEpisode>& st : gap_structures(gaps[g], g, p.naps))
          trials.push_back(with_gap_structure(base, g, st));
        return trials;
      });
  candidates.push_back({best, "structure search"});
  std::mt19937 rng(kThoroughSeed);
  std::bernoulli_distribution bright(0.5);
  for (int r = 0; r < kThoroughRandomStarts; ++r) {
    TunableInput start = best;
    double block_end = -1.0;
    bool on = false;
    for (size_t i = 0; i < p.light.size(); ++i) {
      if (p.light[i].start >= block_end) {
        on = bright(rng);
        block_end = p.light[i].start + kBangBangBlockHours;
      }
      start.drive[i] = TunableScheduleRun::drive_from_lux(
          on ? p.light[i].max_lux : p.light[i].min_lux, problem.context().model);
    }
    try_start(problem, search, start, 2 * kThoroughLocalBudget, &best, &best_J);
  }
  candidates.push_back({best, "structure search + random light"});
  return candidates;
}

}  // namespace

// The final pass (finalize_schedule) with the light advice rules: the rules depend on the episodes
// and the episodes (through the light) on the rules, so the two alternate until the light no longer
// changes (twice or three times in practice; kMaxFollowableRounds bounds it).
constexpr int kMaxFollowableRounds = 8;

PlanSchedule finalize_followable(const PlanContext& ctx, const Problem& problem, TunableInput in,
                                 const PlanOptimizerOptions& o) {
  if (has_light_advice_constraints(ctx.problem)) {
    // One value per light group (a start's habitual light, say, changes inside one).
    const std::vector<double> z = problem.pack(in);
    problem.unpack(z.data(), in);
  }
  PlanSchedule s = finalize_schedule(ctx, in, o.final_step_hours, o.output_step_hours);
  if (!has_light_advice_constraints(ctx.problem)) return s;
  for (int round = 0; round < kMaxFollowableRounds; ++round) {
    TunableInput next = in;
    problem.make_followable(next, s.episodes);
    bool same = true;
    for (size_t i = 0; i < next.drive.size() && same; ++i)
      same =
          std::fabs(next.drive[i] - in.drive[i]) <= 1e-12 * std::max(1.0, std::fabs(in.drive[i]));
    if (same) break;
    in = std::move(next);
    s = finalize_schedule(ctx, in, o.final_step_hours, o.output_step_hours);
  }
  return s;
}

namespace {

// Do the per-gap trials of this search search their spans (Problem::focus)? A plan searched whole
// does beyond kWholeWindowTrialsUpToDays. Receding-horizon windows (a scope, 12 days) always do:
// there whole-window trials planned the same (ensemble means of four plans at 56 and 90 days
// within -0.2 .. +0.3 %) at 2-8 % more CPU per day (56 days), so the cheaper one is kept.
bool span_trials(const PlanProblem& p, const PlanOptimizerOptions& o, const WindowScope* scope) {
  return o.per_gap_spans && (scope || p.duration_hours > 24.0 * kWholeWindowTrialsUpToDays + 1e-9);
}

// The state every pass of a whole-horizon search reads and extends: the problem as searched (the
// shift objective; the recovery term comes after the search, see final_pass), the model run, the
// budget and best point (Search), the starts, and the candidates for the final pass.
struct SearchState {
  SearchState(const PlanProblem& p, const PlanOptimizerOptions& o, const WindowScope* scope)
      : problem(p),
        options(o),
        recovery_weight(recovery_windows(p).weight),
        shift_only(without_recovery(p)),
        ctx(shift_only),
        model(ctx, o, span_trials(p, o, scope)),
        search(o),
        starts(scope && scope->overlap_plan ? warm_starts(ctx, o, *scope) : make_starts(ctx, o)),
        scope(scope ? *scope : WindowScope{}) {
    search.days_total = p.duration_hours / 24.0;
  }
  SearchState(const SearchState&) = delete;
  SearchState& operator=(const SearchState&) = delete;

  static PlanProblem without_recovery(PlanProblem p) {
    p.recovery = false;
    return p;
  }

  const PlanProblem& problem;
  const PlanOptimizerOptions& options;
  // The recovery term is optimized after the search, on the free time after the last shift only
  // (final_pass): the search itself maximizes the shift objective, so the term can never cost
  // alertness on shift (a longer objective with the term inside the search did: 1.6 alertness h
  // on the 16-day 12-hour roster, by where the budget went).
  double recovery_weight;
  PlanProblem shift_only;
  PlanContext ctx;
  Problem model;
  Search search;
  std::vector<Start> starts;
  WindowScope scope;  // which gaps the per-gap passes search (all without a window)
  bool all_converged = true;
  std::string best_name;               // the search that reached search.best
  std::vector<NamedInput> candidates;  // for the final pass, besides search.best_input
  PlanOutcome out;

  bool has_best() const { return !search.best_input.drive.empty(); }
};

// The paper's method: projected gradient descent from its periodic guess.
void gradient_descent_pass(SearchState& s) {
  gradient_descent(s.model, s.search, s.starts[0].input, &s.all_converged);
  s.best_name = s.starts[0].name;
}

// Every start, pruned by successive halving; the last two are candidates.
void halving_pass(SearchState& s) {
  s.candidates = successive_halving(s.model, s.search, s.starts, &s.all_converged, &s.best_name);
}

// Does every sleep of free gap `g` in `sleeps` start at D_v >= 3.43 (the latest sleep already,
// as after a night shift)?
bool holds_latest_sleep(const SearchState& s, const std::vector<FreeGap>& gaps, int g,
                        const std::vector<PlannedEpisode>& sleeps) {
  bool any = false, all_latest = true;
  for (const PlannedEpisode& e : sleeps) {
    if (e.onset < gaps[g].start - 1e-9 || e.onset >= gaps[g].end) continue;
    any = true;
    all_latest = all_latest && e.onset_drive >= s.ctx.model.levels.sleep_onset_max - 1e-9;
  }
  return any && all_latest;
}

// Free gap by free gap, the latest sleep instead of the intended one: onsets at 3.43, where the
// local search does not go by itself (at an onset held at 2.46 its gradient is one-sided). The pass
// runs twice from the same plan: with the light as it is, and with the light before each sleep
// continued into it (light_continued_into_sleep), so that staying up later comes with the light
// of the evening rather than the dark the cells held asleep. Neither wins everywhere
// (docs/science.md, "Roster families": without the continued light rotating rosters fall up to
// 16 % short of the best plan known, with it alone 12-hour ones up to 12 %); the better is kept.
void latest_sleep_passes(SearchState& s) {
  if (!s.has_best()) return;
  const double before = s.search.best;
  const TunableInput halving_best = s.search.best_input;
  const std::string halving_name = s.best_name;
  const std::vector<FreeGap> gaps = free_gaps(s.problem);
  // The per-gap passes have a budget of their own (each trial is searched over its span only):
  // the starts' budget does not decide how many gaps get their trials.
  s.search.limit += 2 * kLatestSleepBudget * static_cast<int>(gaps.size());
  for (const bool continue_light : {false, true}) {
    const std::string name =
        halving_name + (continue_light ? " + latest sleep, light continued" : " + latest sleep");
    double best_J = before;
    const TunableInput polished =
        gap_by_gap(s.model, s.search, halving_best, &best_J, kLatestSleepBudget,
                   [&](int g, const TunableInput& base,
                       const std::vector<PlannedEpisode>& sleeps) {
                     if (continue_light)
                       s.search.days_planned = std::max(s.search.days_planned, gaps[g].start / 24.0);
                     if (gaps[g].end <= s.scope.searched_until + 1e-9 ||
                         gaps[g].start >= s.scope.per_gap_until)
                       return std::vector<TunableInput>{};
                     if (holds_latest_sleep(s, gaps, g, sleeps)) return std::vector<TunableInput>{};
                     const TunableInput from =
                         continue_light ? s.model.light_continued_into_sleep(base, sleeps) : base;
                     return std::vector<TunableInput>{with_gap_structure(from, g, {})};
                   });
    if (best_J <= before) continue;
    s.candidates.push_back({polished, name});
    // search.best is the best of both passes so far; name it after the pass that reached it.
    if (best_J >= s.search.best) s.best_name = name;
  }
}

// From the best plan, every light cell at the bound its gradient points to.
void gradient_sign_pass(SearchState& s) {
  if (!s.has_best() || s.search.should_stop()) return;
  const double before = s.search.best;
  double best_J = before;
  TunableInput improved;
  try_start(s.model, s.search, light_by_gradient_sign(s.model, s.search.best_input),
            kSignLightBudget, &improved, &best_J);
  if (best_J <= before) return;
  s.best_name += " + light by gradient sign";
  s.candidates.push_back({improved, s.best_name});
}

// The thorough method's wider search, after the default's passes (which ran within the
// default's budget, so their candidates are the default's plan: thorough never returns less).
void thorough_pass(SearchState& s) {
  if (!s.has_best() || s.search.cancelled) return;
  s.search.limit *= kThoroughBudgetFactor;
  s.search.hit_limit = false;
  const double before = s.search.best;
  for (NamedInput& c : thorough_search(s.model, s.search, s.search.best_input, s.best_name))
    s.candidates.push_back(std::move(c));
  if (s.search.best > before) s.best_name = "structure search";
  const std::vector<FreeGap> gaps = free_gaps(s.problem);
  for (size_t g = 0; g < gaps.size(); ++g)
    s.out.starts +=
        static_cast<int>(gap_structures(gaps[g], static_cast<int>(g), s.problem.naps).size());
  s.out.starts += kThoroughRandomStarts;
}

// The recovery phase: each plan that reaches the final pass gets the free time after its last
// shift re-planned with the recovery term, everything before it frozen (recovery_tail).
class RecoveryPhase {
 public:
  explicit RecoveryPhase(const SearchState& s) : options_(s.options) {
    options_.progress = nullptr;
    if (!(s.recovery_weight > 0) || s.search.cancelled) return;
    ctx_.emplace(s.problem);
    model_.emplace(*ctx_, options_, s.model.spans());
    model_->freeze_before(free_gaps(s.problem).back().start);
    search_.emplace(options_);
  }
  // `in` with its tail re-planned (unchanged without the term); counts the evaluations.
  TunableInput apply(const TunableInput& in, int* evaluations) {
    if (!model_) return in;
    const int before = model_->evaluations;
    TunableInput tail = recovery_tail(*model_, *search_, in);
    *evaluations += model_->evaluations - before;
    return tail;
  }

 private:
  PlanOptimizerOptions options_;
  std::optional<PlanContext> ctx_;
  std::optional<Problem> model_;
  std::optional<Search> search_;
};

void record_termination(SearchState& s) {
  s.out.termination = s.search.cancelled                         ? PlanTermination::kCancelled
                      : (s.search.hit_limit || !s.all_converged) ? PlanTermination::kIterationLimit
                                                                 : PlanTermination::kConverged;
  s.out.iterations = s.search.iterations;
  s.out.evaluations = s.model.evaluations;
}

// The model's own sleep at the final step, with the habitual light, as a run input.
TunableInput own_sleep_at_final_step(const PlanContext& ctx, const PlanProblem& p,
                                     const PlanOptimizerOptions& o) {
  const PlanSchedule own = spontaneous_schedule(p, o.final_step_hours);
  std::vector<Interval> sleep;
  for (const PlannedEpisode& e : own.episodes) sleep.push_back({e.onset, e.wake});
  TunableInput in{{}, intended_from_intervals(p, sleep)};
  for (double lux : own.lux) in.drive.push_back(TunableScheduleRun::drive_from_lux(lux, ctx.model));
  if (!p.naps) in.episodes = drop_naps(p, in.episodes);
  return in;
}

// The final pass (1-minute step, comfort windows re-enforced, whole seconds) can move a plan a
// little, or more when it drops a sleep that became a nap; of the best point and the other
// candidates, keep the best after it. The default tries the others only if the best one lost more
// than kFinalPassLoss (of |J|, at least 0.1) there; thorough tries them all. A plan optimized at
// the coarse step can also hold an onset at a shift's end with D_v just above 2.46 there, which
// the final step puts just below (the worker must then stay awake for hours): if the final pass
// lost that much, the model's own sleep (at the final step, habitual light) is tried as well, and
// then the first start (the periodic guess) as it is.
// At 1 % a 7-day random roster (plan_properties_test, seed 129) kept a plan that lost 0.6 % there
// and ended below the periodic guess the search started from.
constexpr double kFinalPassLoss = 0.002;

void final_pass(SearchState& s) {
  const PlanProblem& p = s.problem;
  const PlanOptimizerOptions& o = s.options;
  const bool thorough = o.method == PlanMethod::kThorough;
  RecoveryPhase recovery(s);
  std::vector<NamedInput> finals = {
      {s.has_best() ? s.search.best_input : s.starts[0].input, s.best_name}};
  for (NamedInput& f : s.candidates) finals.push_back(std::move(f));
  // Candidates compare on the objective; between equal ones (a tail re-planned for recovery) the
  // recovery term decides.
  auto score = [&](const PlanMetrics& m) {
    return m.objective + 1e-9 * s.recovery_weight * m.recovery_alertness;
  };
  bool first = true;
  auto lost_in_final_pass = [&] {
    return s.out.metrics.objective <
           s.search.best - std::max(0.1, kFinalPassLoss * std::fabs(s.search.best));
  };
  auto finalize = [&](const TunableInput& f, const std::string& name) {
    PlanSchedule sched = finalize_followable(s.ctx, s.model, f, o);
    const PlanMetrics m = evaluate_schedule(p, sched, o.final_step_hours, o.output_step_hours);
    if (first || score(m) > score(s.out.metrics)) {
      s.out.schedule = std::move(sched);
      s.out.metrics = m;
      s.out.structure = name;
    }
    first = false;
  };
  for (const NamedInput& f : finals) {
    if (!first && !thorough && !lost_in_final_pass()) break;
    finalize(s.model.project(recovery.apply(f.input, &s.out.evaluations)), f.name);
  }
  if (thorough || lost_in_final_pass()) {
    finalize(recovery.apply(own_sleep_at_final_step(s.ctx, p, o), &s.out.evaluations),
             "spontaneous sleep at the final step");
    // The first start itself (the periodic guess), which the search began from.
    if (lost_in_final_pass()) finalize(s.model.project(s.starts[0].input), s.starts[0].name);
  }
}

}  // namespace

// One search over the whole horizon, as named passes over one SearchState.
PlanOutcome whole_horizon_search(const PlanProblem& p, const PlanOptimizerOptions& o,
                                 const WindowScope* scope) {
  SearchState s(p, o, scope);
  s.out.starts = static_cast<int>(s.starts.size());
  if (o.method == PlanMethod::kGradientDescent) {
    gradient_descent_pass(s);
  } else {
    halving_pass(s);
    latest_sleep_passes(s);
    gradient_sign_pass(s);
    if (o.method == PlanMethod::kThorough) thorough_pass(s);
  }
  record_termination(s);
  if (!(s.search.cancelled && o.skip_final_pass_when_cancelled)) final_pass(s);
  s.out.seconds = std::chrono::duration<double>(Clock::now() - s.search.started).count();
  return std::move(s.out);
}

PlanSchedule finalize_plan_input(const PlanProblem& p, const TunableInput& in,
                                 const PlanOptimizerOptions& o) {
  PlanContext ctx(p);
  const Problem model(ctx, o, false);  // the final pass only: never focused
  return finalize_followable(ctx, model, in, o);
}

PlanOutcome optimize_plan(const PlanProblem& p, const PlanOptimizerOptions& o) {
  if (o.search == PlanSearch::kRecedingHorizon && o.method == PlanMethod::kDefault &&
      !fits_one_window(p, o))
    return receding_horizon_search(p, o);
  return whole_horizon_search(p, o);
}

double evaluation_seconds(const PlanProblem& p, const PlanOptimizerOptions& o, int repetitions) {
  PlanContext ctx(p);
  Problem problem(ctx, o, false);  // whole-window evaluations only: never focused
  TunableInput in = make_starts(ctx, o)[0].input;
  std::vector<double> z = problem.pack(in), grad(z.size());
  std::vector<double> seconds;
  auto thread_cpu_seconds = [] {
    timespec ts{};
    if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0.0;
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  };
  for (int r = 0; r < std::max(1, repetitions); ++r) {
    const double t0 = thread_cpu_seconds();
    problem.value_and_gradient(z.data(), grad.data(), in);
    seconds.push_back(thread_cpu_seconds() - t0);
  }
  std::nth_element(seconds.begin(), seconds.begin() + seconds.size() / 2, seconds.end());
  return seconds[seconds.size() / 2];
}

}  // namespace vigil
