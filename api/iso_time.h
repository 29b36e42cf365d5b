// The request's notion of time: ISO-8601 date-times that always carry their UTC offset, and
// "HH:MM" wall-clock times. A date-time without an offset is ambiguous (whose midnight?), so the
// parser refuses it instead of guessing the server's time zone.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace vigil::api {

struct IsoTime {
  double unix_seconds = 0.0;  // seconds since 1970-01-01T00:00:00Z, fractional seconds kept
  int offset_minutes = 0;     // the written UTC offset, e.g. +60 for "+01:00"
};

// Parses "YYYY-MM-DDTHH:MM[:SS[.fraction]]" followed by "Z" or "+HH:MM"/"-HH:MM" (|offset| <=
// 18:00). Throws std::invalid_argument with a message meant for the API user.
IsoTime parse_iso_time(std::string_view text);

// A date-time as written: its local reading and, when written, its offset.
struct LocalDateTime {
  double local_seconds = 0.0;         // seconds since 1970-01-01T00:00 of the written (local) clock
  std::optional<int> offset_minutes;  // nullopt: written without an offset
};

// parse_iso_time's syntax, with the offset optional when `offset_optional` (a request naming a
// time zone resolves such times, see wall_clock.h). Throws std::invalid_argument.
LocalDateTime parse_local_date_time(std::string_view text, bool offset_optional);

// Formats `unix_seconds`, rounded to the nearest second, as local time in the given offset:
// "2026-03-02T08:00:00+01:00". Seconds are always printed and UTC is written "+00:00", never "Z",
// so every time in a response has the same shape.
std::string format_iso_time(double unix_seconds, int offset_minutes);

// The offset as format_iso_time writes it: "+01:00", "-04:30", "+00:00".
std::string format_utc_offset(int offset_minutes);

// The local reading of `unix_seconds`, rounded to the nearest second, at a UTC offset.
struct LocalReading {
  long long day = 0;      // days since 1970-01-01 (local)
  int second_of_day = 0;  // [0, 86400)
};
LocalReading local_reading(double unix_seconds, int offset_minutes);

// Parses a wall-clock time "HH:MM" from "00:00" to "24:00" into hours (8.5 for "08:30").
// Throws std::invalid_argument.
double parse_clock_time(std::string_view text);

}  // namespace vigil::api
