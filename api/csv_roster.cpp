#include "api/csv_roster.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <optional>

#include "api/iso_time.h"
#include "api/plan_request.h"
#include "api/request_reader.h"
#include "api/simulation_request.h"
#include "api/wall_clock.h"

namespace vigil::api {

namespace {

using nlohmann::json;

constexpr double kSecondsPerDay = 86400.0;
constexpr double kDefaultLeadSeconds = kSecondsPerDay;  // the horizon starts 24 h before the first shift

std::string line_pointer(int line) { return "/csv/line/" + std::to_string(line); }
std::string field_pointer(int line, std::string_view column) { return line_pointer(line) + "/" + std::string(column); }

// Collects errors up to kMaxCsvErrors, then one "/csv" note.
class Errors {
 public:
  void add(std::string pointer, std::string detail) {
    if (errors_.size() < kMaxCsvErrors) {
      errors_.push_back({std::move(pointer), std::move(detail)});
    } else if (!truncated_) {
      truncated_ = true;
      errors_.push_back({"/csv", "more errors follow; the first " + std::to_string(kMaxCsvErrors) + " are listed"});
    }
  }
  bool empty() const { return errors_.empty(); }
  void throw_if_any() const {
    if (!errors_.empty()) throw InvalidRequest(errors_);
  }

 private:
  std::vector<FieldError> errors_;
  bool truncated_ = false;
};

struct Record {
  int line = 0;  // physical line the record starts on
  std::vector<std::string> fields;
  bool quoted_any = false;
  bool bad = false;  // a syntax error was reported for it
};

bool is_blank_char(char c) { return c == ' ' || c == '\t'; }

std::string trimmed(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && is_blank_char(s[a])) ++a;
  while (b > a && is_blank_char(s[b - 1])) --b;
  return std::string(s.substr(a, b - a));
}

// RFC 4180 records, with the leniencies documented in the header.
std::vector<Record> read_records(std::string_view text, Errors& errors) {
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);
  std::vector<Record> records;
  std::size_t i = 0;
  int line = 1;
  const auto at_eol = [&] { return i >= text.size() || text[i] == '\n' || text[i] == '\r'; };
  const auto consume_eol = [&] {
    if (i < text.size() && text[i] == '\r') ++i;
    if (i < text.size() && text[i] == '\n') ++i;
    ++line;
  };
  while (i < text.size()) {
    Record r;
    r.line = line;
    for (;;) {
      std::size_t j = i;
      while (j < text.size() && is_blank_char(text[j])) ++j;
      if (j < text.size() && text[j] == '"') {
        // Quoted field.
        i = j + 1;
        r.quoted_any = true;
        std::string value;
        bool closed = false;
        while (i < text.size()) {
          const char c = text[i];
          if (c == '"') {
            if (i + 1 < text.size() && text[i + 1] == '"') {
              value += '"';
              i += 2;
              continue;
            }
            ++i;
            closed = true;
            break;
          }
          if (c == '\r' || c == '\n') {
            // A line break inside the field: kept as LF, counted as one physical line.
            if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
            value += '\n';
            ++line;
            ++i;
            continue;
          }
          value += c;
          ++i;
        }
        if (!closed) {
          errors.add(line_pointer(r.line), "a quoted field is never closed (a '\"' is missing)");
          r.bad = true;
          r.fields.push_back(value);
          records.push_back(std::move(r));
          return records;
        }
        while (i < text.size() && is_blank_char(text[i])) ++i;
        if (!at_eol() && text[i] != ',') {
          if (!r.bad)
            errors.add(line_pointer(r.line), "text after a closing quote; a quoted field must end at a comma or the "
                                             "line's end");
          r.bad = true;
          while (!at_eol() && text[i] != ',') ++i;
        }
        r.fields.push_back(std::move(value));
      } else {
        const std::size_t start = i;
        while (!at_eol() && text[i] != ',') ++i;
        const std::string value = trimmed(text.substr(start, i - start));
        if (value.find('"') != std::string::npos && !r.bad) {
          errors.add(line_pointer(r.line), "a '\"' inside an unquoted field; quote the whole field and write \"\" "
                                           "for each quote in it");
          r.bad = true;
        }
        r.fields.push_back(value);
      }
      if (i < text.size() && text[i] == ',') {
        ++i;
        continue;
      }
      break;
    }
    consume_eol();
    const bool blank = r.fields.size() == 1 && r.fields[0].empty() && !r.quoted_any;
    if (!blank) records.push_back(std::move(r));
  }
  return records;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool valid_id_char(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
         c == '-';
}

struct Time {
  double unix_seconds = 0.0;
  std::optional<int> written_offset;  // the offset written in the text, if any
};

// A CSV or query time: ISO-8601 with 'T' or a space; without an offset only with a zone.
Time parse_time(std::string text, const std::optional<WallClock>& zone) {
  if (text.size() > 10 && text[10] == ' ') text[10] = 'T';
  const LocalDateTime t = parse_local_date_time(text, zone.has_value());
  Time out;
  if (t.offset_minutes) {
    out.unix_seconds = t.local_seconds - *t.offset_minutes * 60.0;
    out.written_offset = t.offset_minutes;
  } else {
    out.unix_seconds = zone->from_local(t.local_seconds, text);
  }
  if (out.unix_seconds != std::floor(out.unix_seconds))
    throw std::invalid_argument("\"" + text + "\" must be a whole second (plans are written to the second)");
  return out;
}

// How the request writes a time: in the zone's offset at that instant, else in the offset written.
std::string written(const Time& t, const std::optional<WallClock>& zone, int fallback_offset) {
  if (zone) return zone->format(t.unix_seconds);
  return format_iso_time(t.unix_seconds, t.written_offset.value_or(fallback_offset));
}

struct Shift {
  int line = 0;
  Time start, end;
};

struct Worker {
  std::string id;
  int first_line = 0;
  std::vector<Shift> shifts;
};

std::string ordinal(std::size_t n) {
  const std::size_t mod100 = n % 100, mod10 = n % 10;
  const char* suffix = (mod100 >= 11 && mod100 <= 13) ? "th" : mod10 == 1 ? "st" : mod10 == 2 ? "nd" : mod10 == 3 ? "rd" : "th";
  return std::to_string(n) + suffix;
}

}  // namespace

