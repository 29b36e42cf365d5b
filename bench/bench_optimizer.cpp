// Cost of the optimizer, on the paper's scenarios (paper/scenarios.h):
//   (a) time to reach the paper-GD's final objective: the default method against `gradient_descent`
//       on the three-night scenarios, with and without naps (target: >= 10x faster);
//   (b) median wall time of one three-night plan on one core (target: <= 50 ms);
//   (c) cost against horizon length: night-shift rosters of 3, 7, 14 and 28 days (target: close to
//       linear in the number of days);
//   (d) cost in evaluation-equivalents (plan CPU time over one forward+adjoint run's at the same
//       horizon, both of this thread, so that the ratio does not depend on the machine's load; goal
//       for the default: <= 100) and the default's gain over the spontaneous baseline against the
//       thorough method's, on those rosters and the roster families;
//   (e) the default against thorough on rosters of the families that the tests do not plan;
//   (f) the worker's life (issue 23): cost with commutes, ward light and light rules, and the
//       recovery term's cost on shift (--worker-life runs only this);
//   (g) long rosters of 3-90 days, the search before per-gap spans against the default
//       (--long-rosters, issue 25);
//   (h) the cost bound: CPU per worker-day until the search is within 1 % of the default's final
//       objective, for the default and from each start alone (--cost-bound)
//   (the search's spread over many plans per roster is bench_ensemble.cpp's).
// Other times are wall-clock medians of repeated runs after a warm-up. The entrained start state is
// memoized in-process (core/internal/entrainment.h), so every timed run after the warm-up reuses it: the
// figures are the optimizer's, not the entrainment's (~25 ms once per habitual light and clock).
// Run on one core: taskset -c 1 build/bench/vigil_optimizer_bench
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "core/plan_optimizer.h"
#include "paper/roster_families.h"
#include "paper/scenarios.h"
#include "paper/worker_life.h"
#include "bench_rosters.h"

using namespace vigil;
using namespace vigil::bench;
using Clock = std::chrono::steady_clock;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n == 0 ? NAN : n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// CPU time of this thread [s], the clock of evaluation_seconds().
double thread_cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// One run with its progress recorded: (seconds since the call, best objective so far) after every
// iteration. The objective in the callback is the one optimized (0.25 h RK4 step).
struct Recorded {
  PlanOutcome outcome;
  double wall = 0.0;
  std::vector<std::pair<double, double>> progress;
  // Seconds until the best objective first reached `target` (NaN: never).
  double time_to(double target) const {
    for (const auto& [t, J] : progress)
      if (J >= target) return t;
    return NAN;
  }
};

Recorded run(const PlanProblem& p, PlanMethod method) {
  Recorded r;
  PlanOptimizerOptions o;
  o.method = method;
  r.progress.reserve(4096);
  const Clock::time_point t0 = Clock::now();
  o.progress = [&](const PlanProgress& pr) { r.progress.push_back({since(t0), pr.objective}); };
  r.outcome = optimize_plan(p, o);
  r.wall = since(t0);
  return r;
}

Recorded run(const PlanProblem& p, PlanMethod method, int max_total_iterations) {
  Recorded r;
  PlanOptimizerOptions o;
  o.method = method;
  o.max_total_iterations = max_total_iterations;
  const Clock::time_point t0 = Clock::now();
  r.outcome = optimize_plan(p, o);
  r.wall = since(t0);
  return r;
}

