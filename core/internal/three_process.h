// The three-process model (Achermann; updated by Yin et al.): JFK pacemaker, process S (H),
// sleep inertia W, and sleep/wake switching when Phi = H - A_c x reaches H_m / L_m.
#pragma once

#include <array>

#include "core/internal/circadian.h"
#include "core/simulation.h"
#include "core/internal/trace_builder.h"

namespace vigil {

struct ThreeProcessModel {
  static constexpr int kStates = 5;  // x, x_c, n, H, W
  using State = std::array<double, kStates>;

  CircadianModel circadian;
  params::ThreeProcess tp;

  explicit ThreeProcessModel(double tau_hours, const params::ThreeProcess& p = {})
      : circadian({}, tau_hours), tp(p) {}

  double alpha(double lux) const { return circadian.alpha(lux); }

  // Writes dX/dt and returns the alertness A_TP(X), which the driver integrates alongside.
  double rates(const State& X, int beta, double alpha_I, State& out) const {
    const CircadianRates c = circadian.rates(X[0], X[1], X[2], alpha_I, beta);
    const double dH = beta ? -X[3] / tp.tau_d : (1.0 - X[3]) / tp.tau_r;
    const double dW = beta ? 0.0 : -X[4] / tp.tau_W;
    out = {c.dx, c.dxc, c.dn, dH, dW};
    return alertness(X, beta);
  }

  // A_TP = (1 - beta)(1 + A_c x - H - W).
  double alertness(const State& X, int beta) const {
    return beta ? 0.0 : 1.0 + tp.A_c * X[0] - X[3] - X[4];
  }

  double switch_function(const State& X, int beta) const {
    const double phi = X[3] - tp.A_c * X[0];
    return beta ? tp.L_m - phi : phi - tp.H_m;
  }

  void on_wake(State& X) const { X[4] = tp.W_at_wake; }

  ModelSample sample(const State& X, int beta) const {
    ModelSample s = pacemaker_sample(X[0], X[1], X[2], X[3], beta, alertness(X, beta));
    s.W = X[4];
    return s;
  }

  static State initial_guess() { return {-0.5, -1.0, 0.0, 0.5, 0.0}; }
};

}  // namespace vigil
