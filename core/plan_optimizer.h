// The optimizer of light and sleep schedules (paper, section "Optimal Light and Sleep Schedule"):
// maximize the PlanProblem's objective over the light cells and the switching times of the
// tunable sleep schedule, with adjoint gradients of the discretised hybrid PR model
// (core/internal/tunable_schedule.h). No exceptions: the outcome is in PlanOutcome::termination.
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "core/plan.h"

namespace vigil {

enum class PlanMethod {
  // Multi-start bound-constrained MMA (NLopt's method of moving asymptotes) with projection of
  // the switching times onto their comfort windows between rounds, over several sleep structures
  // (periodic guess, spontaneous sleep, each with and without pre-shift naps, and the latest
  // sleep: onsets only where D_v reaches 3.43) from the habitual light, pruned by successive
  // halving (a start whose search met its tolerance is not searched again); then, free gap by free
  // gap, a short local search with that gap's sleep replaced by the latest sleep, once with the
  // light as it is and once with the light before each sleep continued into it, the better kept;
  // last, a short local search from the best plan with every light cell at the bound its gradient
  // points to.
  kDefault,
  // The paper's projected gradient descent from its "initial guess based on periodic solution",
  // with the step chosen by a line search over eta in {0} U {10^k : k = -10, -9.8, ..., 2} as in
  // Yin et al.'s public code. Slow; kept as the reproduction baseline.
  kGradientDescent,
  // A wider, slower search towards the frontier, used as the default's oracle in the tests: the
  // default's search, then, free gap by free gap, every sleep structure that fits there (none, one
  // to three sleeps placed early or late, each with or without a nap before a shift when naps are
  // allowed), each from the best plan so far and kept when it improves; then random bang-bang light
  // from the best structure. Every candidate goes through the final pass and the best is returned,
  // so it is never below the default. Its budget is 10 max_total_iterations.
  kThorough,
};

// How the default method covers the horizon.
enum class PlanSearch {
  // One search over the whole window: every trial of every pass runs the model over all of it, so
  // the cost per day grows with the horizon (the search of releases before receding horizons).
  kWholeHorizon,
  // Receding horizon (docs/science.md, "Long rosters"): the whole-horizon search on a window of
  // window_days + overlap_days, of which about window_days are kept (cut where the plan has the
  // worker awake); the exact state there (state_within, as `continue_from` does) starts the next
  // window. The cost per planned day does not grow with the horizon. A horizon that fits one
  // window is searched whole, exactly as kWholeHorizon.
  kRecedingHorizon,
};

struct PlanProgress {
  int iteration = 0;       // iterations completed so far (all starts, all windows together)
  double objective = 0.0;  // best objective found so far [alertness h], as optimized (coarse step),
                           // of the window being searched
  // Days of the horizon planned so far: with windows, the windows kept so far; searched whole, the
  // days before the free gap that the last per-gap pass is searching (0 before that pass).
  double days_planned = 0.0;
  double days_total = 0.0;    // the plan window's length [days]
};

struct PlanOptimizerOptions {
  PlanMethod method = PlanMethod::kDefault;
  // kDefault only (the other methods always search the whole horizon).
  PlanSearch search = PlanSearch::kRecedingHorizon;
  // Receding horizon: horizons up to whole_horizon_days (or one window) are searched whole; longer
  // ones in windows of window_days kept and overlap_days searched beyond them (the look-ahead that
  // keeps the kept days from being planned as if the roster ended there; 3 days lose 14-40 % on
  // rotating rosters, whose nights need a week of preparation; 5 days, the default, cost 7-27 %
  // less per day than 7 at 56-90 days and plan as well or better, ensemble means -0.1 .. +4.8 %:
  // docs/science.md "Long rosters", docs/benchmarks.md "Look-ahead against cost"). A horizon up to
  // window_days + overlap_days + kWindowSlackDays (1) is one window. With per-gap span trials the
  // whole-horizon search got cheaper than 7 + 7-day windows at 56-90 days (stop 31: 13-28 % less
  // CPU per day on the bench's paper problem, objectives -0.2 % .. +7 %), but on a worker's-life
  // roster of 12-hour shifts (two days, two nights, four off) it lost 8 % at 84 days and 1.9 % at
  // 45, where its halving over the starts no longer converged and the windows choose their start
  // afresh from each window's state (docs/science.md, "Long rosters"): the windows stay the
  // default beyond 28 days.
  double whole_horizon_days = 28.0;
  double window_days = 7.0;
  double overlap_days = 5.0;
  // Windows after the first start from the window before's plan over their overlap (with the
  // latest or the model's own sleep after it) instead of every start, and run the per-gap passes
  // on the gaps after the overlap only: about 40 % cheaper per window, but 21 % short on the
  // 28-day rotating roster (measured with 7 days of overlap; the overlap plan holds the window
  // before's sleep structure). Off by default: every window gets the whole-horizon search.
  bool warm_windows = false;
  // Run the per-gap passes in the part of a window's overlap that it will not keep (more than a
  // day past window_days) too. Off (the default), those gaps get them in the next window, which
  // keeps them: 20-30 % cheaper per day at 56-90 days, the same plans on nights and split shifts
  // and better ones on rotating rosters (measured with 7 days of overlap; docs/benchmarks.md,
  // "Long rosters").
  bool per_gap_in_overlap = false;
  // The per-gap passes' trials (a structure for one free gap, then a short local search) search
  // only the span that the trial can change, from the state the plan being improved reaches there,
  // and are accepted by one exact run of the window (docs/science.md, "Per-gap trials over their
  // span"). Plans of up to 15 days searched whole do not use them, since a span covers most of
  // such a window: there every trial searches the whole window, as with this off. Off: every trial
  // searches every variable over the whole window, as releases before 2026-12-24 did (the bench's
  // side-by-side baseline); about gaps x horizon instead of gaps x span.
  bool per_gap_spans = true;
  // Search from this one start only: an index into the default's starts (0 the periodic guess,
  // 1 spontaneous sleep, 2 the latest sleep; with naps, 3 spontaneous sleep and 4 the periodic
  // guess with naps), in every window of a receding horizon (with warm_windows, the later windows
  // have their own two starts and it does not apply to them). The start gets 15 first-round
  // budgets of the successive halving, what a winner among five starts gets over its rounds. -1
  // (the default), or an index past the starts: every start. The gradient-descent method has one
  // start and ignores it. For the optimizer bench's cost bound (`--cost-bound`: what the search
  // costs when the best start is known beforehand).
  int single_start = -1;
  // RK4 step used while optimizing [h]. The returned plan is re-evaluated, and its comfort
  // constraints enforced, at `final_step_hours`, the step a simulation of the plan uses
  // (`simulate`, core/simulation.h); the optimum moves
  // by about 1e-5 relative between the two.
  double optimization_step_hours = 0.25;
  double final_step_hours = 1.0 / 60.0;
  // Spacing of the trace samples the plan will be rendered with [h]: the final pass uses the same
  // knots as `simulate` with that sampling, so that re-simulating the plan reproduces it.
  double output_step_hours = 1.0 / 6.0;
  // Budget: iterations of one local run (an MMA evaluation, or a gradient-descent step with its
  // line search) and the total over all starts. The default method needs about 1600 on 14 night
  // shifts and 2100-2600 on 21-35 (its two per-gap passes grow with the number of free gaps);
  // a run that reaches the total returns its best plan with termination kIterationLimit. With a
  // receding horizon the total is per window.
  int max_iterations_per_start = 300;
  int max_total_iterations = 4000;
  // A local run stops when the objective improves by less than this (relative) over an iteration.
  double relative_tolerance = 1e-7;
  // Called after every iteration with the best objective so far. May be empty.
  std::function<void(const PlanProgress&)> progress;
  // Polled between iterations; when it becomes true the run stops and returns the best plan so
  // far with termination kCancelled. May be null.
  const std::atomic<bool>* cancel = nullptr;
  // When true, a cancelled run returns as soon as it stops, skipping the final pass: its schedule
  // and metrics are then empty. For callers that discard cancelled work (the plan service).
  bool skip_final_pass_when_cancelled = false;
};

enum class PlanTermination {
  kConverged,       // every start met its tolerance
  kIterationLimit,  // some start hit max_iterations_per_start, or the total budget ran out
  kCancelled,
};

struct PlanOutcome {
  PlanSchedule schedule;  // the best plan, constraints enforced at final_step_hours
  PlanMetrics metrics;    // of `schedule`, at final_step_hours
  PlanTermination termination = PlanTermination::kConverged;
  int iterations = 0;
  int evaluations = 0;  // forward (+ adjoint) runs of the model
  int starts = 0;
  int windows = 1;  // receding-horizon windows searched (1: the whole horizon at once)
  double seconds = 0.0;
  // Which search produced the returned plan: the name of its start ("periodic guess",
  // "spontaneous sleep", "latest sleep", with " + latest sleep" when the per-gap pass improved it,
  // " + latest sleep, light continued" when its pass with the light continued into sleep did
  // better, and " + light by gradient sign" when the last pass improved it),
  // "structure search" (thorough, "+ random light" when a random start won), or "spontaneous sleep
  // at the final step" when the final pass kept the model's own sleep.
  std::string structure;
};

PlanOutcome optimize_plan(const PlanProblem& problem, const PlanOptimizerOptions& options = {});

// The optimizer's unit of cost: the CPU time [s] of the calling thread for one forward + adjoint
// run of the model on `problem` at options.optimization_step_hours (median of `repetitions`). A
// plan's CPU time divided by it ("evaluation-equivalents") compares optimizer costs across
// horizons and machine loads. (CPU rather than wall time: on a loaded machine a run of a tenth of a
// millisecond fits in one time slice while a plan spans hundreds, so wall-time ratios grow with
// the load.)
double evaluation_seconds(const PlanProblem& problem, const PlanOptimizerOptions& options = {},
                          int repetitions = 21);

// The baselines every plan is compared with, each with the habitual light and forced wake
// during shifts:
//   spontaneous:    the hybrid model's own sleep (onset at H+, wake at H-);
//   periodic_guess: the paper's initial guess based on the periodic solution (its sleep episodes,
//                   shift time removed, projected causally onto the comfort windows);
//   cns:            circadian necessary sleep (Hong et al. 2021): each episode starts as the
//                   spontaneous one and lasts just until H falls below H+.
PlanSchedule spontaneous_schedule(const PlanProblem& problem, double step_hours = 1.0 / 60.0);
// The simulation the spontaneous baseline runs (and an assessment reports): the habitual light
// within the problem's light limits, awake through shifts and the worker's fixed activities
// (required_wake), the model's own sleep everywhere else, from the problem's start state.
Scenario spontaneous_scenario(const PlanProblem& problem);
PlanSchedule periodic_guess_schedule(const PlanProblem& problem, double step_hours = 1.0 / 60.0);
PlanSchedule cns_schedule(const PlanProblem& problem, double step_hours = 1.0 / 60.0);

// The metrics of a schedule, simulated at `step_hours` exactly as `simulate` runs
// schedule_scenario()
// (explicit sleep, light overrides per cell, the problem's start state: given or entrained).
PlanMetrics evaluate_schedule(const PlanProblem& problem, const PlanSchedule& schedule,
                              double step_hours = 1.0 / 60.0, double output_step_hours = 1.0 / 6.0);

// The Scenario of a schedule for `simulate`: the same start, light and sleep.
Scenario schedule_scenario(const PlanProblem& problem, const PlanSchedule& schedule);

}  // namespace vigil
