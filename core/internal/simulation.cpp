#include "core/simulation.h"

#include <algorithm>
#include <cmath>

#include "core/internal/entrainment.h"
#include "core/internal/full_pr.h"
#include "core/internal/hybrid_pr.h"
#include "core/internal/switched_rk4.h"
#include "core/internal/three_process.h"

namespace vigil {

namespace {

template <class Model>
SimulationResult simulate_switched(ModelKind kind, const Model& model, const Scenario& scenario,
                                   const SimulationOptions& options) {
  SimulationResult r;
  r.model = kind;
  const Entrained<Model> e = entrain_memoized(model, scenario.tau_hours, scenario.habitual_light,
                                              scenario.clock_hour_at_start, options);
  r.entrainment = e.report;
  TraceBuilder builder(kind);
  SwitchedRk4<Model> driver(model, scenario, options);
  driver.run(e.start, &r, &builder);
  r.trace = builder.finish();
  return r;
}

}  // namespace

SimulationResult simulate(ModelKind model, const Scenario& scenario,
                          const SimulationOptions& options) {
  switch (model) {
    case ModelKind::kHybridPr:
      return simulate_switched(model, HybridPrModel(scenario.tau_hours), scenario, options);
    case ModelKind::kThreeProcess:
      return simulate_switched(model, ThreeProcessModel(scenario.tau_hours), scenario, options);
    case ModelKind::kFullPr:
      break;
  }
  return simulate_full_pr(scenario, options);
}

bool SimulationResult::asleep_at(double t) const {
  for (const SleepEpisode& e : sleep_episodes)
    if (t >= e.start && t < e.end) return true;
  return false;
}

double SimulationResult::alertness_at(double t) const {
  if (asleep_at(t)) return 0.0;
  // Interpolate between the nearest awake samples around t (a switch inside a step leaves an
  // asleep neighbor whose alertness 0 must not be blended in).
  auto interp = [&](const auto& ts, auto awake, auto value) -> double {
    const size_t n = ts.size();
    if (n == 0) return std::numeric_limits<double>::quiet_NaN();
    size_t i = std::upper_bound(ts.begin(), ts.end(), t) - ts.begin();
    if (i == 0) return value(0);
    if (i >= n) return value(n - 1);
    const size_t a = i - 1, b = i;
    if (!awake(a)) return value(b);
    if (!awake(b)) return value(a);
    const double w = (t - ts[a]) / (ts[b] - ts[a]);
    return (1 - w) * value(a) + w * value(b);
  };
  if (!dense.empty()) {
    std::vector<double> ts(dense.size());
    for (size_t i = 0; i < dense.size(); ++i) ts[i] = dense[i].t;
    return interp(ts, [&](size_t i) { return !dense[i].asleep; },
                  [&](size_t i) { return dense[i].alertness; });
  }
  return interp(trace.t, [&](size_t i) { return !trace.asleep[i]; },
                [&](size_t i) { return trace.alertness[i]; });
}

}  // namespace vigil
