// Independent re-checks of a plan's constraints, shared by every test that produces a plan
// (plan_optimizer_test.cpp, plan_properties_test.cpp, plan_scenarios_test.cpp, plan_families_test.cpp):
// light within every cell's bounds, sleep episodes ordered, inside the window and outside shifts,
// naps only when allowed, and every switch inside its comfort window -- onsets D_v in [2.46, 3.43],
// wakes D_v in [1.45, 2.11] -- with D_v recomputed by simulating the schedule the way
// `vigil simulate` runs it. There is no blanket exemption: a switch may lie outside its window only
// when its cause is a forced one, it lies on the bound that forced it, and the recomputed drive
// shows it was forced:
//   - an onset at a shift's end (kShiftEnd) with D_v above 3.43 there (the worker could not stay
//     awake any longer); the asleep entrained state at the window's start (kWindowStart);
//   - a wake at a shift's start (kShiftStart) or the window's end (kWindowEnd) with D_v above 2.11
//     (woken before the worker could wake by themselves; below 1.45 they would already be awake).
#pragma once

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "core/plan.h"
#include "core/plan_optimizer.h"
#include "core/simulation.h"
#include "core/internal/trace_builder.h"

namespace vigil::test {

inline constexpr double kOnsetMin = 2.46, kOnsetMax = 3.43;  // comfort window of an onset [mV]
inline constexpr double kWakeMin = 1.45, kWakeMax = 2.11;    // comfort window of a wake [mV]
// Tolerance on a recomputed drive [mV]: the plan's switches are whole seconds, rounded to the side
// where the window holds, so the simulated drive meets the window to rounding error.
inline constexpr double kDriveTolerance = 1e-6;
inline constexpr double kTimeTolerance = 1e-6;  // [h]

inline bool is_shift_end(const PlanProblem& p, double t) {
  return std::any_of(p.shifts.begin(), p.shifts.end(),
                     [&](const Interval& s) { return std::fabs(s.end - t) <= kTimeTolerance; });
}

inline bool is_shift_start(const PlanProblem& p, double t) {
  return std::any_of(p.shifts.begin(), p.shifts.end(),
                     [&](const Interval& s) { return std::fabs(s.start - t) <= kTimeTolerance; });
}

inline std::string describe(const PlannedEpisode& e) {
  std::ostringstream s;
  s << "episode " << e.onset << " -> " << e.wake << " (causes " << static_cast<int>(e.onset_cause)
    << "/" << static_cast<int>(e.wake_cause) << ", reported drives " << e.onset_drive << "/"
    << e.wake_drive << ")";
  return s.str();
}

// Whether the schedule's reported drives (PlannedEpisode::onset_drive / wake_drive) are compared
// with the recomputed ones: plans read back from JSON carry them rounded, or not at all.
enum class ReportedDrives { kExact, kRounded, kAbsent };

// D_v of the explicit-sleep simulation of a schedule, read at its knots (every switch is one).
class SimulatedDrive {
 public:
  SimulatedDrive(const PlanProblem& p, const PlanSchedule& s) {
    SimulationOptions o;
    o.keep_dense = true;
    r_ = simulate(ModelKind::kHybridPr, schedule_scenario(p, s), o);
    REQUIRE(r_.status == SimulationStatus::kOk);
  }
  double at(double t) const {
    const auto it = std::lower_bound(r_.dense.begin(), r_.dense.end(), t - 1e-9,
                                     [](const DenseSample& d, double v) { return d.t < v; });
    if (it == r_.dense.end() || std::fabs(it->t - t) > 1e-9) {
      FAIL("no knot at " << t);
      return 0.0;
    }
    return sleep_drive(it->H, it->x, it->xc, pr_);
  }

