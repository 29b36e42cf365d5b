// The optimize operation end to end: JSON plan request -> validated PlanProblems -> core optimiser
// and baselines -> the plan's trace through the simulate operation -> JSON plan response. Shared by
// the CLI and, later, the HTTP server (which needs the progress and cancel hooks).
#pragma once

#include <atomic>
#include <functional>

#include <nlohmann/json.hpp>

#include "core/plan_optimizer.h"

namespace vigil::api {

struct OptimizeHooks {
  // Called after every optimiser iteration with the worker's index in the request and the best
  // objective so far. May be empty.
  std::function<void(int worker, const PlanProgress& progress)> progress;
  // Polled between iterations. Once it is true the current worker's run stops with its best plan
  // so far, and every later worker returns its first plan at once; each says "cancelled" in
  // optimizer.termination and in its warnings. May be null.
  const std::atomic<bool>* cancel = nullptr;
};

// Runs one plan request (see plan_request.h and plan_response.h); the workers are planned one after
// the other. Throws InvalidRequest for a request breaking the contract and SolverFailure when the
// numerical solver gives up.
nlohmann::json run_optimization(const nlohmann::json& request, const OptimizeHooks* hooks = nullptr);

}  // namespace vigil::api