// (a) Two readings of "time to reach the paper-GD's final objective":
//   returned plan: the smallest total-iteration budget whose *returned* default plan (finalized and
//     evaluated at the 1-minute step, exactly as `vigil optimize` returns it) is at least as good as
//     the GD's returned plan; its wall time against the GD's whole run;
//   progress: the time until the default's best objective *as optimized* (0.25 h step, reported
//     through the progress callback) first reached the GD's final best as optimized, against the
//     time the GD itself first reached it. The two objectives differ where the final pass moves
//     the plan (without naps it drops episodes that came out as naps), so this reading can say
//     "never" although the returned plan is better.
void time_to_target() {
  std::printf(
      "(a) time to reach the paper-GD's final objective, default vs gradient_descent (three nights;\n"
      "    medians of 7 runs after a warm-up)\n");
  std::printf("%-8s | %-45s | %-40s | %s\n", "", "returned plan (1-min step, as vigil optimize)",
              "progress callback (0.25 h step, as optimized)", "");
  std::printf("%-8s | %9s %8s %8s %8s %8s | %9s %8s %9s %9s | %s\n", "scenario", "J_gd", "GD ms", "budget", "def. ms",
              "ratio", "J_gd", "GD ms", "def. ms", "ratio", "full default run: ms, J");
  const std::vector<int> budgets = {1, 2, 3, 5, 8, 12, 18, 27, 40, 60, 90, 135, 200, 300, 450, 700, 1000, 1500, 2000};
  for (bool naps : {true, false}) {
    const PlanProblem p = paper::three_nights(naps);
    run(p, PlanMethod::kGradientDescent);  // warm-up (entrainment memo, caches)
    std::vector<double> t_gd, t_gd_hit, t_def_hit, t_def_total;
    Recorded gd, def;
    for (int rep = 0; rep < 7; ++rep) {
      gd = run(p, PlanMethod::kGradientDescent);
      const double J_gd_coarse = gd.progress.empty() ? -INFINITY : gd.progress.back().second;
      def = run(p, PlanMethod::kDefault);
      t_gd.push_back(gd.wall);
      t_gd_hit.push_back(gd.time_to(J_gd_coarse));
      t_def_hit.push_back(def.time_to(J_gd_coarse));
      t_def_total.push_back(def.wall);
    }
    const double J_gd = gd.outcome.metrics.objective;
    const double J_gd_coarse = gd.progress.empty() ? NAN : gd.progress.back().second;
    // The smallest budget whose returned plan reaches J_gd, then its median wall time.
    int budget = -1;
    for (int b : budgets)
      if (run(p, PlanMethod::kDefault, b).outcome.metrics.objective >= J_gd) {
        budget = b;
        break;
      }
    std::vector<double> t_budget;
    if (budget > 0)
      for (int rep = 0; rep < 7; ++rep) t_budget.push_back(run(p, PlanMethod::kDefault, budget).wall);
    const double tb = budget > 0 ? median(t_budget) : NAN;
    std::printf("%-8s | %9.4f %8.2f %8d %8.2f %7.1fx | %9.4f %8.2f %9.2f %8.1fx | %.1f ms, %.4f\n",
                naps ? "naps" : "no naps", J_gd, 1e3 * median(t_gd), budget, 1e3 * tb, median(t_gd) / tb, J_gd_coarse,
                1e3 * median(t_gd_hit), 1e3 * median(t_def_hit), median(t_gd_hit) / median(t_def_hit),
                1e3 * median(t_def_total), def.outcome.metrics.objective);
  }
  std::printf(
      "    J: shift objective [alertness h] (mean A on shift = J / 24); budget: max_total_iterations;\n"
      "    nan: the default's best as optimized never reached the GD's (see the comment above).\n");
}

void one_plan() {
  std::printf("\n(b) one three-night plan, default method (1 warm-up, then 15 runs)\n");
  std::printf("%-10s %10s %10s %10s %10s %8s %8s %10s %14s\n", "scenario", "median ms", "min ms", "max ms", "ms / eval",
              "iters", "evals", "mean A", "1-iter run ms");
  for (bool naps : {true, false}) {
    const PlanProblem p = paper::three_nights(naps);
    PlanOutcome out = optimize_plan(p);  // warm-up
    std::vector<double> ms;
    for (int rep = 0; rep < 15; ++rep) {
      const Clock::time_point t0 = Clock::now();
      out = optimize_plan(p);
      ms.push_back(1e3 * since(t0));
    }
    // The fixed cost of a plan: a run with a budget of one iteration (the starts' baselines, one
    // model run and the final pass at the 1-minute step).
    std::vector<double> fixed;
    for (int rep = 0; rep < 15; ++rep) fixed.push_back(1e3 * run(p, PlanMethod::kDefault, 1).wall);
    std::printf("%-10s %10.2f %10.2f %10.2f %10.4f %8d %8d %10.4f %14.2f\n", naps ? "naps" : "no naps", median(ms),
                *std::min_element(ms.begin(), ms.end()), *std::max_element(ms.begin(), ms.end()),
                median(ms) / std::max(1, out.evaluations), out.iterations, out.evaluations,
                out.metrics.mean_alertness_on_shift, median(fixed));
  }
  std::printf(
      "    ms / eval: the whole plan's time divided by its model runs (forward + adjoint);\n"
      "    1-iter run: the fixed cost of a plan (starts, baselines, final pass at the 1-minute step).\n");
}

