// The rosters the optimizer benches plan, shared by bench_optimizer.cpp and bench_ensemble.cpp.
// Header-only and on the public API (core/plan.h, paper/), so that
// scripts/validation/ensemble-compare can compile bench_ensemble.cpp against an earlier
// revision's core and plan exactly these rosters there: it includes this file by its own
// directory ("bench_rosters.h"), which takes this tree's copy whatever the include path.
#pragma once

#include <random>
#include <string>
#include <vector>

#include "core/plan.h"
#include "paper/roster_families.h"
#include "paper/scenarios.h"

namespace vigil::bench {

// Long rosters (issue 25, bench_optimizer.cpp section (g)): repeating weekly-ish patterns from
// 08:00 on day 1, `days` long, on the paper's problem (free light, no commute, no light rules, no
// recovery term). Kinds:
//   night:    22:00-06:00, five on, two off;
//   rotating: two days 07:00-15:00, two evenings 15:00-23:00, two nights 23:00-07:00, two off;
//   evening:  15:00-23:00, five on, two off;
//   split:    07:00-11:00 and 17:00-21:00, five on, two off;
//   12-hour:  two days 07:00-19:00, two nights 19:00-07:00, four off.
enum class LongKind { kNight, kRotating, kEvening, kSplit, kTwelveHour };
constexpr LongKind kLongKinds[] = {LongKind::kNight, LongKind::kRotating, LongKind::kEvening, LongKind::kSplit,
                                   LongKind::kTwelveHour};

inline const char* long_kind_name(LongKind k) {
  switch (k) {
    case LongKind::kNight: return "night";
    case LongKind::kRotating: return "rotating";
    case LongKind::kEvening: return "evening";
    case LongKind::kSplit: return "split";
    case LongKind::kTwelveHour: return "12-hour";
  }
  return "?";
}

inline PlanProblem long_roster(LongKind kind, int days) {
  const double duration = 24.0 * days;
  std::vector<Interval> shifts;
  auto add = [&](int day, double clock, double hours) {
    const double a = 24.0 * day + clock - 8.0;
    if (a >= 0 && a + hours <= duration) shifts.push_back({a, a + hours});
  };
  for (int d = 0; d < days + 1; ++d) {
    const int week = d % 7, cycle8 = d % 8;
    switch (kind) {
      case LongKind::kNight:
        if (week < 5) add(d, 22.0, 8.0);
        break;
      case LongKind::kRotating:
        if (cycle8 < 2) add(d, 7.0, 8.0);
        else if (cycle8 < 4) add(d, 15.0, 8.0);
        else if (cycle8 < 6) add(d, 23.0, 8.0);
        break;
      case LongKind::kEvening:
        if (week < 5) add(d, 15.0, 8.0);
        break;
      case LongKind::kSplit:
        if (week < 5) {
          add(d, 7.0, 4.0);
          add(d, 17.0, 4.0);
        }
        break;
      case LongKind::kTwelveHour:
        if (cycle8 < 2) add(d, 7.0, 12.0);
        else if (cycle8 < 4) add(d, 19.0, 12.0);
        break;
    }
  }
  return paper::make_problem(duration, 8.0, shifts, PlanObjective::kShiftAlertness, true);
}

// The night rosters of 3, 7, 14 and 28 nights and the first kRosterFamilySamples rosters of every
// family, seeded as tests/core/plan_families_test.cpp: `row(name, problem)` for each.
template <class Row>
void for_each_bench_roster(const Row& row) {
  for (int days : {3, 7, 14, 28}) row("nights x" + std::to_string(days), paper::night_roster(days));
  for (paper::RosterFamily f : paper::kRosterFamilies) {
    std::mt19937 rng(paper::kRosterFamilySeed);
    for (int i = 0; i < paper::kRosterFamilySamples; ++i) {
      const PlanProblem p = paper::roster_family_roster(f, rng);
      row(std::string(paper::roster_family_name(f)) + " #" + std::to_string(i) + (p.naps ? " naps" : ""), p);
    }
  }
}

// The two rotating rosters of seed 777 that tests/core/plan_families_test.cpp plans (the default
// fell 7 % and 12 % short of thorough there before its light-continued per-gap pass).
template <class Row>
void for_each_seed_777_case(const Row& row) {
  std::mt19937 rng(777u);
  for (int i = 0; i < 10; ++i) {
    const PlanProblem p = paper::roster_family_roster(paper::RosterFamily::kRotating, rng);
    if (i == 2 || i == 9) row("rotating 777 #" + std::to_string(i) + (p.naps ? " naps" : ""), p);
  }
}

}  // namespace vigil::bench
