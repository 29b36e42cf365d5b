// Reading back the result documents that vigil writes (plan_response.h, simulation_response.h),
// e.g. from a store, into typed values for the renderers. Lenient where a renderer can do without a
// member (absent and null count as absent), strict where it cannot: a document that is not what it
// should be is reported as std::invalid_argument "not <what>: <why>", where `what` names the
// document ("a plan document").
#pragma once

#include <optional>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/wall_clock.h"

namespace vigil::api {

// A half-open span of time [start, end) [s since the Unix epoch].
struct TimeSpan {
  double start = 0.0;
  double end = 0.0;
};

// Sampled alertness: sample i at start + i * step_seconds; nullopt where the document has no number
// (vigil writes null for a value that is not finite).
struct AlertnessSamples {
  double start = 0.0;         // [s since the Unix epoch]
  double step_seconds = 0.0;  // > 0
  std::vector<std::optional<double>> values;
};

// Throws std::invalid_argument("not <what>: <why>").
[[noreturn]] void not_a(std::string_view what, std::string_view why);

// The member `key` of `object`; nullptr when `object` is not an object or the member is absent or
// null.
const nlohmann::json* present_member(const nlohmann::json& object, std::string_view key);
// The same of `*object`; nullptr also when `object` is (so that lookups chain).
const nlohmann::json* present_member(const nlohmann::json* object, std::string_view key);

// A number, or nullopt for anything else (nullptr included).
std::optional<double> number_of(const nlohmann::json* v);

// The numbers of a list, nullopt for its other items; empty when `list` is not an array.
std::vector<std::optional<double>> numbers_of(const nlohmann::json* list);

// An ISO-8601 date-time [s since the Unix epoch]: with its offset (parse_iso_time), or, for a
// request's time, as the request's `clock` reads it (WallClock::parse: in a zone the offset may be
// left out).
double instant_of(const nlohmann::json* v, std::string_view what, const WallClock* clock = nullptr);

// The "start" and "end" of an interval object.
TimeSpan span_of(const nlohmann::json& interval, std::string_view what, const WallClock* clock = nullptr);

// The "start" and "end" of every item of a list; empty when `list` is not an array.
std::vector<TimeSpan> spans_of(const nlohmann::json* list, std::string_view what, const WallClock* clock = nullptr);

// The alertness of a trace: `holder` has its "start" and "step_minutes", `trace` its "alertness"
// list (a plan's trace holds all three; a simulation result holds the trace and its start and step).
AlertnessSamples alertness_samples(const nlohmann::json& holder, const nlohmann::json& trace, std::string_view what);

}  // namespace vigil::api
