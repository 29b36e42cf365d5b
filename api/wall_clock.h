// The wall clock a request is written in: a fixed UTC offset (the default: the offset its start is
// written with) or an IANA time zone ("Europe/Berlin", from the system's tz database in
// /usr/share/zoneinfo, Debian package tzdata), whose offset changes at daylight-saving switches.
//
// With a zone, date-times may omit their offset ("2026-03-29T01:30:00"): the zone resolves them. A
// local time that does not exist (inside a spring-forward gap) or exists twice (inside a fall-back
// overlap) is refused with a message naming the candidates, never guessed. Output times are written
// with the zone's offset at each instant, so a response's offsets change at a switch.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "api/iso_time.h"

namespace date {
class time_zone;
}

namespace vigil::api {

class WallClock {
 public:
  WallClock() = default;  // UTC
  static WallClock fixed(int offset_minutes);
  // Throws std::invalid_argument (a message for the API user) when the tz database lacks `name`.
  static WallClock zone(std::string_view name);

  // Reads the tz database's list of zones now, on the calling thread, and returns how many it
  // names: 0 when it cannot be read (no /usr/share/zoneinfo), and zone() then refuses every name.
  // The date library reads the list on its first use, behind a function-local static. A program
  // that looks zones up on several threads calls this before it starts them: each thread then sees
  // the list through its own creation. (The library is not built with ThreadSanitizer, which cannot
  // see that static's inline initialised-check and reports two threads' first lookups as a race.)
  static std::size_t load_zones();

  bool has_zone() const { return zone_ != nullptr; }
  // The IANA name, or "" for a fixed offset.
  std::string zone_name() const;

  // The UTC offset in force at an instant [minutes east of UTC].
  int offset_minutes_at(double unix_seconds) const;

  // `unix_seconds`, rounded to the nearest second, as local time with the offset in force then
  // (format_iso_time's shape: "2026-03-29T03:00:00+02:00").
  std::string format(double unix_seconds) const;

  // The instant of a local wall-clock reading, given as seconds since 1970-01-01T00:00 *local*.
  // Throws std::invalid_argument naming `text` when the reading does not exist or is ambiguous.
  double from_local(double local_seconds, std::string_view text) const;

  // A date-time as a request in this clock writes it: with its offset, or, in a zone, without one
  // (resolved by from_local; the offset is then the zone's at that instant). A fixed clock needs the
  // offset (parse_iso_time). Throws std::invalid_argument.
  IsoTime parse(std::string_view text) const;

  // Every instant showing the local reading `local_seconds`, earliest first: one, none (a gap) or
  // two (an overlap).
  std::vector<double> instants_of_local(double local_seconds) const;

  // The local clock hour [0, 24) at an instant.
  double clock_hour_at(double unix_seconds) const;

  // Every instant in (from, to] at which the offset changes.
  struct Change {
    double unix_seconds = 0.0;
    int offset_before = 0;  // [min]
    int offset_after = 0;   // [min]
  };
  std::vector<Change> changes(double from_unix, double to_unix) const;

 private:
  const date::time_zone* zone_ = nullptr;
  int offset_minutes_ = 0;  // without a zone
};

}  // namespace vigil::api