void horizon_scaling() {
  std::printf(
      "\n(c) cost against horizon: consecutive nights 23:00-07:00, window 08:00 day 1 -> 07:00 after\n"
      "    the last night, shift objective with naps, default method (1 warm-up, then median of runs)\n");
  std::printf("%-6s %7s %6s %11s %10s %10s %8s %8s %12s %10s %s\n", "days", "hours", "runs", "ms / plan", "ms / day",
              "vs 3 d", "iters", "evals", "ms / eval", "eval/day", "termination");
  double per_day_3 = NAN;
  for (int days : {3, 7, 14, 28}) {
    const PlanProblem p = paper::night_roster(days);
    PlanOutcome out = optimize_plan(p);  // warm-up
    const int runs = days <= 7 ? 9 : days <= 14 ? 5 : 3;
    std::vector<double> ms;
    for (int rep = 0; rep < runs; ++rep) {
      const Clock::time_point t0 = Clock::now();
      out = optimize_plan(p);
      ms.push_back(1e3 * since(t0));
    }
    const double m = median(ms), per_day = m / days;
    if (days == 3) per_day_3 = per_day;
    const char* term = out.termination == PlanTermination::kConverged        ? "converged"
                       : out.termination == PlanTermination::kIterationLimit ? "iteration limit"
                                                                             : "cancelled";
    std::printf("%-6d %7.0f %6d %11.1f %10.2f %9.2fx %8d %8d %12.4f %10.4f %s\n", days, p.duration_hours, runs, m,
                per_day, per_day / per_day_3, out.iterations, out.evaluations, m / std::max(1, out.evaluations),
                m / std::max(1, out.evaluations) / days, term);
  }
  std::printf(
      "    'vs 3 d': cost per day relative to the 3-day roster (1.00x = linear). 'ms / eval' is one\n"
      "    forward+adjoint run of the model; the iteration budget (max_total_iterations) is fixed.\n");
}

// A plan's cost in evaluation-equivalents (its CPU time over one forward + adjoint run's at the
// same horizon, measured right before it), its wall time and its gain over the spontaneous
// baseline.
struct Measured {
  double equivalents = 0.0;
  double ms = 0.0;  // wall time
  double objective = 0.0;
  double gain = 0.0;
};

Measured measure(const PlanProblem& p, PlanMethod method, int runs) {
  PlanOptimizerOptions o;
  o.method = method;
  const double spontaneous = evaluate_schedule(p, spontaneous_schedule(p)).objective;
  PlanOutcome out = optimize_plan(p, o);  // warm-up
  std::vector<double> eq, ms;
  for (int rep = 0; rep < runs; ++rep) {
    const double unit = evaluation_seconds(p, o);
    const Clock::time_point t0 = Clock::now();
    const double cpu0 = thread_cpu_seconds();
    out = optimize_plan(p, o);
    eq.push_back((thread_cpu_seconds() - cpu0) / unit);
    ms.push_back(1e3 * since(t0));
  }
  return {median(eq), median(ms), out.metrics.objective, out.metrics.objective - spontaneous};
}

// (d) The cost in the model's own unit, and the default against the thorough search: night rosters
// of 3, 7, 14 and 28 days, and the roster families of paper/roster_families.h (seeded as in
// tests/core/plan_families_test.cpp).
void evaluation_equivalents() {
  std::printf(
      "\n(d) evaluation-equivalents per plan (plan CPU time / one forward+adjoint run's at the same\n"
      "    horizon, medians; ms: wall time) and objective; gain = objective - spontaneous baseline's\n");
  std::printf("%-18s %8s | %9s %9s %10s %10s | %9s %9s %10s %10s\n", "roster", "eval ms", "def. eq", "def. ms",
              "def. J", "def. gain", "thr. eq", "thr. ms", "thr. J", "thr. gain");
  auto row = [](const std::string& name, const PlanProblem& p, int runs) {
    const double unit = 1e3 * evaluation_seconds(p);
    const Measured d = measure(p, PlanMethod::kDefault, runs);
    const Measured t = measure(p, PlanMethod::kThorough, 1);
    std::printf("%-18s %8.3f | %9.0f %9.1f %10.4f %10.4f | %9.0f %9.1f %10.4f %10.4f\n", name.c_str(), unit,
                d.equivalents, d.ms, d.objective, d.gain, t.equivalents, t.ms, t.objective, t.gain);
  };
  for_each_bench_roster([&](const std::string& name, const PlanProblem& p) {
    const bool short_nights = name.rfind("nights", 0) == 0 && p.duration_hours <= 24.0 * 7;
    row(name, p, short_nights ? 5 : 3);  // median of 5 runs for 3 and 7 nights, else 3
  });
}