InvalidRequest CsvRoster::translate(const InvalidRequest& error) const {
  std::vector<FieldError> out;
  for (const FieldError& e : error.errors()) {
    std::string pointer = "/csv";
    for (const auto& [prefix, csv] : origins) {
      if (e.pointer == prefix) {
        pointer = csv;
        break;
      }
      if (e.pointer.size() > prefix.size() && e.pointer.starts_with(prefix) && e.pointer[prefix.size()] == '/') {
        pointer = csv + e.pointer.substr(prefix.size());
        break;
      }
    }
    out.push_back({pointer, e.detail});
  }
  return InvalidRequest(out);
}

CsvRosterOptions csv_roster_options(const std::map<std::string, std::string>& query) {
  CsvRosterOptions options;
  for (const auto& [name, value] : query) {
    std::string v = value;
    // A form-encoded space between date and time ("2026-03-02+08:00") reads as that space; any
    // other '+' is an offset's sign.
    if (name.starts_with("horizon_") && v.size() > 10 && v[10] == '+') v[10] = ' ';
    if (name == "objective") options.objective = std::move(v);
    else if (name == "timezone") options.timezone = std::move(v);
    else if (name == "horizon_start") options.horizon_start = std::move(v);
    else if (name == "horizon_end") options.horizon_end = std::move(v);
    else
      throw InvalidQueryParameter(
          name, "is not a parameter of a text/csv roster (objective, timezone, horizon_start, horizon_end)");
  }
  return options;
}

