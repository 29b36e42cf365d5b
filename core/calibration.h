// Calibrating the model's alertness to a user's own measurements (VAS, KSS, PVT, ...): the paper's
// linear fit value ~ theta1 * A + theta2 by weighted least squares (section "Validation").
#pragma once

#include <string>
#include <vector>

namespace vigil {

struct Observation {
  double t = 0.0;      // hours since the start of the horizon
  double value = 0.0;  // the measurement, in the user's units
  double sd = 1.0;     // its standard deviation (weight 1/sd^2), > 0
};

struct Calibration {
  bool ok = false;
  std::string message;  // why the fit is undetermined, when !ok
  double theta1 = 0.0;
  double theta2 = 0.0;
  // The paper's NMSE: (M - (theta1 A + theta2 1))^T Sigma^-1 (M - ...), Sigma = diag(sd^2).
  // As the paper defines it, a weighted sum of squares (not divided by n).
  double nmse = 0.0;
  int n = 0;
};

// `alertness[i]` is the model's alertness at observations[i].t.
Calibration calibrate(const std::vector<double>& alertness,
                      const std::vector<Observation>& observations);

}  // namespace vigil
