// The search's spread on one build (scripts/validation/ensemble-compare compiles this against two):
// per roster, the default planned K times with the intrinsic period tau moved by k * 1e-12 h
// (k = 0 .. K-1), a few units in the last place of tau. Uses only the public API that every
// release since 2026-12-23 has, so that the same program measures an older build.
//   ensemble K WHICH MAX_DAYS [ONLY]
// WHICH: long (the optimizer bench's long rosters up to MAX_DAYS), families (the night rosters, the
// family rosters of the bench's section (d) and the two rotating rosters of seed 777 that
// tests/core/plan_families_test.cpp plans) or all; ONLY: a substring of the roster names to keep.
// Prints per roster: name | J mean, min, max, (max - min) / |mean| | CPU ms per worker-day.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <string>
#include "core/plan_optimizer.h"
#include "paper/roster_families.h"
#include "paper/scenarios.h"
using namespace vigil;
static double cpu() { timespec ts{}; clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts); return ts.tv_sec + 1e-9 * ts.tv_nsec; }
PlanProblem long_roster(int kind, int days) {
  const double duration = 24.0 * days;
  std::vector<Interval> shifts;
  auto add = [&](int day, double clock, double hours) { const double a = 24.0 * day + clock - 8.0; if (a >= 0 && a + hours <= duration) shifts.push_back({a, a + hours}); };
  for (int d = 0; d < days + 1; ++d) {
    const int week = d % 7, c8 = d % 8;
    switch (kind) {
      case 0: if (week < 5) add(d, 22.0, 8.0); break;
      case 1: if (c8 < 2) add(d, 7.0, 8.0); else if (c8 < 4) add(d, 15.0, 8.0); else if (c8 < 6) add(d, 23.0, 8.0); break;
      case 2: if (week < 5) add(d, 15.0, 8.0); break;
      case 3: if (week < 5) { add(d, 7.0, 4.0); add(d, 17.0, 4.0); } break;
      case 4: if (c8 < 2) add(d, 7.0, 12.0); else if (c8 < 4) add(d, 19.0, 12.0); break;
    }
  }
  return paper::make_problem(duration, 8.0, shifts, PlanObjective::kShiftAlertness, true);
}
int main(int argc, char** argv) {
  const int K = argc > 1 ? std::max(1, std::atoi(argv[1])) : 6;
  const std::string which = argc > 2 ? argv[2] : "all";
  const int max_days = argc > 3 ? std::atoi(argv[3]) : 28;
  optimize_plan(long_roster(0, 3));
  const std::string only = argc > 4 ? argv[4] : "";
  auto row = [&](const std::string& name, const PlanProblem& p0) {
    if (!only.empty() && name.find(only) == std::string::npos) return;
    double sum = 0, lo = INFINITY, hi = -INFINITY, c = 0;
    for (int k = 0; k < K; ++k) {
      PlanProblem p = p0; p.tau_hours += 1e-12 * k;
      const double c0 = cpu();
      const double J = optimize_plan(p).metrics.objective;
      c += cpu() - c0; sum += J; lo = std::min(lo, J); hi = std::max(hi, J);
    }
    std::printf("%-20s | %10.4f %10.4f %10.4f %6.2f%% | %8.1f\n", name.c_str(), sum / K, lo, hi, 100 * (hi - lo) / std::fabs(sum / K), 1e3 * c / K / (p0.duration_hours / 24));
    std::fflush(stdout);
  };
  const char* names[] = {"night", "rotating", "evening", "split", "12-hour"};
  if (which == "all" || which == "long")
    for (int kind = 0; kind < 5; ++kind)
      for (int days : {7, 14, 28, 56, 90}) if (days <= max_days) row(std::string(names[kind]) + " " + std::to_string(days) + " d", long_roster(kind, days));
  if (which == "all" || which == "families") {
    for (int days : {3, 7, 14, 28}) row("nights x" + std::to_string(days), paper::night_roster(days));
    for (paper::RosterFamily f : paper::kRosterFamilies) {
      std::mt19937 rng(paper::kRosterFamilySeed);
      for (int i = 0; i < paper::kRosterFamilySamples; ++i) { const PlanProblem p = paper::roster_family_roster(f, rng); row(std::string(paper::roster_family_name(f)) + " #" + std::to_string(i) + (p.naps ? " naps" : ""), p); }
    }
    std::mt19937 rng(777u);
    for (int i = 0; i < 10; ++i) { const PlanProblem p = paper::roster_family_roster(paper::RosterFamily::kRotating, rng); if (i == 2 || i == 9) row("rotating 777 #" + std::to_string(i) + (p.naps ? " naps" : ""), p); }
  }
}
