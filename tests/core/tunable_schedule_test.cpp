// The adjoint gradient of the tunable-schedule run against central finite differences, on random
// light and sleep schedules of a three-night roster.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "core/internal/entrainment.h"
#include "core/plan_optimizer.h"
#include "core/internal/time_grid.h"
#include "core/internal/tunable_schedule.h"
#include "core/plan_recovery.h"

using namespace vigil;

namespace {

// Three nights 23:00-07:00, horizon 08:00 day 1 -> 07:00 day 4 (the paper's scenario).
// With `life` (issue 23): two free days after the last night with the recovery term, commutes of
// 60 / 30 min at fixed light and the ward's light fixed on shift.
PlanProblem three_nights(PlanObjective objective, bool life = false) {
  PlanProblem p;
  p.duration_hours = life ? 71.0 + 48.0 : 71.0;
  p.clock_hour_at_start = 8.0;
  for (int d = 0; d < 3; ++d) p.shifts.push_back({15.0 + 24.0 * d, 23.0 + 24.0 * d});
  p.objective = objective;
  std::vector<LightLimit> limits;
  if (life) {
    p.activities = commute_activities(p.shifts, 1.0, 0.5, 100.0, p.duration_hours);
    limits = life_light_limits(p, 300.0, 300.0);
    p.recovery = true;
  }
  p.light = build_light_cells(p.duration_hours, 0.25, 150.0, limits, p.habitual_light, p.clock_hour_at_start);
  return p;
}

struct Fixture {
  PlanProblem problem;
  HybridPrModel model{24.2};
  SwitchedRun<HybridPrModel> start;
  std::vector<double> knots;
  explicit Fixture(PlanObjective objective, double step, bool life = false) : problem(three_nights(objective, life)) {
    SimulationOptions o;
    start = entrain_memoized(model, 24.2, problem.habitual_light, problem.clock_hour_at_start, o).start;
    PlanSchedule empty;
    empty.lux.assign(problem.light.size(), 0.0);
    Scenario sc = schedule_scenario(problem, empty);
    sc.sleep.reset();
    knots = build_time_grid(sc, step, problem.duration_hours + 1).knots;
  }
};

double rel_err(double a, double b) { return std::fabs(a - b) / std::max({std::fabs(a), std::fabs(b), 1e-3}); }

}  // namespace

TEST_CASE("tunable schedule: adjoint gradient matches central differences", "[optimizer][gradient]") {
  // The third pass: the shift objective with commutes, ward light and the recovery term.
  for (int pass = 0; pass < 3; ++pass) {
    const PlanObjective objective = pass == 1 ? PlanObjective::kCumulativeAlertness : PlanObjective::kShiftAlertness;
    const bool life = pass == 2;
    for (double step : {0.25, 1.0 / 60.0}) {
      Fixture f(objective, step, life);
      if (life) REQUIRE(!recovery_windows(f.problem).spans.empty());
      TunableScheduleRun run(f.problem, f.model, f.start.state, f.start.beta, f.knots);
      std::mt19937 rng(life ? 13 : objective == PlanObjective::kShiftAlertness ? 7 : 11);
      std::uniform_real_distribution<double> U(0.0, 1.0);
      for (int trial = 0; trial < 3; ++trial) {
        TunableInput in;
        for (size_t i = 0; i < f.problem.light.size(); ++i)
          in.drive.push_back(std::sqrt(150.0) * (0.05 + 0.9 * U(rng)));
        // Per gap: a main sleep after the shift and a nap before the next one.
        const auto gaps = free_gaps(f.problem);
        for (size_t g = 0; g < gaps.size(); ++g) {
          const double a = gaps[g].start, b = gaps[g].end;
          if (gaps[g].after_shift) {
            in.episodes.push_back({int(g), a + 0.3 + U(rng), a + 4.0 + 3.0 * U(rng), EpisodeKind::kMain});
            if (gaps[g].before_shift)
              in.episodes.push_back({int(g), b - 3.0 + U(rng), b - 0.5 * U(rng) - 0.2, EpisodeKind::kNap});
          } else {
            in.episodes.push_back({int(g), a + 4.0 + 3.0 * U(rng), a + 6.5 + U(rng), EpisodeKind::kNap});
          }
          if (life && !gaps[g].before_shift)  // the free days: a sleep each night
            for (double night = a + 14.0; night + 8.0 < b; night += 24.0)
              in.episodes.push_back({int(g), night + U(rng), night + 7.0 + U(rng), EpisodeKind::kMain});
        }
        std::vector<PlannedEpisode> eff;
        const double J = run.forward(in, &eff, true);
        REQUIRE(std::isfinite(J));
        const TunableGradient g = run.gradient(in);
        const double eps_v = 1e-5, eps_t = 1e-6;
        int checked = 0, nonzero_times = 0;
        for (size_t i = 0; i < in.drive.size(); i += 7) {
          TunableInput a = in, b = in;
          a.drive[i] += eps_v;
          b.drive[i] -= eps_v;
          const double fd = (run.forward(a, nullptr, false) - run.forward(b, nullptr, false)) / (2 * eps_v);
          INFO("cell " << i << " adjoint " << g.drive[i] << " fd " << fd);
          CHECK(rel_err(g.drive[i], fd) < 1e-4);
          ++checked;
        }
        for (size_t e = 0; e < in.episodes.size(); ++e) {
          for (int which = 0; which < 2; ++which) {
            TunableInput a = in, b = in;
            (which ? a.episodes[e].wake : a.episodes[e].onset) += eps_t;
            (which ? b.episodes[e].wake : b.episodes[e].onset) -= eps_t;
            const double fd = (run.forward(a, nullptr, false) - run.forward(b, nullptr, false)) / (2 * eps_t);
            const double ad = which ? g.wake[e] : g.onset[e];
            INFO("episode " << e << (which ? " wake" : " onset") << " adjoint " << ad << " fd " << fd);
            CHECK(rel_err(ad, fd) < 1e-4);
            if (ad != 0.0) ++nonzero_times;
          }
        }
        CHECK(checked > 10);
        CHECK(nonzero_times >= 2);  // the test exercises requested times, not only clamped ones
      }
    }
  }
}

