// The hybrid PR model of the paper (section "Proposed Model"): the JFK pacemaker and the PR
// homeostat H as continuous states, the sleep state beta as a discrete one, and V_m given by the
// sleep branch (beta = 1) or the smoothed forced-wake branch (beta = 0) of the fast subsystem.
// Spontaneous sleep starts at H = H+ (D_v = 2.46) and ends at H = H- (D_v = 1.45).
#pragma once

#include <array>

#include "core/internal/circadian.h"
#include "core/fast_subsystem.h"
#include "core/simulation.h"
#include "core/internal/trace_builder.h"

namespace vigil {

struct HybridPrModel {
  static constexpr int kStates = 4;  // x, x_c, n, H
  using State = std::array<double, kStates>;

  CircadianModel circadian;
  params::PhillipsRobinson pr;
  params::SleepDriveLevels levels;
  const FastSubsystem* fast;

  explicit HybridPrModel(double tau_hours, const FastSubsystem& fs = default_fast_subsystem())
      : circadian({}, tau_hours), pr(fs.pr()), levels(fs.levels()), fast(&fs) {}

  double alpha(double lux) const { return circadian.alpha(lux); }

  double drive(const State& X) const {
    return -pr.nu_vc * circadian_drive(X[0], X[1], pr) + pr.nu_vh * X[3] + pr.A_v;
  }
  double membrane(double Dv, int beta) const {
    return (beta ? fast->sleep(Dv) : fast->forced_wake(Dv)).Vm;
  }

  // Writes dX/dt and returns the alertness A(X), which the driver integrates alongside.
  double rates(const State& X, int beta, double alpha_I, State& out) const {
    const CircadianRates c = circadian.rates(X[0], X[1], X[2], alpha_I, beta);
    const double Dv = drive(X);
    const double Q = beta ? fast->sleep_rate_value(Dv) : fast->forced_wake_rate_value(Dv);
    out = {c.dx, c.dxc, c.dn, (-X[3] + pr.mu_H * Q) / pr.chi};
    return beta ? 0.0 : (levels.sleep_threshold - Dv) / pr.nu_vh;
  }

  // Jacobian of rates() with respect to X, row-major J[4*i + j], and d(rates)/d(alpha(I)); with
  // dA/dX, what the optimizer's adjoint (costate) sweep needs.
  void jacobian(const State& X, int beta, double alpha_I, double J[16], double d_alpha[4],
                double dA_dX[4]) const {
    double Jc[9], dc[3];
    circadian.jacobian(X[0], X[1], X[2], alpha_I, beta, Jc, dc);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) J[4 * i + j] = Jc[3 * i + j];
      J[4 * i + 3] = 0.0;
      d_alpha[i] = dc[i];
    }
    const double Dv = drive(X);
    const double dQ = (beta ? fast->sleep_rate(Dv) : fast->forced_wake_rate(Dv)).dVm_dDv;
    const double dDv[4] = {-0.5 * pr.nu_vc * pr.c_x, -0.5 * pr.nu_vc * pr.c_xc, 0.0, pr.nu_vh};
    for (int j = 0; j < 4; ++j) {
      J[12 + j] = pr.mu_H * dQ * dDv[j] / pr.chi;
      dA_dX[j] = beta ? 0.0 : -dDv[j] / pr.nu_vh;
    }
    J[15] -= 1.0 / pr.chi;
    d_alpha[3] = 0.0;
  }

  // A = (1 - beta)(H+ - H) = (1 - beta)(2.46 - D_v) / nu_vh.
  double alertness(const State& X, int beta) const {
    return beta ? 0.0 : (levels.sleep_threshold - drive(X)) / pr.nu_vh;
  }

  double switch_function(const State& X, int beta) const {
    const double Dv = drive(X);
    return beta ? levels.wake_threshold - Dv : Dv - levels.sleep_threshold;
  }

  void on_wake(State&) const {}

  ModelSample sample(const State& X, int beta) const {
    ModelSample s = pacemaker_sample(X[0], X[1], X[2], X[3], beta, alertness(X, beta));
    s.Vm = membrane(drive(X), beta);
    return s;
  }

  // A start state for entrainment: roughly the reference solution at 06:00, awake.
  static State initial_guess() { return {-0.5, -1.0, 0.0, 13.0}; }
};

}  // namespace vigil
