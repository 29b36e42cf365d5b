#include "api/wall_clock.h"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include <date/tz.h>

#include "api/iso_time.h"

namespace vigil::api {

namespace {

using Seconds = std::chrono::seconds;

date::sys_seconds sys_at(double unix_seconds) {
  return date::sys_seconds{Seconds{static_cast<long long>(std::floor(unix_seconds))}};
}

int minutes_of(Seconds offset) { return static_cast<int>(offset.count() / 60); }

}  // namespace

WallClock WallClock::fixed(int offset_minutes) {
  WallClock c;
  c.offset_minutes_ = offset_minutes;
  return c;
}

WallClock WallClock::zone(std::string_view name) {
  WallClock c;
  try {
    c.zone_ = date::locate_zone(name);
  } catch (const std::exception&) {
    throw std::invalid_argument("unknown time zone \"" + std::string(name) +
                                "\"; expected an IANA name such as Europe/Berlin or America/New_York");
  }
  return c;
}

std::size_t WallClock::load_zones() {
  try {
    return date::get_tzdb().zones.size();
  } catch (const std::exception&) {
    return 0;
  }
}

std::string WallClock::zone_name() const { return zone_ ? zone_->name() : std::string(); }

int WallClock::offset_minutes_at(double unix_seconds) const {
  if (!zone_) return offset_minutes_;
  return minutes_of(zone_->get_info(sys_at(unix_seconds)).offset);
}

std::string WallClock::format(double unix_seconds) const {
  const double whole = std::round(unix_seconds);
  return format_iso_time(whole, offset_minutes_at(whole));
}

double WallClock::from_local(double local_seconds, std::string_view text) const {
  if (!zone_) return local_seconds - offset_minutes_ * 60.0;
  const double whole = std::floor(local_seconds);
  const date::local_seconds local{Seconds{static_cast<long long>(whole)}};
  const date::local_info info = zone_->get_info(local);
  const std::string name = zone_->name();
  switch (info.result) {
    case date::local_info::unique: return local_seconds - static_cast<double>(info.first.offset.count());
    case date::local_info::nonexistent:
      throw std::invalid_argument("\"" + std::string(text) + "\" does not exist in " + name +
                                  ": the clocks jump from " + format_utc_offset(minutes_of(info.first.offset)) +
                                  " to " + format_utc_offset(minutes_of(info.second.offset)) + " then");
    case date::local_info::ambiguous:
    default:
      throw std::invalid_argument("\"" + std::string(text) + "\" happens twice in " + name + " (at " +
                                  format_utc_offset(minutes_of(info.first.offset)) + " and at " +
                                  format_utc_offset(minutes_of(info.second.offset)) + "); write it with its offset");
  }
}

IsoTime WallClock::parse(std::string_view text) const {
  if (!zone_) return parse_iso_time(text);
  const LocalDateTime local = parse_local_date_time(text, true);
  if (local.offset_minutes) return {local.local_seconds - *local.offset_minutes * 60.0, *local.offset_minutes};
  const double unix_seconds = from_local(local.local_seconds, text);
  return {unix_seconds, offset_minutes_at(unix_seconds)};
}

std::vector<double> WallClock::instants_of_local(double local_seconds) const {
  if (!zone_) return {local_seconds - offset_minutes_ * 60.0};
  const date::local_seconds local{Seconds{static_cast<long long>(std::floor(local_seconds))}};
  const date::local_info info = zone_->get_info(local);
  switch (info.result) {
    case date::local_info::unique: return {local_seconds - static_cast<double>(info.first.offset.count())};
    case date::local_info::ambiguous:
      return {local_seconds - static_cast<double>(info.first.offset.count()),
              local_seconds - static_cast<double>(info.second.offset.count())};
    default: return {};
  }
}

double WallClock::clock_hour_at(double unix_seconds) const {
  const double local = unix_seconds + offset_minutes_at(unix_seconds) * 60.0;
  const double h = std::fmod(local / 3600.0, 24.0);
  return h < 0 ? h + 24.0 : h;
}

std::vector<WallClock::Change> WallClock::changes(double from_unix, double to_unix) const {
  std::vector<Change> out;
  if (!zone_ || !(to_unix > from_unix)) return out;
  date::sys_info info = zone_->get_info(sys_at(from_unix));
  // A zone changes its offset a few times a year at most; the bound guards against a broken database.
  for (int guard = 0; guard < 10000; ++guard) {
    const double end = static_cast<double>(info.end.time_since_epoch().count());
    if (!(end <= to_unix)) break;
    const date::sys_info next = zone_->get_info(info.end);
    // Some database entries change only the abbreviation or the DST flag.
    if (next.offset != info.offset) out.push_back({end, minutes_of(info.offset), minutes_of(next.offset)});
    info = next;
  }
  return out;
}

}  // namespace vigil::api
