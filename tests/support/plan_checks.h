// Independent re-checks of a plan's constraints for the optimizer's tests (plan_optimizer_test.cpp,
// plan_properties_test.cpp): light within every cell's bounds, sleep episodes ordered and outside
// shifts, naps only when allowed, and every switch inside its comfort window or with a forced cause,
// with D_v recomputed by simulating the schedule the way `vigil simulate` runs it.
#pragma once

#include <catch2/catch.hpp>

#include <cmath>

#include "core/plan.h"
#include "core/plan_optimizer.h"
#include "core/simulation.h"
#include "core/internal/trace_builder.h"

namespace vigil::test {

inline bool is_shift_end(const PlanProblem& p, double t) {
  for (const Interval& s : p.shifts)
    if (std::fabs(s.end - t) < 1e-9) return true;
  return false;
}

inline bool is_shift_start(const PlanProblem& p, double t) {
  for (const Interval& s : p.shifts)
    if (std::fabs(s.start - t) < 1e-9) return true;
  return false;
}

// Checks a schedule against its constraints with D_v recomputed independently: the schedule is
// simulated the way `vigil simulate` runs it and D_v read at every switch (a knot of that run).
inline void check_constraints(const PlanProblem& p, const PlanSchedule& s) {
  REQUIRE(s.lux.size() == p.light.size());
  for (size_t i = 0; i < s.lux.size(); ++i) {
    REQUIRE(std::isfinite(s.lux[i]));
    CHECK(s.lux[i] >= p.light[i].min_lux);
    CHECK(s.lux[i] <= p.light[i].max_lux);
  }
  SimulationOptions o;
  o.keep_dense = true;
  const SimulationResult r = simulate(ModelKind::kHybridPr, schedule_scenario(p, s), o);
  REQUIRE(r.status == SimulationStatus::kOk);
  params::PhillipsRobinson pr;
  auto drive_at = [&](double t) {
    for (const DenseSample& d : r.dense)
      if (std::fabs(d.t - t) < 1e-9) return sleep_drive(d.H, d.x, d.xc, pr);
    FAIL("no knot at " << t);
    return 0.0;
  };
  double previous_wake = -1.0;
  for (const PlannedEpisode& e : s.episodes) {
    INFO("episode " << e.onset << " - " << e.wake);
    REQUIRE(std::isfinite(e.onset));
    REQUIRE(std::isfinite(e.wake));
    CHECK(e.wake > e.onset);
    CHECK(e.onset >= previous_wake);
    previous_wake = e.wake;
    for (const Interval& sh : p.shifts) CHECK((e.wake <= sh.start || e.onset >= sh.end));
    if (!p.naps) CHECK(e.kind == EpisodeKind::kMain);
    const double on = drive_at(e.onset);
    switch (e.onset_cause) {
      case SwitchCause::kScheduled:
      case SwitchCause::kComfortLimit:
        CHECK(on >= 2.46 - 1e-9);
        CHECK(on <= 3.43 + 1e-9);
        break;
      case SwitchCause::kShiftEnd: CHECK(is_shift_end(p, e.onset)); break;
      case SwitchCause::kWindowStart: CHECK(e.onset == 0.0); break;
      default: FAIL("impossible onset cause");
    }
    if (e.wake < p.duration_hours) {
      const double off = drive_at(e.wake);
      switch (e.wake_cause) {
        case SwitchCause::kScheduled:
        case SwitchCause::kComfortLimit:
          CHECK(off >= 1.45 - 1e-9);
          CHECK(off <= 2.11 + 1e-9);
          break;
        case SwitchCause::kShiftStart: CHECK(is_shift_start(p, e.wake)); break;
        default: FAIL("impossible wake cause");
      }
    } else {
      CHECK(e.wake_cause == SwitchCause::kWindowEnd);
    }
  }
}

}  // namespace vigil::test