CsvRoster parse_csv_roster(std::string_view text, const CsvRosterOptions& options) {
  // Query parameters first: they shape how the body is read.
  std::string objective = "shift_alertness";
  if (options.objective) {
    if (!objective_from_name(*options.objective))
      throw InvalidQueryParameter("objective", "unknown objective \"" + *options.objective + "\"; expected one of " +
                                                   std::string(kObjectiveNames));
    objective = *options.objective;
  }
  std::optional<WallClock> zone;
  if (options.timezone) {
    try {
      zone = WallClock::zone(*options.timezone);
    } catch (const std::invalid_argument& e) {
      throw InvalidQueryParameter("timezone", e.what());
    }
  }
  std::optional<Time> horizon_start, horizon_end;
  const auto query_time = [&](const std::optional<std::string>& value, const char* name) -> std::optional<Time> {
    if (!value) return std::nullopt;
    try {
      return parse_time(*value, zone);
    } catch (const std::invalid_argument& e) {
      throw InvalidQueryParameter(name, e.what());
    }
  };
  horizon_start = query_time(options.horizon_start, "horizon_start");
  horizon_end = query_time(options.horizon_end, "horizon_end");
  if (horizon_start && horizon_end && horizon_end->unix_seconds <= horizon_start->unix_seconds)
    throw InvalidQueryParameter("horizon_end", "must be after horizon_start");

  Errors errors;
  const std::vector<Record> records = read_records(text, errors);
  if (records.empty()) {
    errors.add("/csv", "holds no records; expected the header worker,start,end and one row per shift");
    errors.throw_if_any();
  }

  // The header.
  const Record& header = records.front();
  std::map<std::string, std::size_t> column;
  for (std::size_t k = 0; k < header.fields.size(); ++k) {
    const std::string name = lower(trimmed(header.fields[k]));
    if (name != "worker" && name != "start" && name != "end") continue;
    if (!column.emplace(name, k).second) errors.add("/csv/header", "names the column " + name + " twice");
  }
  std::vector<std::string> missing;
  for (const char* name : {"worker", "start", "end"})
    if (!column.count(name)) missing.push_back(name);
  if (!missing.empty()) {
    std::string list;
    for (const std::string& m : missing) list += (list.empty() ? "" : ", ") + m;
    errors.add("/csv/header", "must name the columns worker, start and end (the first record is the header); "
                              "missing: " + list);
    errors.throw_if_any();
  }
  if (records.size() == 1) errors.add("/csv", "has a header but no shifts; expected one row per shift");

  // The rows.
  std::vector<Worker> workers;
  std::map<std::string, std::size_t> worker_index;
  for (std::size_t r = 1; r < records.size(); ++r) {
    const Record& rec = records[r];
    if (rec.bad) continue;
    if (rec.fields.size() != header.fields.size()) {
      errors.add(line_pointer(rec.line), "has " + std::to_string(rec.fields.size()) + " field" +
                                             (rec.fields.size() == 1 ? "" : "s") + "; the header has " +
                                             std::to_string(header.fields.size()));
      continue;
    }
    const std::string& id = rec.fields[column["worker"]];
    bool ok = true;
    if (id.empty() || id.size() > kMaxWorkerIdLength) {
      errors.add(field_pointer(rec.line, "worker"),
                 "must be 1 to " + std::to_string(kMaxWorkerIdLength) + " characters long");
      ok = false;
    } else if (!std::all_of(id.begin(), id.end(), valid_id_char)) {
      errors.add(field_pointer(rec.line, "worker"), "may contain only letters A-Z and a-z, digits and . _ -");
      ok = false;
    }
    std::optional<Time> start, end;
    for (const char* name : {"start", "end"}) {
      try {
        (std::string_view(name) == "start" ? start : end) = parse_time(rec.fields[column[name]], zone);
      } catch (const std::invalid_argument& e) {
        std::string detail = e.what();
        if (!zone && detail.find("missing UTC offset") != std::string::npos)
          detail += ", or name the roster's time zone with the timezone query parameter";
        errors.add(field_pointer(rec.line, name), detail);
        ok = false;
      }
    }
    if (start && end && end->unix_seconds <= start->unix_seconds) {
      errors.add(field_pointer(rec.line, "end"), "must be after start");
      ok = false;
    }
    if (!ok) continue;
    auto [it, fresh] = worker_index.emplace(id, workers.size());
    if (fresh) {
      if (workers.size() >= static_cast<std::size_t>(kMaxWorkers)) {
        errors.add(field_pointer(rec.line, "worker"), "is the " + ordinal(workers.size() + 1) + " worker; at most " +
                                                          std::to_string(kMaxWorkers) + " are allowed per roster");
        worker_index.erase(it);
        continue;
      }
      workers.push_back({id, rec.line, {}});
    }
    Worker& w = workers[it->second];
    if (w.shifts.size() >= kMaxShiftsPerWorker) {
      errors.add(line_pointer(rec.line), "is the " + ordinal(w.shifts.size() + 1) + " shift of " + id + "; at most " +
                                             std::to_string(kMaxShiftsPerWorker) + " are allowed per worker");
      continue;
    }
    w.shifts.push_back({rec.line, *start, *end});
  }

  // Overlaps, per worker (named by line; the plan request would name JSON positions).
  for (const Worker& w : workers) {
    std::vector<const Shift*> sorted;
    for (const Shift& s : w.shifts) sorted.push_back(&s);
    std::stable_sort(sorted.begin(), sorted.end(), [](const Shift* a, const Shift* b) {
      return a->start.unix_seconds < b->start.unix_seconds;
    });
    const Shift* latest = nullptr;
    for (const Shift* s : sorted) {
      if (latest && s->start.unix_seconds < latest->end.unix_seconds)
        errors.add(line_pointer(s->line), "overlaps line " + std::to_string(latest->line) + " (worker " + w.id +
                                              "); a worker's shifts must not overlap");
      if (!latest || s->end.unix_seconds > latest->end.unix_seconds) latest = s;
    }
  }
  errors.throw_if_any();

  // The horizon: from the query, or around the shifts.
  const Shift* first = nullptr;
  const Shift* last = nullptr;
  for (const Worker& w : workers)
    for (const Shift& s : w.shifts) {
      if (!first || s.start.unix_seconds < first->start.unix_seconds) first = &s;
      if (!last || s.end.unix_seconds > last->end.unix_seconds) last = &s;
    }
  const int fallback_offset = first->start.written_offset.value_or(0);
  const Time start = horizon_start ? *horizon_start
                                   : Time{first->start.unix_seconds - kDefaultLeadSeconds, first->start.written_offset};
  const Time end = horizon_end ? *horizon_end : Time{last->end.unix_seconds, last->end.written_offset};
  const double days = (end.unix_seconds - start.unix_seconds) / kSecondsPerDay;
  const std::string days_text = format_number(std::round(days * 100.0) / 100.0);
  if (end.unix_seconds <= start.unix_seconds) {
    // Only with one bound from the query.
    throw InvalidQueryParameter(horizon_start ? "horizon_start" : "horizon_end",
                                horizon_start ? "must be before the roster's last shift end"
                                              : "must be after the roster's first shift start - 24 h");
  }
  if (days > kMaxHorizonDays) {
    const std::string detail = "the horizon is " + days_text + " days long; at most " +
                               format_number(kMaxHorizonDays) + " days are allowed";
    if (horizon_start || horizon_end) throw InvalidQueryParameter(horizon_end ? "horizon_end" : "horizon_start", detail);
    throw InvalidRequest({{"/csv", detail + " (the default horizon runs from 24 h before the first shift to the "
                                            "end of the last; split the roster)"}});
  }

  CsvRoster out;
  json list = json::array();
  for (std::size_t i = 0; i < workers.size(); ++i) {
    const Worker& w = workers[i];
    const std::string wp = pointer_append("/workers", i);
    json shifts = json::array();
    for (std::size_t j = 0; j < w.shifts.size(); ++j) {
      const Shift& s = w.shifts[j];
      shifts.push_back({{"start", written(s.start, zone, fallback_offset)}, {"end", written(s.end, zone, fallback_offset)}});
      out.origins.push_back({pointer_append(pointer_append(wp, "shifts"), j), line_pointer(s.line)});
    }
    out.origins.push_back({pointer_append(wp, "shifts"), field_pointer(w.first_line, "worker")});
    out.origins.push_back({pointer_append(wp, "id"), field_pointer(w.first_line, "worker")});
    out.origins.push_back({wp, line_pointer(w.first_line)});
    list.push_back({{"id", w.id}, {"shifts", std::move(shifts)}});
  }
  out.origins.push_back({"/workers", "/csv"});
  out.request = {{"objective", objective},
                 {"horizon", {{"start", written(start, zone, fallback_offset)}, {"end", written(end, zone, fallback_offset)}}},
                 {"workers", std::move(list)}};
  if (zone) out.request["timezone"] = zone->zone_name();
  return out;
}

}  // namespace vigil::api
