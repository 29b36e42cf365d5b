#include "core/plan_optimizer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <nlopt.h>

#include "core/internal/plan_context.h"

namespace vigil {

namespace {

using Clock = std::chrono::steady_clock;

// The optimization variables: per light cell u = v / v_ref (v = lux^p, so u in [0, 1] for the
// brightest cell), then per intended episode its requested onset and wake [h].
struct Layout {
  size_t cells = 0, episodes = 0;
  double v_ref = 1.0;
  size_t size() const { return cells + 2 * episodes; }
};

class Problem {
 public:
  Problem(const PlanContext& ctx, const PlanOptimizerOptions& o)
      : ctx_(ctx), o_(o), run_(ctx.run(o.optimization_step_hours, ctx.problem.duration_hours + 1)),
        gaps_(free_gaps(ctx.problem)) {
    for (const LightCell& c : ctx.problem.light)
      v_ref_ = std::max(v_ref_, TunableScheduleRun::drive_from_lux(c.max_lux, ctx.model));
    if (!(v_ref_ > 0)) v_ref_ = 1.0;
  }

  // Variables <-> run input for a given structure (the intended episodes' gaps and kinds).
  std::vector<double> pack(const TunableInput& in) const {
    std::vector<double> z;
    for (double v : in.drive) z.push_back(v / v_ref_);
    for (const IntendedEpisode& e : in.episodes) {
      z.push_back(e.onset);
      z.push_back(e.wake);
    }
    return z;
  }
  void unpack(const double* z, TunableInput& in) const {
    const size_t C = in.drive.size();
    for (size_t i = 0; i < C; ++i) in.drive[i] = z[i] * v_ref_;
    for (size_t e = 0; e < in.episodes.size(); ++e) {
      in.episodes[e].onset = z[C + 2 * e];
      in.episodes[e].wake = z[C + 2 * e + 1];
    }
  }
  void bounds(const TunableInput& in, std::vector<double>& lo, std::vector<double>& hi) const {
    lo.clear();
    hi.clear();
    for (const LightCell& c : ctx_.problem.light) {
      lo.push_back(TunableScheduleRun::drive_from_lux(c.min_lux, ctx_.model) / v_ref_);
      hi.push_back(TunableScheduleRun::drive_from_lux(c.max_lux, ctx_.model) / v_ref_);
    }
    for (const IntendedEpisode& e : in.episodes) {
      for (int k = 0; k < 2; ++k) {
        lo.push_back(gaps_[e.gap].start);
        hi.push_back(gaps_[e.gap].end);
      }
    }
  }

  // J and its gradient with respect to the variables.
  double value_and_gradient(const double* z, double* grad, TunableInput& in) {
    unpack(z, in);
    ++evaluations;
    const double J = run_.forward(in, nullptr, grad != nullptr);
    if (grad) {
      const TunableGradient g = run_.gradient(in);
      const size_t C = in.drive.size();
      for (size_t i = 0; i < C; ++i) grad[i] = g.drive[i] * v_ref_;
      for (size_t e = 0; e < in.episodes.size(); ++e) {
        grad[C + 2 * e] = g.onset[e];
        grad[C + 2 * e + 1] = g.wake[e];
      }
    }
    return J;
  }

  // The effective episodes of `in` become the requested ones (the projection onto the comfort
  // windows); intended episodes that did not happen are dropped, forced ones are adopted.
  TunableInput project(const TunableInput& in) {
    std::vector<PlannedEpisode> eff;
    run_.forward(in, &eff, false);
    TunableInput out;
    out.drive = in.drive;
    for (const PlannedEpisode& e : eff) {
      int gap = -1;
      for (size_t g = 0; g < gaps_.size(); ++g)
        if (e.onset >= gaps_[g].start - 1e-9 && e.onset < gaps_[g].end) gap = static_cast<int>(g);
      if (gap < 0) continue;
      const EpisodeKind kind = e.source >= 0 ? in.episodes[e.source].kind : EpisodeKind::kMain;
      out.episodes.push_back({gap, e.onset, e.wake, kind});
    }
    if (!ctx_.problem.naps) out.episodes = drop_naps(ctx_.problem, out.episodes);
    return out;
  }

  const PlanContext& ctx_;
  const PlanOptimizerOptions& o_;
  TunableScheduleRun run_;
  std::vector<FreeGap> gaps_;
  double v_ref_ = 0.0;
  int evaluations = 0;
};

// Shared state of a whole optimization: budget, progress, cancellation, best point.
struct Search {
  const PlanOptimizerOptions& o;
  Clock::time_point started = Clock::now();
  int iterations = 0;
  double best = -std::numeric_limits<double>::infinity();
  TunableInput best_input;
  bool cancelled = false;
  bool hit_limit = false;

  bool should_stop() {
    if (o.cancel && o.cancel->load(std::memory_order_relaxed)) cancelled = true;
    if (iterations >= o.max_total_iterations) hit_limit = true;
    return cancelled || iterations >= o.max_total_iterations;
  }
  // The best point of the current local search (begin_local() resets it).
  double local_best = -std::numeric_limits<double>::infinity();
  TunableInput local_input;

