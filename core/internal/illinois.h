// The root finder every switch location uses: the Illinois variant of regula falsi on [0, 1].
#pragma once

#include <cmath>

namespace vigil {

// Root of g on (0, 1] given g(0) = f_lo < 0 <= g(1) = f_hi, to |interval| * scale <= tolerance.
// Returns the end of the final bracket on the g >= 0 side, so that the located state is "due".
template <class G>
double illinois_root(G&& g, double f_lo, double f_hi, double scale, double tolerance,
                     int max_iterations = 100) {
  double lo = 0.0, hi = 1.0;
  int side = 0;
  for (int it = 0; it < max_iterations && (hi - lo) * scale > tolerance; ++it) {
    double th = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
    if (!(th > lo && th < hi)) th = 0.5 * (lo + hi);
    const double f = g(th);
    if (f >= 0) {
      hi = th;
      f_hi = f;
      if (side == 1) f_lo *= 0.5;  // Illinois: halve the stagnant end's value
      side = 1;
    } else {
      lo = th;
      f_lo = f;
      if (side == -1) f_hi *= 0.5;
      side = -1;
    }
    if (f == 0) break;
  }
  return hi;
}

}  // namespace vigil
