// The full Phillips-Robinson model: the JFK pacemaker (x, x_c, n), the mutually inhibitory MA/VLPO
// potentials (V_m, V_v) and the homeostat H, integrated as one stiff ODE system with CVODE (BDF,
// Newton, dense direct solver, analytic Jacobian). Time is in hours; tau_m = tau_v = 1/360 h, so the
// fast subsystem is ~10^4 times faster than the pacemaker and an implicit method is required.
//
// Sleep state. beta = 1 iff V_m < V_m,th. beta gates the light reaching the pacemaker, so the right
// hand side jumps when V_m crosses the threshold; the crossing is located as a CVODE root and the
// integrator is re-initialized there, never stepping across a discontinuity. Light changes, shift
// and sleep-episode boundaries are likewise integration breakpoints.
//
// Required wakefulness. Wake is required inside every Scenario::shifts interval and, when
// Scenario::sleep has a value, everywhere outside its episodes ("sleep opportunity" semantics: the
// full PR model cannot be put to sleep, so a listed episode only *allows* spontaneous sleep; an empty
// vector therefore means forced wake throughout the horizon). While wake is required:
//   - if H >= H+ (D_v >= 2.46 mV), V_m is clamped at the wake-ghost level
//     (params::PhillipsRobinson::wake_ghost_Vm) and V_v starts from its equilibrium
//     D_v - nu_vm Q(V_m) and stays dynamic ("forced mode"); beta = 0;
//   - forced mode ends when H falls below H+ or wake stops being required; V_m, V_v then evolve
//     freely from the clamped values (the subject may fall asleep right after a shift);
//   - if the subject is asleep when wake becomes required (or V_m drops below threshold while wake
//     is required and H < H+), V_m, V_v are moved to the wake-branch equilibrium of the fast
//     subsystem for the current D_v; without one, forced mode starts directly.
// Outside required wake the model sleeps and wakes spontaneously.
//
// The start state of simulate_full_pr is the periodic solution under the habitual daily light
// (spontaneous sleep, no shifts), found by iterating whole days at the scenario's start clock time.
#pragma once

#include "core/parameters.h"
#include "core/scenario.h"
#include "core/simulation.h"

namespace vigil {

struct FullPrState {
  double x = 0.0, xc = 0.0, n = 0.0;  // JFK pacemaker
  double Vm = 0.0, Vv = 0.0;          // MA and VLPO potentials [mV]
  double H = 0.0;                     // homeostatic pressure [nM]
};

// Unconstrained right-hand side d/dt (x, xc, n, Vm, Vv, H) [per hour] with light entering as
// alpha(I) = alpha0 (I/I0)^p [min^-1] and sleep state beta (light gated while asleep). Default
// parameters of core/parameters.h; tau_hours is the intrinsic circadian period.
void full_pr_rhs(const FullPrState& s, double alpha_I, int beta, double tau_hours, double dydt[6]);

// Analytic Jacobian of full_pr_rhs, row-major: J[6*i + j] = d(dydt[i]) / d(y[j]).
void full_pr_jacobian(const FullPrState& s, double alpha_I, int beta, double tau_hours,
                      double J[36]);

// Equilibrium of the fast subsystem on the wake branch (the largest V_m root of
// V_m = A_m - nu_mv Q(V_v), V_v = D_v - nu_vm Q(V_m)) for the sleep drive D_v [mV]. Returns false when
// only the sleep equilibrium exists (D_v above the upper fold, ~2.4605 mV).
bool full_pr_wake_equilibrium(double Dv, double* Vm, double* Vv);

struct EntrainedFullPr {
  FullPrState state;  // at wall-clock time clock_hour, under the habitual light
  EntrainmentReport report;
};

// Periodic solution under `light` (local clock, spontaneous sleep), sampled at `clock_hour`.
// Converged when, over one day, (x, xc, n, H) change by < 1e-6 (max norm) and V_m, V_v by < 1e-4 mV;
// gives up after 200 days (report.converged = false). `residual` is the max-norm change of
// (x, xc, n, H) over the last day.
EntrainedFullPr entrain_full_pr(const DailyLight& light, double clock_hour, double tau_hours,
                                const SimulationOptions& options);

// Entrains to scenario.habitual_light at scenario.clock_hour_at_start, then runs the horizon.
SimulationResult simulate_full_pr(const Scenario& scenario, const SimulationOptions& options);

// Runs the horizon from `initial` (no entrainment; result.entrainment stays default). The trace has
// samples at t = i * output_step_hours, i = 0 .. floor(duration / step). If final_state is given it
// receives the state at t = duration_hours (also on failure: the last state reached).
SimulationResult run_full_pr(const Scenario& scenario, const FullPrState& initial,
                             const SimulationOptions& options, FullPrState* final_state = nullptr);

}  // namespace vigil
