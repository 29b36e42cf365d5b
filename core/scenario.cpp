#include "core/scenario.h"

#include <algorithm>
#include <cmath>

namespace vigil {

namespace {
double wrap24(double h) {
  double r = std::fmod(h, 24.0);
  return r < 0 ? r + 24.0 : r;
}
}  // namespace

bool DailyLight::is_on(double clock_hour) const {
  const double c = wrap24(clock_hour);
  const double on = wrap24(on_hour), off = wrap24(off_hour);
  if (on == off) return false;
  return on < off ? (c >= on && c < off) : (c >= on || c < off);
}

double Scenario::clock_hour(double t) const { return wrap24(clock_hour_at_start + t); }

double Scenario::lux_at(double t) const {
  // Overrides are sorted and disjoint: find the last one starting at or before t.
  auto it = std::upper_bound(light.begin(), light.end(), t,
                             [](double v, const LightSegment& s) { return v < s.start; });
  if (it != light.begin()) {
    const LightSegment& s = *std::prev(it);
    if (t >= s.start && t < s.end) return s.lux;
  }
  return habitual_light.lux_at_clock(clock_hour(t));
}

bool Scenario::in_shift(double t) const {
  auto it = std::upper_bound(shifts.begin(), shifts.end(), t,
                             [](double v, const Interval& s) { return v < s.start; });
  return it != shifts.begin() && std::prev(it)->contains(t);
}

}  // namespace vigil
