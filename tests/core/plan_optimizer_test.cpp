// The optimizer on random rosters: every returned plan satisfies its constraints exactly, scores at
// least its spontaneous baseline, and can be observed and cancelled.
#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <random>
#include <string>

#include "core/plan_optimizer.h"
#include "paper/scenarios.h"
#include "tests/support/plan_checks.h"

using namespace vigil;
using vigil::test::check_constraints;

namespace {

PlanProblem random_roster(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  PlanProblem p;
  p.clock_hour_at_start = std::floor(24 * U(rng));
  const int n = 2 + static_cast<int>(3 * U(rng));
  double t = 6.0 + 10.0 * U(rng);
  for (int i = 0; i < n; ++i) {
    const double len = 4.0 + 8.0 * U(rng);
    p.shifts.push_back({t, t + len});
    t += len + 10.0 + 14.0 * U(rng);
  }
  p.duration_hours = std::ceil(t);
  p.tau_hours = 23.9 + 0.6 * U(rng);
  p.objective = U(rng) < 0.5 ? PlanObjective::kShiftAlertness : PlanObjective::kCumulativeAlertness;
  p.naps = U(rng) < 0.5;
  std::vector<LightLimit> limits;
  // Workplace lighting fixed at 300 lux during the first shift, and a dark window somewhere.
  limits.push_back({p.shifts[0].start, p.shifts[0].end, 300.0, 300.0});
  const double d = p.duration_hours * U(rng);
  limits.push_back({d, d + 3.0, 0.0, 10.0});
  p.light = build_light_cells(p.duration_hours, 0.25, 150.0, limits, p.habitual_light, p.clock_hour_at_start);
  return p;
}

}  // namespace

TEST_CASE("optimizer: random rosters give feasible plans at least as good as spontaneous sleep", "[optimizer]") {
  std::mt19937 rng(20261213);
  for (int roster = 0; roster < 6; ++roster) {
    const PlanProblem p = random_roster(rng);
    INFO("roster " << roster << ": " << p.shifts.size() << " shifts over " << p.duration_hours << " h, clock "
                   << p.clock_hour_at_start << ", naps " << p.naps);
    PlanOptimizerOptions o;
    o.max_total_iterations = 600;
    const PlanOutcome out = optimize_plan(p, o);
    REQUIRE(std::isfinite(out.metrics.objective));
    check_constraints(p, out.schedule);
    const PlanMetrics spont = evaluate_schedule(p, spontaneous_schedule(p));
    CHECK(out.metrics.objective >= spont.objective - 1e-6);
    // The baselines obey the roster too (their comfort windows are not the optimizer's).
    for (const PlanSchedule& b : {spontaneous_schedule(p), periodic_guess_schedule(p)}) {
      for (const PlannedEpisode& e : b.episodes)
        for (const Interval& sh : p.shifts) CHECK((e.wake <= sh.start || e.onset >= sh.end));
      vigil::test::check_onsets(p, b);  // and the onset rule
    }
  }
}

TEST_CASE("optimizer: progress is reported and a run can be cancelled between iterations", "[optimizer]") {
  std::mt19937 rng(5);
  const PlanProblem p = random_roster(rng);
  std::atomic<bool> cancel{false};
  std::vector<PlanProgress> seen;
  PlanOptimizerOptions o;
  o.cancel = &cancel;
  o.progress = [&](const PlanProgress& pr) {
    seen.push_back(pr);
    if (pr.iteration == 12) cancel = true;
  };
  const PlanOutcome out = optimize_plan(p, o);
  CHECK(out.termination == PlanTermination::kCancelled);
  REQUIRE(seen.size() >= 12);
  CHECK(seen.size() <= 13);
  for (size_t i = 1; i < seen.size(); ++i) {
    CHECK(seen[i].iteration == seen[i - 1].iteration + 1);
    CHECK(seen[i].objective >= seen[i - 1].objective);
  }
  check_constraints(p, out.schedule);  // the best plan so far is still a valid plan
}

TEST_CASE("optimizer: the default method reaches at least the paper's gradient descent", "[optimizer]") {
  PlanProblem p;
  p.duration_hours = 71.0;
  p.clock_hour_at_start = 8.0;
  for (int d = 0; d < 3; ++d) p.shifts.push_back({15.0 + 24.0 * d, 23.0 + 24.0 * d});
  p.light = build_light_cells(71.0, 0.25, 150.0, {}, p.habitual_light, 8.0);
  PlanOptimizerOptions gd;
  gd.method = PlanMethod::kGradientDescent;
  const PlanOutcome a = optimize_plan(p, gd);
  const PlanOutcome b = optimize_plan(p, {});
  CHECK(b.metrics.objective >= a.metrics.objective - 1e-6);
  check_constraints(p, a.schedule);
  check_constraints(p, b.schedule);
  // Re-simulating the plan reproduces the objective it reports.
  CHECK(evaluate_schedule(p, b.schedule).objective == Approx(b.metrics.objective).epsilon(1e-9));
}

