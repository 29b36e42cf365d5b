#include "api/optimize.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "api/plan_request.h"
#include "api/plan_response.h"
#include "api/problem.h"
#include "api/simulate.h"

namespace vigil::api {

namespace {

// The model step of `vigil simulate` (SimulationOptions' default): plans are evaluated as it runs them.
constexpr double kModelStepHours = 1.0 / 60.0;

// The plan is written to the second, so its switches must lie on whole seconds to be read back
// unchanged (the optimiser's final pass already puts them there; this makes it exact in the
// representation the simulate request's parser produces, k / 3600).
PlanSchedule on_whole_seconds(PlanSchedule schedule) {
  std::vector<PlannedEpisode> kept;
  for (PlannedEpisode e : schedule.episodes) {
    e.onset = std::round(e.onset * 3600.0) / 3600.0;
    e.wake = std::round(e.wake * 3600.0) / 3600.0;
    if (e.wake > e.onset) kept.push_back(e);
  }
  schedule.episodes = std::move(kept);
  return schedule;
}

EvaluatedSchedule evaluated(const PlanProblem& problem, PlanSchedule schedule, double output_step_hours) {
  const PlanMetrics metrics = evaluate_schedule(problem, schedule, kModelStepHours, output_step_hours);
  return {std::move(schedule), metrics};
}

WorkerPlan plan_worker(const PlanRequest& request, int index, const OptimizeHooks* hooks) {
  const PlanWorker& worker = request.workers[index];
  const PlanProblem& problem = worker.problem;
  const double output_step = request.output_step_hours();

  PlanOptimizerOptions options;
  options.method = request.method;
  options.final_step_hours = kModelStepHours;
  options.output_step_hours = output_step;
  if (hooks) {
    options.cancel = hooks->cancel;
    if (hooks->progress) options.progress = [hooks, index](const PlanProgress& p) { hooks->progress(index, p); };
  }

  WorkerPlan out;
  out.outcome = optimize_plan(problem, options);
  out.plan = evaluated(problem, on_whole_seconds(out.outcome.schedule), output_step);
  out.spontaneous = evaluated(problem, spontaneous_schedule(problem, kModelStepHours), output_step);
  out.periodic_guess = evaluated(problem, periodic_guess_schedule(problem, kModelStepHours), output_step);
  out.cns = evaluated(problem, cns_schedule(problem, kModelStepHours), output_step);

  // The trace is whatever `vigil simulate` answers for the plan, by the same code path.
  try {
    out.simulation = run_simulation(plan_simulation_request(request, worker, out.plan.schedule));
  } catch (const InvalidRequest& e) {
    throw std::logic_error("the plan of worker \"" + worker.id + "\" is not a valid simulate request: " + e.what());
  }
  return out;
}

}  // namespace

nlohmann::json run_optimization(const nlohmann::json& request_json, const OptimizeHooks* hooks) {
  const PlanRequest request = parse_plan_request(request_json);
  std::vector<WorkerPlan> plans;
  for (int i = 0; i < static_cast<int>(request.workers.size()); ++i) plans.push_back(plan_worker(request, i, hooks));
  return render_plan_response(request, plans);
}

}  // namespace vigil::api