 private:
  SimulationResult r_;
  params::PhillipsRobinson pr_;
};

// The onset rule for one episode with its recomputed onset drive `on`: D_v in [2.46, 3.43], or
// above 3.43 at a shift's end (forced), or the asleep start of the window; never below 2.46.
inline void check_onset(const PlanProblem& p, const PlannedEpisode& e, double on) {
  INFO("recomputed onset drive " << on);
  const bool forced = e.onset_cause == SwitchCause::kShiftEnd && is_shift_end(p, e.onset) && on > kOnsetMax;
  CHECK(on >= kOnsetMin - kDriveTolerance);
  if (!forced) CHECK(on <= kOnsetMax + kDriveTolerance);
  if (e.onset_cause == SwitchCause::kShiftEnd) CHECK(is_shift_end(p, e.onset));
}

// Only the onset rule, for schedules that are not plans (the CNS baseline, whose wakes follow
// their own definition).
inline void check_onsets(const PlanProblem& p, const PlanSchedule& s) {
  const SimulatedDrive drive(p, s);
  for (const PlannedEpisode& e : s.episodes) {
    INFO(describe(e));
    if (e.onset_cause == SwitchCause::kWindowStart) CHECK(e.onset == 0.0);
    else check_onset(p, e, drive.at(e.onset));
  }
}

// Checks a schedule against its constraints with D_v recomputed independently: the schedule is
// simulated the way `vigil simulate` runs it and D_v read at every switch (a knot of that run).
inline void check_constraints(const PlanProblem& p, const PlanSchedule& s,
                              ReportedDrives reported = ReportedDrives::kExact) {
  REQUIRE(s.lux.size() == p.light.size());
  for (size_t i = 0; i < s.lux.size(); ++i) {
    INFO("light cell " << i << " [" << p.light[i].start << ", " << p.light[i].end << ")");
    REQUIRE(std::isfinite(s.lux[i]));
    CHECK(s.lux[i] >= p.light[i].min_lux);
    CHECK(s.lux[i] <= p.light[i].max_lux);
  }
  const SimulatedDrive drive(p, s);
  auto drive_at = [&](double t) { return drive.at(t); };
  auto check_reported = [&](double reported_drive, double recomputed) {
    if (reported == ReportedDrives::kExact) CHECK(reported_drive == Approx(recomputed).margin(1e-9));
    if (reported == ReportedDrives::kRounded) CHECK(reported_drive == Approx(recomputed).margin(1e-6));
  };
  double previous_wake = -1.0;
  for (const PlannedEpisode& e : s.episodes) {
    INFO(describe(e));
    REQUIRE(std::isfinite(e.onset));
    REQUIRE(std::isfinite(e.wake));
    CHECK(e.onset >= 0.0);
    CHECK(e.wake <= p.duration_hours + kTimeTolerance);
    CHECK(e.wake > e.onset);
    CHECK(e.onset >= previous_wake);
    previous_wake = e.wake;
    for (const Interval& sh : p.shifts) {
      INFO("shift " << sh.start << " -> " << sh.end);
      CHECK(std::min(e.wake, sh.end) - std::max(e.onset, sh.start) <= kTimeTolerance);
    }
    if (!p.naps) CHECK(e.kind == EpisodeKind::kMain);

    if (e.onset_cause == SwitchCause::kWindowStart) {
      CHECK(e.onset == 0.0);
    } else {
      const double on = drive_at(e.onset);
      check_reported(e.onset_drive, on);
      check_onset(p, e, on);
      CHECK((e.onset_cause == SwitchCause::kScheduled || e.onset_cause == SwitchCause::kComfortLimit ||
             e.onset_cause == SwitchCause::kShiftEnd));
    }

    const bool at_window_end = e.wake >= p.duration_hours - kTimeTolerance;
    if (at_window_end) {
      CHECK(e.wake_cause == SwitchCause::kWindowEnd);
      continue;  // the sleep is clipped, not ended: no wake to check
    }
    const double off = drive_at(e.wake);
    INFO("recomputed wake drive " << off);
    check_reported(e.wake_drive, off);
    const bool forced = e.wake_cause == SwitchCause::kShiftStart && is_shift_start(p, e.wake) &&
                        off > kWakeMax;
    CHECK(off >= kWakeMin - kDriveTolerance);
    if (!forced) CHECK(off <= kWakeMax + kDriveTolerance);
    CHECK((e.wake_cause == SwitchCause::kScheduled || e.wake_cause == SwitchCause::kComfortLimit ||
           e.wake_cause == SwitchCause::kShiftStart));
    if (e.wake_cause == SwitchCause::kShiftStart) CHECK(is_shift_start(p, e.wake));
  }
}

}  // namespace vigil::test