// The default budget (max_total_iterations) must hold a three-week roster's whole search: its two
// per-gap passes grow with the number of free gaps, and a plan that runs out of budget is returned
// with termination kIterationLimit and the API's budget warning (about 2100 evaluations here
// against 4000; docs/benchmarks.md).
TEST_CASE("optimizer: a nine-week rotating roster searched whole is exact, with progress in days",
          "[optimizer]") {
  // Two days 07:00-15:00, two evenings 15:00-23:00, two nights 23:00-07:00, two off, from 08:00.
  PlanProblem p;
  p.duration_hours = 24.0 * 63;
  p.clock_hour_at_start = 8.0;
  for (int d = 0; d < 63; ++d) {
    const double clock = d % 8 < 2 ? 7.0 : d % 8 < 4 ? 15.0 : d % 8 < 6 ? 23.0 : -1.0;
    const double start = 24.0 * d + clock - 8.0;
    if (clock >= 0 && start >= 0 && start + 8.0 <= p.duration_hours) p.shifts.push_back({start, start + 8.0});
  }
  p.light = build_light_cells(p.duration_hours, 0.25, 150.0, {}, p.habitual_light, p.clock_hour_at_start);
  PlanOptimizerOptions o;
  o.whole_horizon_days = 92;  // no receding-horizon windows (the default beyond 28 days)
  std::vector<PlanProgress> seen;
  o.progress = [&](const PlanProgress& pr) { seen.push_back(pr); };
  const PlanOutcome out = optimize_plan(p, o);
  INFO(out.evaluations << " evaluations, structure " << out.structure);
  CHECK(out.termination == PlanTermination::kConverged);
  CHECK(out.windows == 1);
  check_constraints(p, out.schedule);
  // The per-gap trials searched spans; the plan and its figures are one causal run of the window.
  CHECK(evaluate_schedule(p, out.schedule).objective == Approx(out.metrics.objective).epsilon(1e-9));
  CHECK(out.metrics.objective > evaluate_schedule(p, spontaneous_schedule(p)).objective + 20.0);
  REQUIRE(!seen.empty());
  bool midway = false;
  for (size_t i = 1; i < seen.size(); ++i) {
    CHECK(seen[i].days_planned >= seen[i - 1].days_planned);
    midway = midway || (seen[i].days_planned > 20.0 && seen[i].days_planned < 63.0);
  }
  CHECK(seen.front().days_planned == 0.0);
  CHECK(seen.back().days_total == Approx(63.0));
  CHECK(midway);  // the last per-gap pass reports the days before the gap it is searching
}

TEST_CASE("optimizer: a three-week night roster converges within the default budget", "[optimizer]") {
  const PlanProblem p = paper::night_roster(21);
  const PlanOptimizerOptions o;
  const PlanOutcome out = optimize_plan(p, o);
  INFO(out.evaluations << " evaluations, " << out.iterations << " iterations, structure " << out.structure);
  CHECK(out.termination == PlanTermination::kConverged);
  CHECK(out.iterations < o.max_total_iterations);
  check_constraints(p, out.schedule);
  CHECK(out.metrics.objective > evaluate_schedule(p, spontaneous_schedule(p)).objective);
}

// PlanOptimizerOptions::single_start (the optimizer bench's cost bound): the search runs from that
// start alone, names it in the plan's structure, and keeps every constraint; an index past the
// starts means every start.
TEST_CASE("optimizer: a single start searches from that start alone", "[optimizer]") {
  const PlanProblem p = paper::night_roster(3);
  PlanOptimizerOptions o;
  const PlanOutcome every = optimize_plan(p, o);
  CHECK(every.starts == 5);  // naps: periodic, spontaneous, latest, each of the first two with naps
  // The structure names the start, then the passes that improved on it (" + latest sleep", ...).
  const std::string names[] = {"periodic guess", "spontaneous sleep", "latest sleep",
                               "spontaneous sleep + naps", "periodic guess + naps"};
  for (int start = 0; start < 5; ++start) {
    INFO("start " << start);
    o.single_start = start;
    const PlanOutcome one = optimize_plan(p, o);
    INFO("structure " << one.structure);
    CHECK(one.starts == 1);
    CHECK(one.structure.rfind(names[start], 0) == 0);
    if (start < 2) CHECK(one.structure.rfind(names[start] + " + naps", 0) != 0);
    CHECK(one.termination == PlanTermination::kConverged);
    check_constraints(p, one.schedule);
  }
  o.single_start = 5;
  CHECK(optimize_plan(p, o).starts == 5);
}

// Plans searched whole of up to 15 days give every per-gap trial the whole window
// (kWholeWindowTrialsUpToDays): there the default is exactly the search with per_gap_spans off;
// beyond, its trials search their spans and the search takes another path.
TEST_CASE("optimizer: per-gap span trials only beyond 15 days searched whole", "[optimizer]") {
  PlanOptimizerOptions spans, whole;
  whole.per_gap_spans = false;
  const PlanProblem week = paper::night_roster(7);
  const PlanOutcome a = optimize_plan(week, spans), b = optimize_plan(week, whole);
  CHECK(a.evaluations == b.evaluations);
  CHECK(a.metrics.objective == b.metrics.objective);
  const PlanProblem sixteen = paper::night_roster(16);
  REQUIRE(sixteen.duration_hours > 24.0 * 15);
  const PlanOutcome c = optimize_plan(sixteen, spans), d = optimize_plan(sixteen, whole);
  CHECK(c.evaluations != d.evaluations);
  check_constraints(sixteen, c.schedule);
}