// The per-gap trials' spans (Problem::focus in plan_optimizer.cpp): a run over a span of the knot
// grid, started from the state a whole run reached at its first knot, must be that whole run
// restricted to the span (objective, episodes), a span to the grid's end with the objective before
// it must give the whole window's objective of an input changed only inside the span, and its
// adjoint must be the gradient of the span's objective.
TEST_CASE("tunable schedule: span runs restrict the whole run, with an exact adjoint", "[optimizer][gradient]") {
  Fixture f(PlanObjective::kShiftAlertness, 0.25);
  TunableScheduleRun run(f.problem, f.model, f.start.state, f.start.beta, f.knots);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  TunableInput in;
  for (size_t i = 0; i < f.problem.light.size(); ++i) in.drive.push_back(std::sqrt(150.0) * (0.05 + 0.9 * U(rng)));
  const auto gaps = free_gaps(f.problem);
  for (size_t g = 0; g < gaps.size(); ++g)
    if (gaps[g].after_shift) in.episodes.push_back({int(g), gaps[g].start + 0.5 + U(rng), gaps[g].start + 6.0 + U(rng), EpisodeKind::kMain});
  std::vector<PlannedEpisode> whole_eff;
  const double J_whole = run.forward(in, &whole_eff, false);
  const std::vector<TunableScheduleRun::SpanStart> states = run.knot_states();
  const std::vector<double>& knots = run.knots();
  // From the second shift's start (required wakefulness) to the third shift's end.
  auto knot_at = [&](double t) {
    size_t k = 0;
    while (k + 1 < knots.size() && knots[k] < t - 1e-9) ++k;
    REQUIRE(std::fabs(knots[k] - t) < 1e-9);
    return k;
  };
  const size_t first = knot_at(f.problem.shifts[1].start), end = knot_at(f.problem.shifts[2].end);
  REQUIRE(run.in_required_wake(first));

  run.set_span(first, end, states[first]);
  std::vector<PlannedEpisode> span_eff;
  const double J_span = run.forward(in, &span_eff, true);
  CHECK(J_span == Approx(states[end].J_before - states[first].J_before).epsilon(1e-12));
  CHECK(std::fabs(J_span) > 1.0);  // the span holds two shifts' alertness, not nothing
  std::vector<PlannedEpisode> expected;
  for (const PlannedEpisode& e : whole_eff)
    if (e.onset >= knots[first] && e.wake <= knots[end]) expected.push_back(e);
  REQUIRE(span_eff.size() == expected.size());
  REQUIRE(!expected.empty());
  for (size_t i = 0; i < expected.size(); ++i) {
    CHECK(span_eff[i].onset == Approx(expected[i].onset).margin(1e-12));
    CHECK(span_eff[i].wake == Approx(expected[i].wake).margin(1e-12));
  }

  // The adjoint of the span's objective: zero before the span, central differences inside it.
  const TunableGradient g = run.gradient(in);
  int inside = 0;
  for (size_t i = 0; i < in.drive.size(); i += 5) {
    const LightCell& c = f.problem.light[i];
    if (c.end <= knots[first] + 1e-9) {
      CHECK(g.drive[i] == 0.0);
      continue;
    }
    if (c.start >= knots[end] - 1e-9) continue;
    TunableInput a = in, b = in;
    a.drive[i] += 1e-5;
    b.drive[i] -= 1e-5;
    const double fd = (run.forward(a, nullptr, false) - run.forward(b, nullptr, false)) / 2e-5;
    INFO("cell " << i << " adjoint " << g.drive[i] << " fd " << fd);
    CHECK(rel_err(g.drive[i], fd) < 1e-4);
    ++inside;
  }
  CHECK(inside > 5);

  // An input changed inside the span only: the span to the grid's end, with the objective before
  // it, is the whole run of that input.
  TunableInput changed = in;
  for (size_t i = 0; i < changed.drive.size(); ++i)
    if (f.problem.light[i].start >= knots[first] - 1e-9) changed.drive[i] *= 0.5;
  run.clear_span();
  const double J_changed = run.forward(changed, nullptr, false);
  CHECK(std::fabs(J_changed - J_whole) > 1e-3);  // the change matters
  run.set_span(first, run.grid_steps(), states[first], true);
  CHECK(run.forward(changed, nullptr, false) == Approx(J_changed).epsilon(1e-12));
}
