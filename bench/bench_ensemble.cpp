// The search's spread (docs/benchmarks.md, "The search's spread"): per roster, the default planned
// K times with the intrinsic period tau moved by k * 1e-12 h (k = 0 .. K-1), a few units in the
// last place of tau, far below any physiological meaning. The search takes discrete decisions
// (which start wins, whether a trial is kept) between nearly equal candidates, so the objective it
// reaches moves by much more than that: the spread is the resolution at which two searches can be
// told apart on one roster, and the mean is what compares them.
//   vigil_ensemble_bench K WHICH MAX_DAYS [ONLY] [OVERLAP_DAYS]
// WHICH: long (bench_rosters.h's long rosters up to MAX_DAYS), families (the night rosters, the
// family rosters and the seed-777 cases of bench_rosters.h), a long kind's name, or all; ONLY: a
// substring of the roster names to keep ("" keeps all); OVERLAP_DAYS: the receding horizon's
// overlap (PlanOptimizerOptions::overlap_days) instead of the default. Prints per roster
//   name | J mean, min, max, (max - min) / |mean| | CPU ms per worker-day
// and nothing else (scripts/validation/ensemble-compare parses it). Uses only the public API
// that every revision since 78e06d2 (2026-12-24, PlanOptimizerOptions::overlap_days) has, so that
// ensemble-compare can build it against an earlier revision's core.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

#include "core/plan_optimizer.h"
#include "bench_rosters.h"

using namespace vigil;
using namespace vigil::bench;

namespace {

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  const int k = argc > 1 ? std::max(1, std::atoi(argv[1])) : 6;
  const std::string which = argc > 2 ? argv[2] : "all";
  const int max_days = argc > 3 ? std::atoi(argv[3]) : 28;
  const std::string only = argc > 4 ? argv[4] : "";
  PlanOptimizerOptions options;
  if (argc > 5) options.overlap_days = std::atof(argv[5]);
  optimize_plan(long_roster(LongKind::kNight, 3));  // warm-up (entrainment memo)
  auto row = [&](const std::string& name, const PlanProblem& problem) {
    if (!only.empty() && name.find(only) == std::string::npos) return;
    double sum = 0, lo = INFINITY, hi = -INFINITY, cpu = 0;
    for (int i = 0; i < k; ++i) {
      PlanProblem p = problem;
      p.tau_hours += 1e-12 * i;
      const double c0 = thread_cpu_seconds();
      const double J = optimize_plan(p, options).metrics.objective;
      cpu += thread_cpu_seconds() - c0;
      sum += J;
      lo = std::min(lo, J);
      hi = std::max(hi, J);
    }
    const double mean = sum / k;
    std::printf("%-20s | %10.4f %10.4f %10.4f %6.2f%% | %8.1f\n", name.c_str(), mean, lo, hi,
                100.0 * (hi - lo) / std::fabs(mean), 1e3 * cpu / k / (problem.duration_hours / 24.0));
    std::fflush(stdout);
  };
  for (LongKind kind : kLongKinds) {
    const std::string name = long_kind_name(kind);
    if (which != "all" && which != "long" && which != name) continue;
    for (int days : {7, 14, 28, 56, 90})
      if (days <= max_days) row(name + " " + std::to_string(days) + " d", long_roster(kind, days));
  }
  if (which != "all" && which != "families") return 0;
  for_each_bench_roster(row);
  for_each_seed_777_case(row);
  return 0;
}
