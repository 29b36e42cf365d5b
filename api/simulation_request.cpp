#include "api/simulation_request.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "api/iso_time.h"
#include "api/model_name.h"
#include "api/problem.h"

namespace vigil::api {

namespace {

using nlohmann::json;

// An interval of the request, in Unix seconds, remembered with its pointer for error messages.
struct TimedItem {
  std::string pointer;  // e.g. "/shifts/2"
  double start = 0.0;
  double end = 0.0;
  double lux = 0.0;     // light overrides only
};

struct Horizon {
  double start = 0.0;
  double end = 0.0;
};

std::string join(std::initializer_list<std::string_view> names) {
  std::string out;
  for (std::string_view n : names) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

// Numbers in messages: "61", "0.5", "100000" (no trailing ".0").
std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// Typed reads of one request. Every failed check is recorded in `problems` and yields nullopt
// (or nullptr), so that validation carries on and reports all errors at once.
class Reader {
 public:
  explicit Reader(Problems& problems) : problems_(problems) {}

  void reject_unknown_members(const json& object, const std::string& pointer,
                              std::initializer_list<std::string_view> allowed) {
    for (const auto& [key, value] : object.items()) {
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
        problems_.add(pointer_append(pointer, key), "unknown member; expected one of " + join(allowed));
    }
  }

  // The member `key` of `object`, or nullptr when absent (an error when `required`).
  const json* member(const json& object, const std::string& pointer, std::string_view key, bool required) {
    const auto it = object.find(key);
    if (it != object.end()) return &*it;
    if (required) problems_.add(pointer_append(pointer, key), "required member is missing");
    return nullptr;
  }

  // Records "must be <what>, not <actual type>" unless `ok`.
  bool expect(bool ok, const json& v, const std::string& pointer, std::string_view what) {
    if (!ok) problems_.add(pointer, "must be " + std::string(what) + ", not " + v.type_name());
    return ok;
  }

  std::optional<double> number(const json& v, const std::string& pointer) {
    if (!expect(v.is_number(), v, pointer, "a number")) return std::nullopt;
    const double d = v.get<double>();
    if (!std::isfinite(d)) {
      problems_.add(pointer, "must be a finite number");
      return std::nullopt;
    }
    return d;
  }

  std::optional<double> number_in(const json& v, const std::string& pointer, double lo, double hi,
                                  std::string_view unit) {
    const auto d = number(v, pointer);
    if (d && (*d < lo || *d > hi)) {
      problems_.add(pointer, "must be between " + format_number(lo) + " and " + format_number(hi) +
                                 std::string(unit) + ", got " + format_number(*d));
      return std::nullopt;
    }
    return d;
  }

  std::optional<double> lux(const json& v, const std::string& pointer) {
    return number_in(v, pointer, 0.0, kMaxLux, " lux");
  }

  std::optional<IsoTime> time(const json& v, const std::string& pointer) {
    if (!expect(v.is_string(), v, pointer, "a string (an ISO-8601 date-time with offset)"))
      return std::nullopt;
    try {
      return parse_iso_time(v.get_ref<const std::string&>());
    } catch (const std::invalid_argument& e) {
      problems_.add(pointer, e.what());
      return std::nullopt;
    }
  }

  std::optional<double> clock(const json& v, const std::string& pointer) {
    if (!expect(v.is_string(), v, pointer, "a string (a clock time HH:MM)")) return std::nullopt;
    try {
      return parse_clock_time(v.get_ref<const std::string&>());
    } catch (const std::invalid_argument& e) {
      problems_.add(pointer, e.what());
      return std::nullopt;
    }
  }

  // The date-time member `key` of `object`; nullopt when absent or invalid.
  std::optional<IsoTime> time_member(const json& object, const std::string& pointer, std::string_view key,
                                     bool required) {
    const json* v = member(object, pointer, key, required);
    if (!v) return std::nullopt;
    return time(*v, pointer_append(pointer, key));
  }

  std::optional<double> number_member(const json& object, const std::string& pointer, std::string_view key,
                                      bool required) {
    const json* v = member(object, pointer, key, required);
    if (!v) return std::nullopt;
    return number(*v, pointer_append(pointer, key));
  }

  // {"start", "end"} of an interval item: both valid, end after start, inside the horizon.
  std::optional<TimedItem> interval(const json& item, const std::string& pointer,
                                    const std::optional<Horizon>& horizon) {
    const auto start_ptr = pointer_append(pointer, "start"), end_ptr = pointer_append(pointer, "end");
    const auto start = time_member(item, pointer, "start", true);
    const auto end = time_member(item, pointer, "end", true);
    if (!start || !end) return std::nullopt;
    if (end->unix_seconds <= start->unix_seconds) {
      problems_.add(end_ptr, "must be after the interval's start");
      return std::nullopt;
    }
    bool inside = true;
    if (horizon && start->unix_seconds < horizon->start) {
      problems_.add(start_ptr, "is before the horizon's start; intervals must lie inside [start, end]");
      inside = false;
    }
    if (horizon && end->unix_seconds > horizon->end) {
      problems_.add(end_ptr, "is after the horizon's end; intervals must lie inside [start, end]");
      inside = false;
    }
    if (!inside) return std::nullopt;
    return TimedItem{pointer, start->unix_seconds, end->unix_seconds};
  }

  // An array member whose items must all be objects; calls `each(item, pointer)` on every object.
  template <typename F>
  bool each_object(const json& root, std::string_view key, F each) {
    const json* list = member(root, "", key, false);
    if (!list) return false;
    const std::string pointer = pointer_append("", key);
    if (!expect(list->is_array(), *list, pointer, "an array")) return true;
    for (std::size_t i = 0; i < list->size(); ++i) {
      const std::string item_ptr = pointer_append(pointer, i);
      if (expect((*list)[i].is_object(), (*list)[i], item_ptr, "an object")) each((*list)[i], item_ptr);
    }
    return true;
  }

  // Reports every item overlapping an earlier-starting one; the pointer names the later item.
  void reject_overlaps(std::vector<TimedItem>& items) {
    std::stable_sort(items.begin(), items.end(),
                     [](const TimedItem& a, const TimedItem& b) { return a.start < b.start; });
    const TimedItem* latest_ending = nullptr;
    for (const TimedItem& item : items) {
      if (latest_ending && item.start < latest_ending->end)
        problems_.add(item.pointer, "overlaps " + latest_ending->pointer);
      if (!latest_ending || item.end > latest_ending->end) latest_ending = &item;
    }
  }

 private:
  Problems& problems_;
};

std::optional<Horizon> read_horizon(Reader& r, Problems& problems, const json& root,
                                    SimulationRequest& out) {
  const auto start = r.time_member(root, "", "start", true);
  const auto end = r.time_member(root, "", "end", true);
  if (!start || !end) return std::nullopt;
  const double seconds = end->unix_seconds - start->unix_seconds;
  if (seconds <= 0) {
    problems.add("/end", "must be after start");
    return std::nullopt;
  }
  if (seconds > kMaxHorizonDays * 86400.0) {
    problems.add("/end", "the horizon is " + format_number(std::round(seconds / 864.0) / 100.0) +
                             " days long; at most " + format_number(kMaxHorizonDays) + " days are allowed");
    return std::nullopt;
  }
  out.start_unix = start->unix_seconds;
  out.offset_minutes = start->offset_minutes;
  out.scenario.duration_hours = seconds / 3600.0;
  const double local_hours = (start->unix_seconds + start->offset_minutes * 60.0) / 3600.0;
  out.scenario.clock_hour_at_start = local_hours - 24.0 * std::floor(local_hours / 24.0);
  return Horizon{start->unix_seconds, end->unix_seconds};
}

void read_step(Reader& r, Problems& problems, const json& root, bool horizon_ok, SimulationRequest& out) {
  const json* v = r.member(root, "", "step_minutes", false);
  if (!v) return;
  const auto step = r.number(*v, "/step_minutes");
  if (!step) return;
  if (*step <= 0 || *step > kMaxStepMinutes) {
    problems.add("/step_minutes", "must be greater than 0 and at most " + format_number(kMaxStepMinutes));
    return;
  }
  out.output_step_hours = *step / 60.0;
  if (!horizon_ok) return;
  // Samples at t = 0, step, 2 step, ... up to the horizon's end.
  const double samples = std::floor(out.scenario.duration_hours / out.output_step_hours + 1e-9) + 1;
  if (samples > kMaxSamples)
    problems.add("/step_minutes", "gives " + format_number(samples) + " samples; at most " +
                                      format_number(kMaxSamples) +
                                      " are allowed (use a larger step or a shorter horizon)");
}

void read_habitual_light(Reader& r, Problems& problems, const json& root, DailyLight& light) {
  const json* v = r.member(root, "", "habitual_light", false);
  if (!v || !r.expect(v->is_object(), *v, "/habitual_light", "an object")) return;
  r.reject_unknown_members(*v, "/habitual_light", {"on", "off", "lux"});
  if (const json* on = r.member(*v, "/habitual_light", "on", false))
    if (const auto h = r.clock(*on, "/habitual_light/on")) light.on_hour = *h;
  if (const json* off = r.member(*v, "/habitual_light", "off", false))
    if (const auto h = r.clock(*off, "/habitual_light/off")) light.off_hour = *h;
  if (const json* lux = r.member(*v, "/habitual_light", "lux", false))
    if (const auto l = r.lux(*lux, "/habitual_light/lux")) light.lux = *l;
  // DailyLight treats on == off (mod 24) as never on; "00:00" to "24:00" would silently mean dark.
  if (std::fmod(light.on_hour, 24.0) == std::fmod(light.off_hour, 24.0))
    problems.add("/habitual_light/off", "must differ from on (as a time of day); for darkness set lux to 0");
}

std::vector<Interval> to_hours(const std::vector<TimedItem>& items, double start_unix) {
  std::vector<Interval> out;
  for (const TimedItem& item : items)
    out.push_back({(item.start - start_unix) / 3600.0, (item.end - start_unix) / 3600.0});
  return out;
}

void reject_sleep_in_shifts(Problems& problems, const std::vector<TimedItem>& sleep,
                            const std::vector<TimedItem>& shifts) {
  for (const TimedItem& s : sleep) {
    for (const TimedItem& w : shifts) {
      if (s.start < w.end && w.start < s.end) {
        problems.add(s.pointer, "overlaps the shift " + w.pointer + "; sleep is impossible during required wakefulness");
        break;
      }
    }
  }
}

void read_observations(Reader& r, Problems& problems, const json& root,
                       const std::optional<Horizon>& horizon, SimulationRequest& out) {
  r.each_object(root, "observations", [&](const json& item, const std::string& pointer) {
    r.reject_unknown_members(item, pointer, {"time", "value", "sd"});
    const auto time = r.time_member(item, pointer, "time", true);
    const auto value = r.number_member(item, pointer, "value", true);
    bool sd_ok = true;
    double sd = 1.0;
    if (item.contains("sd")) {
      const auto v = r.number_member(item, pointer, "sd", false);
      sd_ok = v && *v > 0;
      if (v && !sd_ok) problems.add(pointer_append(pointer, "sd"), "must be greater than 0");
      if (sd_ok) sd = *v;
    }
    if (!time || !horizon) return;
    if (time->unix_seconds < horizon->start || time->unix_seconds > horizon->end) {
      problems.add(pointer_append(pointer, "time"), "is outside the horizon [start, end]");
      return;
    }
    if (value && sd_ok) out.observations.push_back({(time->unix_seconds - horizon->start) / 3600.0, *value, sd});
  });
}

}  // namespace

SimulationRequest parse_simulation_request(const json& root) {
  if (!root.is_object())
    throw InvalidRequest({{"", std::string("the request must be a JSON object, not ") + root.type_name()}});
  Problems problems;
  Reader r(problems);
  SimulationRequest out;
  r.reject_unknown_members(root, "", {"model", "start", "end", "habitual_light", "light", "shifts", "sleep",
                                      "tau_hours", "observations", "step_minutes"});

  if (const json* m = r.member(root, "", "model", false);
      m && r.expect(m->is_string(), *m, "/model", "a string")) {
    const std::string& name = m->get_ref<const std::string&>();
    if (const auto kind = model_from_name(name)) out.model = *kind;
    else problems.add("/model", "unknown model \"" + name + "\"; expected one of " + std::string(kModelNames));
  }

  const std::optional<Horizon> horizon = read_horizon(r, problems, root, out);
  read_step(r, problems, root, horizon.has_value(), out);
  if (const json* tau = r.member(root, "", "tau_hours", false))
    if (const auto t = r.number_in(*tau, "/tau_hours", kMinTauHours, kMaxTauHours, " h")) out.scenario.tau_hours = *t;
  read_habitual_light(r, problems, root, out.scenario.habitual_light);

  std::vector<TimedItem> light, shifts, sleep;
  r.each_object(root, "light", [&](const json& item, const std::string& pointer) {
    r.reject_unknown_members(item, pointer, {"start", "end", "lux"});
    auto iv = r.interval(item, pointer, horizon);
    const json* lux = r.member(item, pointer, "lux", true);
    if (!lux) return;
    const auto l = r.lux(*lux, pointer_append(pointer, "lux"));
    if (iv && l) {
      iv->lux = *l;
      light.push_back(*iv);
    }
  });
  r.each_object(root, "shifts", [&](const json& item, const std::string& pointer) {
    r.reject_unknown_members(item, pointer, {"start", "end"});
    if (auto iv = r.interval(item, pointer, horizon)) shifts.push_back(*iv);
  });
  const bool explicit_sleep = r.each_object(root, "sleep", [&](const json& item, const std::string& pointer) {
    if (auto iv = r.interval(item, pointer, horizon)) sleep.push_back(*iv);
  });
  r.reject_overlaps(light);
  r.reject_overlaps(shifts);
  r.reject_overlaps(sleep);
  reject_sleep_in_shifts(problems, sleep, shifts);
  read_observations(r, problems, root, horizon, out);

  problems.throw_if_any();
  for (const TimedItem& item : light)
    out.scenario.light.push_back({(item.start - out.start_unix) / 3600.0, (item.end - out.start_unix) / 3600.0, item.lux});
  out.scenario.shifts = to_hours(shifts, out.start_unix);
  if (explicit_sleep) out.scenario.sleep = to_hours(sleep, out.start_unix);
  return out;
}

}  // namespace vigil::api