  void begin_local() { local_best = -std::numeric_limits<double>::infinity(); }
  void offer(double J, const TunableInput& in) {
    if (J > best) {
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
    if (o.progress) o.progress({iterations, best});
  }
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
double bounded_run(Problem& problem, Search& search, TunableInput& in, int budget, bool* converged) {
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
  for (double lux : habitual_lux(p)) habitual.push_back(TunableScheduleRun::drive_from_lux(lux, ctx.model));
  const PlanSchedule periodic = periodic_guess_schedule(p, o.optimization_step_hours);
  const PlanSchedule spontaneous = spontaneous_schedule(p, o.optimization_step_hours);
  std::vector<Start> starts;
  starts.push_back({"periodic guess", {habitual, intended_from_intervals(p, intervals(periodic))}});
  if (o.method == PlanMethod::kGradientDescent) {
    // The paper's runs: the periodic guess, with a late nap before each shift when naps are
    // allowed ("late nap begins when H = H+ and ends when H = H- or work time is reached").
    starts[0].input.episodes = p.naps ? with_naps(p, starts[0].input.episodes)
                                      : drop_naps(p, starts[0].input.episodes);
    return starts;
  }
  starts.push_back({"spontaneous sleep", {habitual, intended_from_intervals(p, intervals(spontaneous))}});
  if (p.naps) {
    starts.push_back({"spontaneous sleep + naps",
                      {habitual, with_naps(p, intended_from_intervals(p, intervals(spontaneous)))}});
    starts.push_back({"periodic guess + naps",
                      {habitual, with_naps(p, intended_from_intervals(p, intervals(periodic)))}});
  }
  if (!p.naps)
    for (Start& s : starts) s.input.episodes = drop_naps(p, s.input.episodes);
  // (A mid-range light start per structure was tried: it never won on the paper's scenarios and
  // doubled the cost.)
  return starts;
}

}  // namespace

PlanOutcome optimize_plan(const PlanProblem& p, const PlanOptimizerOptions& o) {
  PlanOutcome out;
  PlanContext ctx(p);
  Problem problem(ctx, o);
  Search search{o, Clock::now(), 0, -std::numeric_limits<double>::infinity(), {}, false, false,
                -std::numeric_limits<double>::infinity(), {}};
  std::vector<Start> starts = make_starts(ctx, o);
  out.starts = static_cast<int>(starts.size());
  bool all_converged = true;
  std::string best_name;
  std::vector<TunableInput> final_inputs;  // the last candidates of the default method
  if (o.method == PlanMethod::kGradientDescent) {
    bool c = false;
    gradient_descent(problem, search, starts[0].input, &c);
    all_converged = c;
    best_name = starts[0].name;
  } else {
    // Successive halving: every start gets a short run, the better half continues, and so on.
    struct Candidate {
      size_t start;
      TunableInput input;
      double J;
      bool converged;
    };
    std::vector<Candidate> pool, finalizts;
    for (size_t i = 0; i < starts.size(); ++i) pool.push_back({i, starts[i].input, -INFINITY, false});
    int budget = std::max(10, o.max_iterations_per_start / 8);
    while (!pool.empty() && !search.should_stop()) {
      for (Candidate& c : pool) {
        if (search.should_stop()) break;
        const double before = search.best;
        search.begin_local();
        local_search(problem, search, c.input, budget, &c.converged);
        if (search.local_best > -std::numeric_limits<double>::infinity()) {
          c.J = search.local_best;
          c.input = problem.project(search.local_input);
        }
        if (search.best > before) best_name = starts[c.start].name;
      }
      std::sort(pool.begin(), pool.end(), [](const Candidate& a, const Candidate& b) { return a.J > b.J; });
      if (pool.size() <= 2) finalizts.assign(pool.begin(), pool.end());
      if (pool.size() == 1) {
        all_converged = pool[0].converged;
        break;
      }
      pool.resize((pool.size() + 1) / 2);
      budget *= 2;
    }
    for (const Candidate& c : finalizts) final_inputs.push_back(c.input);
  }
  if (search.cancelled && o.skip_final_pass_when_cancelled) {
    out.termination = PlanTermination::kCancelled;
    out.iterations = search.iterations;
    out.evaluations = problem.evaluations;
    out.seconds = std::chrono::duration<double>(Clock::now() - search.started).count();
    return out;
  }
  out.termination = search.cancelled ? PlanTermination::kCancelled
                    : (search.hit_limit || !all_converged) ? PlanTermination::kIterationLimit
                                                           : PlanTermination::kConverged;
  out.iterations = search.iterations;
  out.evaluations = problem.evaluations;
  out.structure = best_name;
  // The final pass (1-minute step, comfort windows re-enforced, whole seconds) can move a plan a
  // little, or more when it drops a sleep that became a nap; of the best point and the last two
  // candidates, keep the best after it.
  std::vector<TunableInput> finals = {search.best_input.drive.empty() ? starts[0].input
                                                                      : search.best_input};
  for (const TunableInput& f : final_inputs) finals.push_back(f);
  // The others are tried only if the best one lost more than 1% (of |J|, at least 0.1) there.
  bool first = true;
  for (const TunableInput& f : finals) {
    if (!first && out.metrics.objective >= search.best - std::max(0.1, 0.01 * std::fabs(search.best)))
      break;
    PlanSchedule s = finalize_schedule(ctx, problem.project(f), o.final_step_hours, o.output_step_hours);
    PlanMetrics m = evaluate_schedule(p, s, o.final_step_hours, o.output_step_hours);
    if (first || m.objective > out.metrics.objective) {
      out.schedule = std::move(s);
      out.metrics = m;
    }
    first = false;
  }
  out.seconds = std::chrono::duration<double>(Clock::now() - search.started).count();
  return out;
}

}  // namespace vigil
