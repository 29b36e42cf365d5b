#include "core/plan.h"

#include "core/internal/time_grid.h"

#include <algorithm>
#include <cmath>

namespace vigil {

std::vector<LightCell> build_light_cells(double duration, double step, double max_lux,
                                         const std::vector<LightLimit>& limits,
                                         const DailyLight& habitual, double clock_hour_at_start,
                                         const std::vector<ClockChange>& clock_changes) {
  Scenario s;
  s.duration_hours = duration;
  s.clock_hour_at_start = clock_hour_at_start;
  s.clock_changes = clock_changes;
  s.habitual_light = habitual;
  std::vector<double> bounds = light_change_times(s);
  const int n = static_cast<int>(std::ceil(duration / step - 1e-9));
  for (int i = 0; i <= n; ++i) bounds.push_back(std::min(i * step, duration));
  for (const LightLimit& l : limits) {
    bounds.push_back(std::clamp(l.start, 0.0, duration));
    bounds.push_back(std::clamp(l.end, 0.0, duration));
  }
  std::sort(bounds.begin(), bounds.end());
  std::vector<LightCell> cells;
  for (size_t i = 0; i + 1 < bounds.size(); ++i) {
    const double a = bounds[i], b = bounds[i + 1];
    if (b - a <= 1e-9) continue;
    LightCell c{a, b, 0.0, max_lux};
    const double mid = 0.5 * (a + b);
    for (const LightLimit& l : limits) {
      if (mid < l.start || mid >= l.end) continue;
      c.min_lux = std::max(c.min_lux, l.min_lux);
      c.max_lux = std::min(c.max_lux, l.max_lux);
    }
    // Contradictory limits (validated away by the api layer): the upper one wins.
    c.min_lux = std::min(c.min_lux, c.max_lux);
    if (!cells.empty()) c.start = cells.back().end;  // exactly contiguous
    cells.push_back(c);
  }
  if (!cells.empty()) cells.back().end = duration;
  return cells;
}

}  // namespace vigil
