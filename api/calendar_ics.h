// One worker's plan as an iCalendar file (RFC 5545), for importing into calendar apps.
//
// VCALENDAR (VERSION 2.0, PRODID, CALSCALE GREGORIAN, METHOD PUBLISH, X-WR-CALNAME) holding one
// VEVENT per
//   - sleep episode:       SUMMARY "Sleep" (kind main) or "Nap" (kind nap), TRANSP OPAQUE;
//   - bright-light block:  SUMMARY "Bright light (N lux)": a maximal stretch of the plan's light
//                          at or above kBrightLightFraction of the plan's max_lux (without it,
//                          of the brightest segment's lux) while awake (outside the sleep
//                          episodes); N is the stretch's time-weighted mean lux,
//                          rounded; TRANSP TRANSPARENT;
//   - light-avoidance block: SUMMARY "Avoid light: dim light / blue-blocking glasses": a maximal
//                          stretch of 0 lux while awake and not in a shift; TRANSP TRANSPARENT.
// Light blocks shorter than kMinLightEventMinutes are left out (slivers between a shift's end and
// sleep). Events are sorted by start (sleep before light at equal starts).
//
// Every event has UID "<16 hex digits>-<kind>-<n>@vigil" (kind sleep, light or dark; n counts
// from 1 within the kind), where the hex digits are a 64-bit FNV-1a hash of the plan window and the
// worker id: re-exporting the same plan gives the same UIDs, and importing a re-optimized plan of
// the same window replaces the events. DTSTAMP, DTSTART and DTEND are UTC ("20260302T070000Z").
// Lines end in CRLF, are folded at 75 octets (never inside a UTF-8 sequence), and TEXT values
// escape backslash, ';', ',' and newlines.
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "api/plan_result.h"

namespace vigil::api {

inline constexpr double kBrightLightFraction = 0.5;
inline constexpr double kMinLightEventMinutes = 5.0;

// The calendar of one worker's plan; the light-avoidance blocks leave out the worker's shifts when
// they are known. `dtstamp_unix` is the DTSTAMP (the time the calendar is produced); default: now.
// A service may pass the plan's finish time to keep the file byte-identical across downloads.
std::string render_plan_ics(const PlanResult& plan, std::optional<double> dtstamp_unix = std::nullopt);

// The same for worker `worker_id` of a plan document as `vigil optimize` prints it
// (plan_response.h), decoded by decode_plan_result: std::out_of_range for an unknown worker,
// std::invalid_argument when the document is not a plan.
std::string render_plan_ics(const nlohmann::json& plan, const std::string& worker_id,
                            std::optional<double> dtstamp_unix = std::nullopt);

// RFC 5545 TEXT escaping: '\' -> "\\", ';' -> "\;", ',' -> "\,", newline -> "\n" (CR dropped).
std::string ics_escape_text(const std::string& text);

// Folds one content line (without its CRLF) into physical lines of at most 75 octets joined by
// CRLF + space, never splitting a UTF-8 sequence; the result ends in CRLF.
std::string ics_fold_line(const std::string& line);

}  // namespace vigil::api
