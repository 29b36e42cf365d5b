#include "api/result_document.h"

#include <stdexcept>
#include <string>

#include "api/iso_time.h"

namespace vigil::api {

using nlohmann::json;

void not_a(std::string_view what, std::string_view why) {
  throw std::invalid_argument("not " + std::string(what) + ": " + std::string(why));
}

const json* present_member(const json& object, std::string_view key) {
  if (!object.is_object()) return nullptr;
  const auto it = object.find(key);
  return it == object.end() || it->is_null() ? nullptr : &*it;
}

const json* present_member(const json* object, std::string_view key) {
  return object ? present_member(*object, key) : nullptr;
}

std::optional<double> number_of(const json* v) {
  if (!v || !v->is_number()) return std::nullopt;
  return v->get<double>();
}

std::vector<std::optional<double>> numbers_of(const json* list) {
  std::vector<std::optional<double>> out;
  if (!list || !list->is_array()) return out;
  out.reserve(list->size());
  for (const json& v : *list) out.push_back(number_of(&v));
  return out;
}

double instant_of(const json* v, std::string_view what, const WallClock* clock) {
  if (!v || !v->is_string()) not_a(what, "a time is missing or not a string");
  const std::string& text = v->get_ref<const std::string&>();
  return (clock ? clock->parse(text) : parse_iso_time(text)).unix_seconds;
}

TimeSpan span_of(const json& interval, std::string_view what, const WallClock* clock) {
  return {instant_of(present_member(interval, "start"), what, clock),
          instant_of(present_member(interval, "end"), what, clock)};
}

std::vector<TimeSpan> spans_of(const json* list, std::string_view what, const WallClock* clock) {
  std::vector<TimeSpan> out;
  if (!list || !list->is_array()) return out;
  for (const json& item : *list) out.push_back(span_of(item, what, clock));
  return out;
}

AlertnessSamples alertness_samples(const json& holder, const json& trace, std::string_view what) {
  const json* start = present_member(holder, "start");
  const std::optional<double> step_minutes = number_of(present_member(holder, "step_minutes"));
  if (!start || !step_minutes) not_a(what, "the trace has no start or step_minutes");
  AlertnessSamples out;
  out.start = instant_of(start, what);
  out.step_seconds = *step_minutes * 60.0;
  if (!(out.step_seconds > 0)) not_a(what, "the trace's step_minutes is not positive");
  out.values = numbers_of(present_member(trace, "alertness"));
  return out;
}

}  // namespace vigil::api