// (e) The default against the thorough search on rosters the tests do not plan: kOracleSampleSize
// rosters per family from another seed. Per roster the gains over the spontaneous baseline, how far
// the default falls short of thorough, and which search produced thorough's plan; per family how
// many are within the tests' 2 %.
constexpr unsigned kOracleSampleSeed = 20261218u;
constexpr int kOracleSampleSize = 8;

void oracle_sample() {
  std::printf(
      "\n(e) default against thorough on %d rosters per family from seed %u (not the tests' rosters);\n"
      "    gain = objective - spontaneous baseline's, short = (thorough gain - default gain) / thorough gain\n",
      kOracleSampleSize, kOracleSampleSeed);
  std::printf("%-12s %5s %10s %10s %7s  %s\n", "roster", "naps", "def. gain", "thr. gain", "short",
              "thorough's plan from");
  for (paper::RosterFamily f : paper::kRosterFamilies) {
    const std::string family(paper::roster_family_name(f));
    std::mt19937 rng(kOracleSampleSeed);
    int within = 0;
    for (int i = 0; i < kOracleSampleSize; ++i) {
      const PlanProblem p = paper::roster_family_roster(f, rng);
      PlanOptimizerOptions o;
      const PlanOutcome def = optimize_plan(p, o);
      o.method = PlanMethod::kThorough;
      const PlanOutcome thr = optimize_plan(p, o);
      const double spontaneous = evaluate_schedule(p, spontaneous_schedule(p)).objective;
      const double gd = def.metrics.objective - spontaneous, gt = thr.metrics.objective - spontaneous;
      const double short_by = (gt - gd) / std::fabs(gt);
      if (short_by <= 0.02) ++within;
      std::printf("%-12s %5s %10.4f %10.4f %6.1f%%  %s\n", (family + " #" + std::to_string(i)).c_str(),
                  p.naps ? "yes" : "no", gd, gt, 100.0 * short_by, thr.structure.c_str());
    }
    std::printf("%-12s %d of %d within 2%%\n", family.c_str(), within, kOracleSampleSize);
  }
}

}  // namespace

// With --evaluation-equivalents only section (d) runs, with --oracle-sample only section (e).
// (f) The worker's life (issue 23): the bench rosters as planned (the free problem), with the
// default life (ward light 300 lux fixed, commutes 60/30 min at 100 lux, 30-min light blocks,
// 60-min wind-down) and the recovery term, and the same without the term. Per roster: evaluations
// and CPU seconds of one default plan, the on-shift objective with and without the term, and the
// term's cost on shift (without - with) against the allowance max(0.1, 1 % of |objective|).
void worker_life() {
  std::printf(
      "\n(f) the worker's life: evaluations and CPU s of one default plan; on-shift objective J with the\n"
      "    recovery term and without; cost = J(without) - J(with), allowed max(0.1, 1%% |J|)\n");
  std::printf("%-18s | %6s %7s | %6s %7s %10s | %6s %7s %10s | %8s %7s\n", "roster", "free e", "free s", "life e",
              "life s", "J (rec.)", "norec e", "norec s", "J (no r.)", "cost", "allowed");
  auto plan = [](const PlanProblem& p, int* evaluations, double* cpu) {
    const double c0 = thread_cpu_seconds();
    const PlanOutcome out = optimize_plan(p);
    *cpu = thread_cpu_seconds() - c0;
    *evaluations = out.evaluations;
    return out;
  };
  double worst = -INFINITY;
  auto row = [&](const std::string& name, const PlanProblem& free_problem) {
    paper::WorkerLifeSettings on, off;
    off.recovery = false;
    int fe = 0, le = 0, ne = 0;
    double fs = 0, ls = 0, ns = 0;
    plan(free_problem, &fe, &fs);
    const PlanOutcome with = plan(paper::with_worker_life(free_problem, on), &le, &ls);
    const PlanOutcome without = plan(paper::with_worker_life(free_problem, off), &ne, &ns);
    const double cost = without.metrics.objective - with.metrics.objective;
    const double allowed = std::max(0.1, 0.01 * std::fabs(without.metrics.objective));
    worst = std::max(worst, cost - allowed);
    std::printf("%-18s | %6d %7.2f | %6d %7.2f %10.4f | %6d %7.2f %10.4f | %8.4f %7.3f\n", name.c_str(), fe, fs, le, ls,
                with.metrics.objective, ne, ns, without.metrics.objective, cost, allowed);
  };
  for_each_bench_roster(row);
  std::printf("    largest cost above its allowance: %.4f (<= 0: met on every roster)\n", worst);
}

