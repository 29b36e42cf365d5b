#include <catch2/catch.hpp>
#include <cmath>

#include "core/simulation.h"
#include "core/internal/three_process.h"

using namespace vigil;

TEST_CASE("three-process model entrains and switches at its thresholds", "[three_process]") {
  Scenario s;
  s.duration_hours = 48;
  s.clock_hour_at_start = 6.0;
  SimulationOptions o;
  o.output_step_hours = 1.0 / 60.0;
  const auto r = simulate(ModelKind::kThreeProcess, s, o);
  REQUIRE(r.status == SimulationStatus::kOk);
  CHECK(r.entrainment.converged);
  REQUIRE(r.sleep_episodes.size() >= 2);
  // One consolidated night of a plausible length.
  const double len = r.sleep_episodes[1].end - r.sleep_episodes[1].start;
  CHECK(len > 6.0);
  CHECK(len < 10.0);
  CHECK(r.sleep_episodes[2].start - r.sleep_episodes[1].start == Approx(24.0).margin(1e-3));
  const params::ThreeProcess tp;
  // Right after waking, sleep inertia is at its reset level and decays with tau_W.
  const double t_wake = r.sleep_episodes[1].end;
  const size_t i = static_cast<size_t>(std::ceil(t_wake * 60)) + 60;  // about an hour later
  const double dt = r.trace.t[i] - t_wake;
  CHECK(r.trace.W[i] == Approx(tp.W_at_wake * std::exp(-dt / tp.tau_W)).epsilon(1e-3));
  CHECK(r.trace.Vm.empty());
  CHECK(r.trace.H_plus.empty());
  // Phi = H - A_c x reached H_m at sleep onset.
  const size_t j = static_cast<size_t>(std::floor(r.sleep_episodes[1].start * 60));
  CHECK(r.trace.H[j] - tp.A_c * r.trace.x[j] == Approx(tp.H_m).margin(2e-3));
}
