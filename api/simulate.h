// The simulate operation end to end: JSON text -> validated request -> core simulation ->
// optional calibration -> JSON response. Shared by the CLI and the HTTP service; a plan's trace
// enters at the typed step, simulate_request (plan_simulation.h).
#pragma once

#include <string_view>

#include <nlohmann/json.hpp>

#include "api/simulation_request.h"
#include "core/simulation.h"

namespace vigil::api {

// Parses request text. Throws MalformedJson with the parser's message and byte position, also for
// numbers beyond the range of a double (1e999).
nlohmann::json parse_json_text(std::string_view text);

// Runs one simulation request (see simulation_request.h and simulation_response.h).
// Throws InvalidRequest for a request breaking the contract (including observations the model
// cannot use) and SolverFailure when the numerical solver gives up.
nlohmann::json run_simulation(const nlohmann::json& request);

// The core simulation of a validated request, sampled at its step (and with the dense trajectory
// when it has observations to calibrate with). Throws SolverFailure when the numerical solver gives
// up.
SimulationResult simulate_request(const SimulationRequest& request);

}  // namespace vigil::api