// (g) Long rosters (issue 25, bench/bench_rosters.h).
struct LongRun {
  double cpu = NAN;  // CPU seconds of this thread for one plan
  double objective = NAN;
  PlanOutcome outcome;
};

// Receding-horizon windows of the long-roster section: days kept and overlap days (--long-rosters
// OLD_UP_TO WINDOW OVERLAP WARM KINDS WHOLE_UP_TO overrides the defaults).
PlanOptimizerOptions long_options;
std::string long_kinds_only;  // comma-separated kinds to run (empty: all)
int long_min_days = 0;        // shorter horizons are skipped

// `previous`: the search of the releases before per-gap spans (whole horizon, every per-gap trial
// over the whole window); else the default (with the long-roster section's options).
LongRun long_run(const PlanProblem& p, bool previous) {
  PlanOptimizerOptions o = long_options;
  if (previous) {
    o.search = PlanSearch::kWholeHorizon;
    o.per_gap_spans = false;
  }
  LongRun r;
  const double c0 = thread_cpu_seconds();
  r.outcome = optimize_plan(p, o);
  r.cpu = thread_cpu_seconds() - c0;
  r.objective = r.outcome.metrics.objective;
  return r;
}

const char* termination_name(PlanTermination t) {
  return t == PlanTermination::kConverged ? "converged" : t == PlanTermination::kIterationLimit ? "limit" : "cancelled";
}

// Per kind and horizon: CPU per worker-day and objective of the previous releases' search and the
// default, side by side in one run; then per kind the new search's CPU per day at
// 90 days over that at 7 (target <= 1.3) and at 28 and 90 days (target <= 12 ms). The previous
// search runs up to `old_up_to` days (beyond, it takes minutes per roster).
void long_rosters(int old_up_to) {
  std::printf(
      "\n(g) long rosters, CPU ms per worker-day (this thread) and objective J: the previous releases' search (whole\n"
      "    horizon, per-gap trials over the whole window) vs the default (per-gap trials over their span; receding\n"
      "    horizon beyond %g days: %g + %g days per window%s); d J = (new - old) / |old|\n",
      long_options.whole_horizon_days,
      long_options.window_days, long_options.overlap_days, long_options.warm_windows ? ", warm" : "");
  std::printf("%-9s %5s | %9s %11s %9s | %9s %11s %9s %7s | %8s\n", "roster", "days", "old ms/d", "old J", "old term",
              "new ms/d", "new J", "new term", "windows", "d J");
  long_run(long_roster(LongKind::kNight, 3), true);  // warm-up (entrainment memo)
  for (LongKind kind : kLongKinds) {
    if (!long_kinds_only.empty() && long_kinds_only.find(long_kind_name(kind)) == std::string::npos) continue;
    double per_day_7 = NAN, per_day_28 = NAN, per_day_90 = NAN;
    for (int days : {3, 7, 14, 28, 56, 90}) {
      if (days < long_min_days) continue;
      const PlanProblem p = long_roster(kind, days);
      LongRun old;
      if (days <= old_up_to) old = long_run(p, true);
      const LongRun now = long_run(p, false);
      const double per_day = 1e3 * now.cpu / days;
      if (days == 7) per_day_7 = per_day;
      if (days == 28) per_day_28 = per_day;
      if (days == 90) per_day_90 = per_day;
      std::printf("%-9s %5d | %9.1f %11.4f %9s | %9.1f %11.4f %9s %7d | %7.2f%%\n", long_kind_name(kind), days,
                  1e3 * old.cpu / days, old.objective,
                  days <= old_up_to ? termination_name(old.outcome.termination) : "-", per_day, now.objective,
                  termination_name(now.outcome.termination), now.outcome.windows,
                  100.0 * (now.objective - old.objective) / std::fabs(old.objective));
      std::fflush(stdout);
    }
    std::printf("%-9s  90 d / 7 d per day: %.2f (target <= 1.3); ms/day at 28 d %.1f, at 90 d %.1f (target <= 12)\n",
                long_kind_name(kind), per_day_90 / per_day_7, per_day_28, per_day_90);
  }
}

