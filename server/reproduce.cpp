// `vigil reproduce`: every model figure of the seed paper that vigil can recompute, printed beside
// the paper's value with the difference, so a reader can see at a glance what is reproduced.
#include "server/reproduce.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "api/model_name.h"
#include "core/fast_subsystem.h"
#include "core/model_cost.h"
#include "core/simulation.h"

namespace vigil {

namespace {

std::string clock_text(double hours) {
  double h = std::fmod(hours, 24.0);
  if (h < 0) h += 24.0;
  const int m = static_cast<int>(std::lround(h * 60)) % (24 * 60);
  char buf[16];
  std::snprintf(buf, sizeof buf, "%02d:%02d", m / 60, m % 60);
  return buf;
}

struct Row {
  std::string what, paper, vigil, verdict;
};

void print(std::ostream& out, const std::vector<Row>& rows) {
  char buf[512];
  std::snprintf(buf, sizeof buf, "%-58s %-16s %-16s %s\n", "figure", "paper", "vigil", "verdict");
  out << buf << std::string(110, '-') << "\n";
  for (const Row& r : rows) {
    std::snprintf(buf, sizeof buf, "%-58s %-16s %-16s %s\n", r.what.c_str(), r.paper.c_str(),
                  r.vigil.c_str(), r.verdict.c_str());
    out << buf;
  }
}

std::string num(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string minutes_off(double ours_h, double paper_h, double tolerance_min) {
  double d = std::fmod(ours_h - paper_h + 36.0, 24.0) - 12.0;
  const double m = d * 60.0;
  char buf[96];
  std::snprintf(buf, sizeof buf, "%s (%+.0f min)",
                std::fabs(m) <= tolerance_min ? "reproduced" : "NOT reproduced", m);
  return buf;
}

// The entrained day: wake and sleep clock times of the episode that ends on day 2.
struct EntrainedTimes {
  double wake = NAN, sleep = NAN;
  SimulationResult result;
};

EntrainedTimes entrained_times(ModelKind model, double hours, double step_h = 1.0 / 60) {
  Scenario s;
  s.duration_hours = hours;
  s.clock_hour_at_start = 6.0;
  SimulationOptions o;
  o.output_step_hours = step_h;
  EntrainedTimes e;
  e.result = simulate(model, s, o);
  for (const SleepEpisode& ep : e.result.sleep_episodes) {
    if (ep.start > 1.0 && ep.end < hours - 1e-9) {
      e.sleep = 6.0 + ep.start;
      e.wake = 6.0 + ep.end;
      break;
    }
  }
  return e;
}

}  // namespace

int run_reproduce(std::ostream& out) {
  std::vector<Row> rows;
  const FastSubsystem& fs = default_fast_subsystem();
  const FoldPoints folds = fs.folds();
  auto within = [](double a, double b, double tol) {
    return std::fabs(a - b) <= tol ? "reproduced" : "NOT reproduced";
  };
  rows.push_back({"lower fold point D_v (end of the sleep branch) [mV]", "1.45",
                  num(folds.Dv_low, 4), within(folds.Dv_low, 1.45, 0.01)});
  rows.push_back({"upper fold point D_v (end of the wake branch) [mV]", "2.46",
                  num(folds.Dv_high, 4), within(folds.Dv_high, 2.46, 0.01)});
  rows.push_back({"V_m,th (Q_m = 1/s) [mV]", "-3.785", num(fs.sleep_threshold_Vm(), 4),
                  within(fs.sleep_threshold_Vm(), -3.785, 5e-4)});
  const BranchAccuracy acc = fs.accuracy();
  rows.push_back({"smoothed forced-wake branch: table vs quadrature [mV]", "-",
                  num(acc.forced_wake_max_error * 1e6, 3) + "e-6", "accuracy of vigil's branch"});
  rows.push_back({"sleep branch at D_v = 2.0: exact (paper's fit V1 -9.96) [mV]", "-9.96 (fit)",
                  num(fs.sleep_branch_exact(2.0), 3),
                  "paper's fit is 0.8 mV low (SCIENCE-NOTES)"});

  const EntrainedTimes hy = entrained_times(ModelKind::kHybridPr, 48);
  rows.push_back({"hybrid PR entrained wake time", "06:27", clock_text(hy.wake),
                  minutes_off(hy.wake, 6.45, 5)});
  rows.push_back({"hybrid PR entrained sleep time", "22:17", clock_text(hy.sleep),
                  minutes_off(hy.sleep, 22 + 17 / 60.0, 5)});
  const EntrainedTimes full = entrained_times(ModelKind::kFullPr, 48);
  if (full.result.status == SimulationStatus::kOk) {
    rows.push_back({"full PR entrained wake time", "06:33", clock_text(full.wake),
                    minutes_off(full.wake, 6.55, 5) + "; SCIENCE-NOTES ~06:52"});
    rows.push_back({"full PR entrained sleep time", "22:25", clock_text(full.sleep),
                    minutes_off(full.sleep, 22 + 25 / 60.0, 5) + "; SCIENCE-NOTES ~22:47"});
    rows.push_back({"hybrid wakes earlier than full PR by [min]", "6",
                    num((full.wake - hy.wake) * 60, 0), ""});
    rows.push_back({"hybrid sleeps earlier than full PR by [min]", "8",
                    num((full.sleep - hy.sleep) * 60, 0), ""});
    double sum = 0;
    const auto& a = hy.result.trace.phase;
    const auto& b = full.result.trace.phase;
    const size_t n = std::min(a.size(), b.size());
    for (size_t i = 0; i < n; ++i) sum += std::fabs(a[i] - b[i]);
    const double mean = n ? sum / n : NAN;
    rows.push_back({"mean phase difference hybrid vs full over 48 h [rad]", "0.0126",
                    num(mean, 4),
                    std::string(std::fabs(mean - 0.0126) < 0.005 ? "reproduced" : "NOT reproduced") +
                        " (" + num(mean * 24 * 60 / (2 * M_PI), 2) + " min; paper 2.89)"});
  } else {
    rows.push_back({"full PR entrained times", "06:33 / 22:25", "solver failed",
                    full.result.message});
  }
  const EntrainedTimes tp = entrained_times(ModelKind::kThreeProcess, 48);
  rows.push_back({"three-process entrained wake time", "(none printed)", clock_text(tp.wake), "-"});
  rows.push_back({"three-process entrained sleep time", "(none printed)", clock_text(tp.sleep),
                  "-"});

  Scenario s84;
  s84.duration_hours = 84;
  s84.clock_hour_at_start = 12.0;
  const SimulationResult r84 = simulate(ModelKind::kHybridPr, s84);
  const double c84 = r84.summary.cumulative_alertness;
  rows.push_back({"cumulative alertness, 84 h from 12:00, entrained (hybrid)", "89.28",
                  num(c84, 2),
                  std::string(std::fabs(c84 / 89.28 - 1) < 0.01 ? "reproduced" : "NOT reproduced") +
                      " (" + num((c84 / 89.28 - 1) * 100, 2) + "%; SCIENCE-NOTES 89.4)"});
  out << "vigil reproduce: the seed paper's model figures beside vigil's\n\n";
  print(out, rows);

  out << "\nTable \"Comparison of Three-Process Model, PR Model and Hybrid PR model\", with measured "
         "cost of a 4-day horizon (entrainment excluded):\n";
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-16s %-7s %-11s %-9s %10s %12s %10s %10s\n", "model", "states",
                "dynamics", "stiff", "steps", "rhs evals", "jacobians", "ms");
  out << buf;
  struct M {
    ModelKind k;
    const char* states;
    const char* dyn;
    const char* stiff;
  };
  for (const M& m : {M{ModelKind::kThreeProcess, "6", "hybrid", "no"},
                     M{ModelKind::kFullPr, "6", "continuous", "yes"},
                     M{ModelKind::kHybridPr, "5", "hybrid", "no"}}) {
    Scenario s;
    s.duration_hours = 96;
    s.clock_hour_at_start = 6.0;
    const HorizonCost c = measure_horizon_cost(m.k, s, SimulationOptions{}, 5);
    std::snprintf(buf, sizeof buf, "%-16s %-7s %-11s %-9s %10d %12ld %10ld %10.2f\n",
                  std::string(api::model_to_name(m.k)).c_str(), m.states, m.dyn, m.stiff, c.steps, c.rhs_evaluations,
                  c.jacobian_evaluations, c.median_ms);
    out << buf;
  }
  out << "\n(hybrid and three-process: fixed-step RK4, 1-minute step, switches located inside the "
         "step; full PR: CVODE BDF, rtol 1e-6, analytic Jacobian. For repeatable timings run "
         "vigil_bench.)\n";
  return 0;
}

}  // namespace vigil
