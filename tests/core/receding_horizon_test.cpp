// The receding-horizon search (PlanSearch::kRecedingHorizon, core/internal/receding_horizon.cpp):
// long rosters are planned in windows, and the joined plan is still one exact plan of the whole
// window (every constraint re-checked by simulation, the reported objective reproduced), close to
// the whole-horizon search's, with progress in days planned; horizons up to whole_horizon_days are
// searched exactly as before.
#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <vector>

#include "core/plan_optimizer.h"
#include "paper/scenarios.h"
#include "tests/support/plan_checks.h"

using namespace vigil;
using vigil::test::check_constraints;

namespace {

// Nights 22:00-06:00, five on and two off, from 08:00 on day 1, `days` long.
PlanProblem night_weeks(int days, std::vector<ClockChange> clock_changes = {}) {
  PlanProblem p;
  p.duration_hours = 24.0 * days;
  p.clock_hour_at_start = 8.0;
  p.clock_changes = std::move(clock_changes);
  for (int d = 0; d < days; ++d)
    if (d % 7 < 5 && 24.0 * d + 22.0 <= p.duration_hours) p.shifts.push_back({24.0 * d + 14.0, 24.0 * d + 22.0});
  p.light =
      build_light_cells(p.duration_hours, 0.25, 150.0, {}, p.habitual_light, p.clock_hour_at_start, p.clock_changes);
  return p;
}

}  // namespace

TEST_CASE("receding horizon: a 40-day roster with a clock change is one exact plan, planned day by day",
          "[optimizer][receding]") {
  // The clock goes back one hour on day 20 (at 02:00 local): the windows after it read the wall
  // clock from the whole problem's.
  const PlanProblem p = night_weeks(40, {{24.0 * 19 + 18.0, -1.0}});
  PlanOptimizerOptions o;
  std::vector<PlanProgress> seen;
  o.progress = [&](const PlanProgress& pr) { seen.push_back(pr); };
  const PlanOutcome out = optimize_plan(p, o);
  INFO(out.structure << ", " << out.evaluations << " evaluations");
  CHECK(out.windows >= 4);
  CHECK(out.termination == PlanTermination::kConverged);
  check_constraints(p, out.schedule);
  // The reported figures are the joined plan's own, re-simulated over the whole window.
  CHECK(evaluate_schedule(p, out.schedule).objective == Approx(out.metrics.objective).epsilon(1e-9));
  CHECK(out.metrics.objective > evaluate_schedule(p, spontaneous_schedule(p)).objective + 10.0);
  REQUIRE(!seen.empty());
  for (size_t i = 1; i < seen.size(); ++i) {
    CHECK(seen[i].iteration == seen[i - 1].iteration + 1);
    CHECK(seen[i].days_planned >= seen[i - 1].days_planned);
  }
  CHECK(seen.front().days_planned == 0.0);
  CHECK(seen.back().days_total == Approx(40.0));
  // The last window starts after at least 3 windows of 7 days were kept.
  CHECK(seen.back().days_planned >= 21.0);
  CHECK(seen.back().days_planned < 40.0);
}

TEST_CASE("receding horizon: close to the whole-horizon search on a 32-day night roster", "[optimizer][receding]") {
  const PlanProblem p = night_weeks(32);
  PlanOptimizerOptions whole;
  whole.search = PlanSearch::kWholeHorizon;
  const PlanOutcome a = optimize_plan(p, whole);
  const PlanOutcome b = optimize_plan(p, {});
  CHECK(a.windows == 1);
  CHECK(b.windows > 1);
  check_constraints(p, b.schedule);
  INFO("whole " << a.metrics.objective << ", receding " << b.metrics.objective);
  CHECK(b.metrics.objective >= a.metrics.objective - 0.01 * std::fabs(a.metrics.objective));
}

TEST_CASE("receding horizon: horizons up to whole_horizon_days are searched whole, as before",
          "[optimizer][receding]") {
  const PlanProblem p = paper::night_roster(7);
  PlanOptimizerOptions whole;
  whole.search = PlanSearch::kWholeHorizon;
  const PlanOutcome a = optimize_plan(p, whole);
  const PlanOutcome b = optimize_plan(p, {});
  CHECK(b.windows == 1);
  CHECK(b.metrics.objective == a.metrics.objective);
  CHECK(b.evaluations == a.evaluations);
  CHECK(b.structure == a.structure);
  // Shorter windows than the default split even this one; the plan stays exact.
  PlanOptimizerOptions small;
  small.whole_horizon_days = 0;
  small.window_days = 2;
  small.overlap_days = 1;
  const PlanOutcome c = optimize_plan(p, small);
  CHECK(c.windows >= 2);
  check_constraints(p, c.schedule);
  CHECK(evaluate_schedule(p, c.schedule).objective == Approx(c.metrics.objective).epsilon(1e-9));
}

TEST_CASE("receding horizon: a run cancelled in a later window returns a valid plan", "[optimizer][receding]") {
  PlanProblem p = night_weeks(9);
  p.naps = false;
  std::atomic<bool> cancel{false};
  PlanOptimizerOptions o;
  o.whole_horizon_days = 0;
  o.window_days = 3;
  o.overlap_days = 2;
  o.cancel = &cancel;
  o.progress = [&](const PlanProgress& pr) {
    if (pr.days_planned >= 3.0) cancel = true;
  };
  const PlanOutcome out = optimize_plan(p, o);
  CHECK(out.termination == PlanTermination::kCancelled);
  CHECK(out.windows >= 2);
  check_constraints(p, out.schedule);
  // Skipping the final pass when cancelled (the plan service) returns nothing to check.
  cancel = false;
  o.skip_final_pass_when_cancelled = true;
  const PlanOutcome skipped = optimize_plan(p, o);
  CHECK(skipped.termination == PlanTermination::kCancelled);
  CHECK(skipped.schedule.lux.empty());
}