// (h) The cost bound (--cost-bound): per long roster of 7, 14 and 28 days, the CPU per worker-day
// at which the search's best objective (as optimized, coarse step) first comes within 1 % of the
// default's final one: for the default, and for the whole search from each start alone
// (single_start), whose minimum over the starts is what the search would cost if the best start
// were known beforehand and the search stopped the moment it was within 1 %. Against the target of
// 12 ms per worker-day.
void cost_bound() {
  std::printf(
      "\n(h) cost bound: CPU ms per worker-day until the best objective is within 1 %% of the default's final one\n"
      "    (default, then the search from each start alone; 'best' = the cheapest start, known beforehand)\n");
  std::printf("%-9s %4s | %10s %8s %8s | %s\n", "roster", "days", "J", "ms/d", "to 1 %", "per start: ms/d to 1 % (J at the end)");
  struct Trace {
    std::vector<std::pair<double, double>> points;  // (CPU s, best J)
    double cpu = 0;
    double best = -INFINITY;
    int starts = 0;  // of the search that ran
  };
  auto traced = [](const PlanProblem& p, int start) {
    Trace t;
    PlanOptimizerOptions o;
    o.single_start = start;
    const double c0 = thread_cpu_seconds();
    o.progress = [&](const PlanProgress& pr) {
      t.points.push_back({thread_cpu_seconds() - c0, pr.objective});
      t.best = std::max(t.best, pr.objective);
    };
    t.starts = optimize_plan(p, o).starts;
    t.cpu = thread_cpu_seconds() - c0;
    return t;
  };
  auto to_band = [](const Trace& t, double band) {
    for (const auto& [cpu, J] : t.points)
      if (J >= band) return cpu;
    return std::numeric_limits<double>::quiet_NaN();
  };
  traced(long_roster(LongKind::kNight, 3), -1);  // warm-up (entrainment memo)
  for (LongKind kind : kLongKinds) {
    for (int days : {7, 14, 28}) {
      const PlanProblem p = long_roster(kind, days);
      const Trace def = traced(p, -1);
      const double band = def.best - 0.01 * std::fabs(def.best);
      std::printf("%-9s %4d | %10.4f %8.1f %8.1f |", long_kind_name(kind), days, def.best, 1e3 * def.cpu / days,
                  1e3 * to_band(def, band) / days);
      double best = INFINITY;
      for (int start = 0; start < def.starts; ++start) {
        const Trace one = traced(p, start);
        const double ms = 1e3 * to_band(one, band) / days;
        if (ms < best) best = ms;
        std::printf(" %5.1f (%.2f)", ms, one.best);
      }
      std::printf(" | best %5.1f\n", best);
      std::fflush(stdout);
    }
  }
}

int main(int argc, char** argv) {
  std::printf("vigil_optimizer_bench: optimizer cost (wall time; entrainment memoized in-process)\n\n");
  if (argc > 1 && std::string(argv[1]) == "--evaluation-equivalents") {
    evaluation_equivalents();
    return 0;
  }
  if (argc > 1 && std::string(argv[1]) == "--worker-life") {
    worker_life();
    return 0;
  }
  if (argc > 1 && std::string(argv[1]) == "--long-rosters") {
    if (argc > 3) long_options.window_days = std::atof(argv[3]);
    if (argc > 4) long_options.overlap_days = std::atof(argv[4]);
    if (argc > 5) long_options.warm_windows = std::atoi(argv[5]) != 0;
    if (argc > 6 && std::string(argv[6]) != "all") long_kinds_only = argv[6];
    if (argc > 7) long_options.whole_horizon_days = std::atof(argv[7]);
    if (argc > 8) long_options.per_gap_in_overlap = std::atoi(argv[8]) != 0;
    if (argc > 9) long_min_days = std::atoi(argv[9]);
    long_rosters(argc > 2 ? std::atoi(argv[2]) : 28);
    return 0;
  }
  if (argc > 1 && std::string(argv[1]) == "--cost-bound") {
    cost_bound();
    return 0;
  }
  if (argc > 1 && std::string(argv[1]) == "--oracle-sample") {
    oracle_sample();
    return 0;
  }
  time_to_target();
  one_plan();
  horizon_scaling();
  evaluation_equivalents();
  oracle_sample();
  worker_life();
  long_rosters(28);
  return 0;
}
