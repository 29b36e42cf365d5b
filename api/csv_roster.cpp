#include "api/csv_roster.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <map>
#include <optional>
#include <utility>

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
  // A time without a UTC offset in a roster without a time zone: one problem however many times
  // have it, so it is reported once, at the first such time, with how many there are and the fix.
  void add_offsetless_time(std::string pointer, const std::string& text, int line) {
    if (offsetless_.count++ == 0) {
      offsetless_.at = errors_.size();
      offsetless_.pointer = std::move(pointer);
      offsetless_.text = text;
      offsetless_.first_line = line;
    }
    offsetless_.last_line = line;
  }
  bool empty() const { return errors_.empty() && offsetless_.count == 0; }
  void throw_if_any() {
    if (offsetless_.count > 0) {
      errors_.insert(errors_.begin() + static_cast<std::ptrdiff_t>(std::min(offsetless_.at, errors_.size())),
                     {offsetless_.pointer, offsetless_detail()});
      offsetless_ = {};
    }
    if (!errors_.empty()) throw InvalidRequest(errors_);
  }

 private:
  std::string offsetless_detail() const {
    const int others = offsetless_.count - 1;
    std::string where;
    if (others > 0)
      where = std::string(others == 1 ? ", nor does " : ", nor do ") + std::to_string(others) + " other time" +
              (others == 1 ? "" : "s") + " of the roster (" +
              (offsetless_.first_line == offsetless_.last_line ? "line " + std::to_string(offsetless_.first_line)
                                                               : "lines " + std::to_string(offsetless_.first_line) +
                                                                     " to " + std::to_string(offsetless_.last_line)) +
              ")";
    return "\"" + offsetless_.text + "\" has no UTC offset" + where +
           ", and the roster names no time zone: name it with the timezone query parameter (e.g. "
           "timezone=Europe/Berlin: the times are then read on its wall clock), or end every time with its "
           "offset (e.g. +01:00)";
  }

  struct Offsetless {
    int count = 0;
    std::size_t at = 0;  // where in errors_ the first one would have been
    std::string pointer, text;
    int first_line = 0, last_line = 0;
  };
  std::vector<FieldError> errors_;
  Offsetless offsetless_;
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

// Splits the text into RFC 4180 records, with the leniencies documented in the header, counting
// physical lines so that every error can name the line its record starts on.
class RecordReader {
 public:
  RecordReader(std::string_view text, Errors& errors) : text_(text), errors_(errors) {
    if (text_.starts_with("\xEF\xBB\xBF")) text_.remove_prefix(3);
  }

  std::vector<Record> read_all() {
    std::vector<Record> records;
    while (i_ < text_.size()) {
      Record r;
      r.line = line_;
      do {
        if (!read_field(r)) {  // a quote left open swallows the rest of the text
          records.push_back(std::move(r));
          return records;
        }
      } while (consume_comma());
      consume_eol();
      const bool blank = r.fields.size() == 1 && r.fields[0].empty() && !r.quoted_any;
      if (!blank) records.push_back(std::move(r));
    }
    return records;
  }

 private:
  bool at_eol() const { return i_ >= text_.size() || text_[i_] == '\n' || text_[i_] == '\r'; }
  void consume_eol() {
    if (i_ < text_.size() && text_[i_] == '\r') ++i_;
    if (i_ < text_.size() && text_[i_] == '\n') ++i_;
    ++line_;
  }
  bool consume_comma() {
    if (i_ >= text_.size() || text_[i_] != ',') return false;
    ++i_;
    return true;
  }

  // Appends the next field to `r`; false when it is a quoted field that is never closed.
  bool read_field(Record& r) {
    std::size_t j = i_;
    while (j < text_.size() && is_blank_char(text_[j])) ++j;
    if (j < text_.size() && text_[j] == '"') {
      i_ = j + 1;
      return read_quoted_field(r);
    }
    read_unquoted_field(r);
    return true;
  }

  // After the opening quote.
  bool read_quoted_field(Record& r) {
    r.quoted_any = true;
    QuotedValue value = read_quoted_value();
    if (!value.closed) {
      errors_.add(line_pointer(r.line), "a quoted field is never closed (a '\"' is missing)");
      r.bad = true;
      r.fields.push_back(value.text);
      return false;
    }
    while (i_ < text_.size() && is_blank_char(text_[i_])) ++i_;
    if (!at_eol() && text_[i_] != ',') {
      if (!r.bad)
        errors_.add(line_pointer(r.line),
                    "text after a closing quote; a quoted field must end at a comma or the "
                    "line's end");
      r.bad = true;
      while (!at_eol() && text_[i_] != ',') ++i_;
    }
    r.fields.push_back(std::move(value.text));
    return true;
  }

  struct QuotedValue {
    std::string text;
    bool closed = false;  // the closing quote was found before the text ended
  };

  // The value up to the closing quote, with "" read as one quote.
  QuotedValue read_quoted_value() {
    QuotedValue value;
    while (i_ < text_.size()) {
      const char c = text_[i_];
      if (c == '"') {
        if (i_ + 1 < text_.size() && text_[i_ + 1] == '"') {
          value.text += '"';
          i_ += 2;
          continue;
        }
        ++i_;
        value.closed = true;
        return value;
      }
      if (c == '\r' || c == '\n') {
        // A line break inside the field: kept as LF, counted as one physical line.
        if (c == '\r' && i_ + 1 < text_.size() && text_[i_ + 1] == '\n') ++i_;
        value.text += '\n';
        ++line_;
        ++i_;
        continue;
      }
      value.text += c;
      ++i_;
    }
    return value;
  }

  void read_unquoted_field(Record& r) {
    const std::size_t start = i_;
    while (!at_eol() && text_[i_] != ',') ++i_;
    const std::string value = trimmed(text_.substr(start, i_ - start));
    if (value.find('"') != std::string::npos && !r.bad) {
      errors_.add(line_pointer(r.line),
                  "a '\"' inside an unquoted field; quote the whole field and write \"\" "
                  "for each quote in it");
      r.bad = true;
    }
    r.fields.push_back(value);
  }

  std::string_view text_;
  Errors& errors_;
  std::size_t i_ = 0;  // the next character to read
  int line_ = 1;       // the physical line of text_[i_]
};

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool valid_id_char(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' || c == '_' || c == '-';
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

// A row's interval: a shift, or a history's sleep or light (with its lux).
struct Shift {
  int line = 0;
  Time start, end;
  double lux = 0.0;
  bool has_lux = false;  // a commitment's lux is optional
  std::string label;     // a commitment's label (the label column)
};

enum class RowKind { kShift, kSleep, kLight, kCommitment };

struct Worker {
  std::string id;
  int first_line = 0;
  std::vector<Shift> shifts;
  std::vector<Shift> sleep, light;  // the history's rows
  std::vector<Shift> commitments;
};

std::string ordinal(std::size_t n) {
  const std::size_t mod100 = n % 100, mod10 = n % 10;
  const char* suffix = (mod100 >= 11 && mod100 <= 13) ? "th"
                       : mod10 == 1                   ? "st"
                       : mod10 == 2                   ? "nd"
                       : mod10 == 3                   ? "rd"
                                                      : "th";
  return std::to_string(n) + suffix;
}

}  // namespace

std::string CsvRoster::csv_pointer(const std::string& json_pointer) const {
  for (const auto& [prefix, csv] : origins) {
    if (json_pointer == prefix) return csv;
    if (json_pointer.size() > prefix.size() && json_pointer.starts_with(prefix) && json_pointer[prefix.size()] == '/')
      return csv + json_pointer.substr(prefix.size());
  }
  return "/csv";
}

InvalidRequest CsvRoster::translate(const InvalidRequest& error) const {
  std::vector<FieldError> out;
  for (const FieldError& e : error.errors()) out.push_back({csv_pointer(e.pointer), e.detail});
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
    else if (name == "callback_url") options.callback_url = std::move(v);
    else if (name == "workplace_lux") options.workplace_lux = std::move(v);
    else if (name == "commute_before_minutes") options.commute_before_minutes = std::move(v);
    else if (name == "commute_after_minutes") options.commute_after_minutes = std::move(v);
    else if (name == "commute_lux") options.commute_lux = std::move(v);
    else if (name == "light_min_lux") options.light_min_lux = std::move(v);
    else
      throw InvalidQueryParameter(name,
                                  "is not a parameter of a text/csv roster (objective, timezone, horizon_start, "
                                  "horizon_end, callback_url, workplace_lux, commute_before_minutes, "
                                  "commute_after_minutes, commute_lux, light_min_lux)");
  }
  return options;
}

namespace {

// The query parameters, checked before the body is read: the time zone decides how its times read.
struct Settings {
  std::string objective = "shift_alertness";
  std::optional<WallClock> zone;
  std::optional<Time> horizon_start, horizon_end;
  // The worker's life (plan_life_request.h), for every worker of the roster; nullopt: the plan
  // request's defaults.
  std::optional<double> workplace_lux, commute_before_minutes, commute_after_minutes, commute_lux;
  std::optional<double> light_min_lux;  // light.min_lux
};

// A numeric query parameter in [lo, hi].
std::optional<double> query_number(const std::optional<std::string>& value, const char* name, double lo, double hi,
                                   const char* unit) {
  if (!value) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(value->c_str(), &end);
  if (value->empty() || *end != '\0' || !std::isfinite(v) || v < lo || v > hi)
    throw InvalidQueryParameter(name, "must be a number from " + format_number(lo) + " to " + format_number(hi) + unit);
  return v;
}

std::optional<Time> query_time(const std::optional<std::string>& value, const char* name,
                               const std::optional<WallClock>& zone) {
  if (!value) return std::nullopt;
  try {
    return parse_time(*value, zone);
  } catch (const std::invalid_argument& e) {
    throw InvalidQueryParameter(name, e.what());
  }
}

Settings read_settings(const CsvRosterOptions& options) {
  Settings settings;
  if (options.objective) {
    if (!objective_from_name(*options.objective))
      throw InvalidQueryParameter("objective", "unknown objective \"" + *options.objective + "\"; expected one of " +
                                                   std::string(kObjectiveNames));
    settings.objective = *options.objective;
  }
  if (options.timezone) {
    try {
      settings.zone = WallClock::zone(*options.timezone);
    } catch (const std::invalid_argument& e) {
      throw InvalidQueryParameter("timezone", e.what());
    }
  }
  settings.workplace_lux = query_number(options.workplace_lux, "workplace_lux", 0.0, kMaxLux, " lux");
  settings.commute_before_minutes =
      query_number(options.commute_before_minutes, "commute_before_minutes", 0.0, kMaxCommuteMinutes, " minutes");
  settings.commute_after_minutes =
      query_number(options.commute_after_minutes, "commute_after_minutes", 0.0, kMaxCommuteMinutes, " minutes");
  settings.commute_lux = query_number(options.commute_lux, "commute_lux", 0.0, kMaxLux, " lux");
  settings.light_min_lux = query_number(options.light_min_lux, "light_min_lux", 0.0, kMaxLux, " lux");
  settings.horizon_start = query_time(options.horizon_start, "horizon_start", settings.zone);
  settings.horizon_end = query_time(options.horizon_end, "horizon_end", settings.zone);
  if (settings.horizon_start && settings.horizon_end &&
      settings.horizon_end->unix_seconds <= settings.horizon_start->unix_seconds)
    throw InvalidQueryParameter("horizon_end", "must be after horizon_start");
  return settings;
}

// Where the three columns (and the optional kind and lux) are in every record. A repeated column is
// reported and its first occurrence used; a missing one ends the reading, since no row could be
// read without it.
struct Columns {
  std::size_t worker = 0, start = 0, end = 0;
  std::optional<std::size_t> kind, lux, label;
  std::size_t count = 0;  // fields per record
};

Columns read_header(const Record& header, Errors& errors) {
  std::map<std::string, std::size_t> column;
  for (std::size_t k = 0; k < header.fields.size(); ++k) {
    const std::string name = lower(trimmed(header.fields[k]));
    if (name != "worker" && name != "start" && name != "end" && name != "kind" && name != "lux" && name != "label")
      continue;
    if (!column.emplace(name, k).second) errors.add("/csv/header", "names the column " + name + " twice");
  }
  std::string missing;
  for (const char* name : {"worker", "start", "end"})
    if (!column.count(name)) missing += (missing.empty() ? "" : ", ") + std::string(name);
  if (!missing.empty()) {
    errors.add("/csv/header",
               "must name the columns worker, start and end (the first record is the header); "
               "missing: " +
                   missing);
    errors.throw_if_any();
  }
  const auto optional_column = [&](const char* name) -> std::optional<std::size_t> {
    const auto it = column.find(name);
    return it == column.end() ? std::nullopt : std::optional(it->second);
  };
  return {column["worker"],       column["start"],          column["end"],       optional_column("kind"),
          optional_column("lux"), optional_column("label"), header.fields.size()};
}

// Why `id` cannot name a worker (the plan request's rules), or nullopt.
std::optional<std::string> worker_id_problem(const std::string& id) {
  if (id.empty() || id.size() > kMaxWorkerIdLength)
    return "must be 1 to " + std::to_string(kMaxWorkerIdLength) + " characters long";
  if (!std::all_of(id.begin(), id.end(), valid_id_char))
    return "may contain only letters A-Z and a-z, digits and . _ -";
  return std::nullopt;
}

std::optional<Time> row_time(const Record& rec, std::size_t column, const char* name,
                             const std::optional<WallClock>& zone, Errors& errors) {
  try {
    return parse_time(rec.fields[column], zone);
  } catch (const std::invalid_argument& e) {
    const std::string detail = e.what();
    if (!zone && detail.find("missing UTC offset") != std::string::npos)
      errors.add_offsetless_time(field_pointer(rec.line, name), rec.fields[column], rec.line);
    else errors.add(field_pointer(rec.line, name), detail);
    return std::nullopt;
  }
}

struct Row {
  std::string id;
  RowKind kind = RowKind::kShift;
  Shift shift;
};

// The row's kind (an empty or absent kind is a shift) and, for light, its lux; nullopt after
// reporting what is wrong.
std::optional<std::pair<RowKind, double>> row_kind(const Record& rec, const Columns& columns, Errors& errors) {
  const std::string kind = columns.kind ? lower(rec.fields[*columns.kind]) : "";
  const std::string lux = columns.lux ? rec.fields[*columns.lux] : "";
  if (kind.empty() || kind == "shift" || kind == "sleep") {
    if (lux.empty()) return std::pair{kind == "sleep" ? RowKind::kSleep : RowKind::kShift, 0.0};
    errors.add(field_pointer(rec.line, "lux"), "is for light rows only; leave it empty");
    return std::nullopt;
  }
  if (kind != "light" && kind != "commitment") {
    errors.add(field_pointer(rec.line, "kind"), "must be shift, sleep, light or commitment (empty: shift)");
    return std::nullopt;
  }
  if (kind == "commitment" && lux.empty()) return std::pair{RowKind::kCommitment, -1.0};  // the habitual light
  char* end = nullptr;
  const double value = lux.empty() ? -1.0 : std::strtod(lux.c_str(), &end);
  if (lux.empty() || *end != '\0' || !std::isfinite(value) || value < 0.0 || value > kMaxLux) {
    errors.add(field_pointer(rec.line, "lux"),
               kind == "light" ? "a light row needs its lux: a number from 0 to " + format_number(kMaxLux)
                               : "must be empty (the habitual light) or a number from 0 to " + format_number(kMaxLux));
    return std::nullopt;
  }
  return std::pair{kind == "light" ? RowKind::kLight : RowKind::kCommitment, value};
}

// One shift record; nullopt after reporting what is wrong with it. Every field is checked, so that
// one response lists all of a row's errors.
std::optional<Row> read_row(const Record& rec, const Columns& columns, const std::optional<WallClock>& zone,
                            Errors& errors) {
  if (rec.fields.size() != columns.count) {
    errors.add(line_pointer(rec.line), "has " + std::to_string(rec.fields.size()) + " field" +
                                           (rec.fields.size() == 1 ? "" : "s") + "; the header has " +
                                           std::to_string(columns.count));
    return std::nullopt;
  }
  const std::string& id = rec.fields[columns.worker];
  const std::optional<std::string> id_problem = worker_id_problem(id);
  if (id_problem) errors.add(field_pointer(rec.line, "worker"), *id_problem);
  const std::optional<Time> start = row_time(rec, columns.start, "start", zone, errors);
  const std::optional<Time> end = row_time(rec, columns.end, "end", zone, errors);
  const bool ordered = !start || !end || end->unix_seconds > start->unix_seconds;
  if (!ordered) errors.add(field_pointer(rec.line, "end"), "must be after start");
  const auto kind = row_kind(rec, columns, errors);
  const std::string label = columns.label ? rec.fields[*columns.label] : "";
  if (!label.empty() && kind && kind->first != RowKind::kCommitment) {
    errors.add(field_pointer(rec.line, "label"), "is for commitment rows only; leave it empty");
    return std::nullopt;
  }
  if (!is_utf8(label)) {  // the label goes into the JSON request and the result as it is
    errors.add(field_pointer(rec.line, "label"), "must be UTF-8 text");
    return std::nullopt;
  }
  if (id_problem || !start || !end || !ordered || !kind) return std::nullopt;
  const bool has_lux = kind->first == RowKind::kLight || (kind->first == RowKind::kCommitment && kind->second >= 0);
  return Row{id, kind->first, {rec.line, *start, *end, std::max(0.0, kind->second), has_lux, label}};
}

// The workers in the order of their first row, each with its shifts in row order, within the
// plan request's limits on workers and shifts (a row beyond them is reported and left out).
class WorkerList {
 public:
  void add(const Row& row, Errors& errors) {
    auto [it, fresh] = index_.emplace(row.id, workers_.size());
    if (fresh) {
      if (workers_.size() >= static_cast<std::size_t>(kMaxWorkers)) {
        errors.add(field_pointer(row.shift.line, "worker"), "is the " + ordinal(workers_.size() + 1) +
                                                                " worker; at most " + std::to_string(kMaxWorkers) +
                                                                " are allowed per roster");
        index_.erase(it);
        return;
      }
      Worker w;
      w.id = row.id;
      w.first_line = row.shift.line;
      workers_.push_back(std::move(w));
    }
    Worker& w = workers_[it->second];
    if (row.kind == RowKind::kCommitment) {
      w.commitments.push_back(row.shift);
      return;
    }
    if (row.kind != RowKind::kShift) {
      (row.kind == RowKind::kSleep ? w.sleep : w.light).push_back(row.shift);
      return;
    }
    if (w.shifts.size() >= kMaxShiftsPerWorker) {
      errors.add(line_pointer(row.shift.line), "is the " + ordinal(w.shifts.size() + 1) + " shift of " + row.id +
                                                   "; at most " + std::to_string(kMaxShiftsPerWorker) +
                                                   " are allowed per worker");
      return;
    }
    w.shifts.push_back(row.shift);
  }
  const std::vector<Worker>& workers() const { return workers_; }

 private:
  std::vector<Worker> workers_;
  std::map<std::string, std::size_t> index_;
};

// Overlaps, per worker, named by line (the plan request would name JSON positions instead).
void check_overlaps(const std::vector<Worker>& workers, Errors& errors) {
  for (const Worker& w : workers) {
    std::vector<const Shift*> sorted;
    for (const Shift& s : w.shifts) sorted.push_back(&s);
    std::stable_sort(sorted.begin(), sorted.end(),
                     [](const Shift* a, const Shift* b) { return a->start.unix_seconds < b->start.unix_seconds; });
    const Shift* latest = nullptr;
    for (const Shift* s : sorted) {
      if (latest && s->start.unix_seconds < latest->end.unix_seconds)
        errors.add(line_pointer(s->line), "overlaps line " + std::to_string(latest->line) + " (worker " + w.id +
                                              "); a worker's shifts must not overlap");
      if (!latest || s->end.unix_seconds > latest->end.unix_seconds) latest = s;
    }
  }
}

struct Horizon {
  Time start, end;
  int fallback_offset = 0;  // for times written without an offset or zone: the earliest shift's
};

// The horizon from the query, or by default from 24 h before the earliest shift start to the latest
// shift end. Too long a horizon is the query's fault when it set a bound, else the roster's.
Horizon horizon_of(const std::vector<Worker>& workers, const Settings& settings) {
  const Shift* first = nullptr;
  const Shift* last = nullptr;
  for (const Worker& w : workers)
    for (const Shift& s : w.shifts) {
      if (!first || s.start.unix_seconds < first->start.unix_seconds) first = &s;
      if (!last || s.end.unix_seconds > last->end.unix_seconds) last = &s;
    }
  // Commitments after the last shift extend the default horizon to their end.
  for (const Worker& w : workers)
    for (const Shift& c : w.commitments)
      if (last && c.end.unix_seconds > last->end.unix_seconds) last = &c;
  const std::optional<Time>& query_start = settings.horizon_start;
  const std::optional<Time>& query_end = settings.horizon_end;
  const Horizon h{
      query_start ? *query_start : Time{first->start.unix_seconds - kDefaultLeadSeconds, first->start.written_offset},
      query_end ? *query_end : Time{last->end.unix_seconds, last->end.written_offset},
      first->start.written_offset.value_or(0)};
  if (h.end.unix_seconds <= h.start.unix_seconds) {
    // Only with one bound from the query.
    throw InvalidQueryParameter(query_start ? "horizon_start" : "horizon_end",
                                query_start ? "must be before the roster's last shift end"
                                            : "must be after the roster's first shift start - 24 h");
  }
  const double days = (h.end.unix_seconds - h.start.unix_seconds) / kSecondsPerDay;
  if (days > kMaxHorizonDays) {
    const std::string detail = "the horizon is " + format_number(std::round(days * 100.0) / 100.0) +
                               " days long; at most " + format_number(kMaxHorizonDays) + " days are allowed";
    if (query_start || query_end) throw InvalidQueryParameter(query_end ? "horizon_end" : "horizon_start", detail);
    throw InvalidRequest({{"/csv", detail + " (the default horizon runs from 24 h before the first shift to the "
                                            "end of the last; split the roster)"}});
  }
  return h;
}

// A worker's sleep and light rows as its history, starting at the earliest of them; their origins
// are added to `origins` (the history's start to the row it comes from).
template <typename TimeText>
json history_of(const Worker& w, const std::string& wp, const TimeText& time_text,
                std::vector<std::pair<std::string, std::string>>& origins) {
  const std::string hp = pointer_append(wp, "history");
  const Shift* first = nullptr;
  json out = {{"sleep", json::array()}, {"light", json::array()}};
  for (const auto& [key, rows] : {std::pair{"sleep", &w.sleep}, std::pair{"light", &w.light}})
    for (std::size_t j = 0; j < rows->size(); ++j) {
      const Shift& s = (*rows)[j];
      if (!first || s.start.unix_seconds < first->start.unix_seconds) first = &s;
      json item = {{"start", time_text(s.start)}, {"end", time_text(s.end)}};
      if (rows == &w.light) item["lux"] = s.lux;
      out[key].push_back(std::move(item));
      origins.push_back({pointer_append(pointer_append(hp, key), j), line_pointer(s.line)});
    }
  out["start"] = time_text(first->start);
  origins.push_back({pointer_append(hp, "start"), field_pointer(first->line, "start")});
  origins.push_back({hp, line_pointer(first->line)});
  return out;
}

// The plan request, and where each of its parts came from in the CSV (most specific first, as
// CsvRoster::translate expects).
CsvRoster plan_request_of(const std::vector<Worker>& workers, const Settings& settings, const Horizon& horizon) {
  const auto time_text = [&](const Time& t) { return written(t, settings.zone, horizon.fallback_offset); };
  CsvRoster out;
  json list = json::array();
  for (std::size_t i = 0; i < workers.size(); ++i) {
    const Worker& w = workers[i];
    const std::string wp = pointer_append("/workers", i);
    json shifts = json::array();
    for (std::size_t j = 0; j < w.shifts.size(); ++j) {
      const Shift& s = w.shifts[j];
      shifts.push_back({{"start", time_text(s.start)}, {"end", time_text(s.end)}});
      out.origins.push_back({pointer_append(pointer_append(wp, "shifts"), j), line_pointer(s.line)});
    }
    out.origins.push_back({pointer_append(wp, "shifts"), field_pointer(w.first_line, "worker")});
    out.origins.push_back({pointer_append(wp, "id"), field_pointer(w.first_line, "worker")});
    json worker = {{"id", w.id}, {"shifts", std::move(shifts)}};
    if (!w.sleep.empty() || !w.light.empty()) worker["history"] = history_of(w, wp, time_text, out.origins);
    if (!w.commitments.empty()) {
      json commitments = json::array();
      for (std::size_t j = 0; j < w.commitments.size(); ++j) {
        const Shift& c = w.commitments[j];
        json item = {{"start", time_text(c.start)}, {"end", time_text(c.end)}};
        if (c.has_lux) item["lux"] = c.lux;
        if (!c.label.empty()) item["label"] = c.label;
        commitments.push_back(std::move(item));
        const std::string cp = pointer_append(pointer_append(wp, "commitments"), j);
        out.origins.push_back({pointer_append(cp, "label"), field_pointer(c.line, "label")});
        out.origins.push_back({pointer_append(cp, "lux"), field_pointer(c.line, "lux")});
        out.origins.push_back({pointer_append(cp, "start"), field_pointer(c.line, "start")});
        out.origins.push_back({pointer_append(cp, "end"), field_pointer(c.line, "end")});
        out.origins.push_back({cp, line_pointer(c.line)});
      }
      worker["commitments"] = std::move(commitments);
    }
    out.origins.push_back({wp, line_pointer(w.first_line)});
    list.push_back(std::move(worker));
  }
  out.origins.push_back({"/workers", "/csv"});
  out.request = {{"objective", settings.objective},
                 {"horizon", {{"start", time_text(horizon.start)}, {"end", time_text(horizon.end)}}},
                 {"workers", std::move(list)}};
  if (settings.zone) out.request["timezone"] = settings.zone->zone_name();
  if (settings.workplace_lux) out.request["workplace_light"] = {{"lux", *settings.workplace_lux}};
  if (settings.commute_before_minutes || settings.commute_after_minutes) {
    json commute = json::object();
    if (settings.commute_before_minutes) commute["before"] = *settings.commute_before_minutes;
    if (settings.commute_after_minutes) commute["after"] = *settings.commute_after_minutes;
    out.request["commute_minutes"] = std::move(commute);
  }
  if (settings.commute_lux) out.request["commute_lux"] = *settings.commute_lux;
  if (settings.light_min_lux) out.request["light"] = {{"min_lux", *settings.light_min_lux}};
  return out;
}

}  // namespace

// The body's errors are collected, not thrown one by one, so that one response names every bad
// row; reading stops early only where nothing further could be checked (no records, no usable
// header), and the horizon is checked only for a roster without errors.
CsvRoster parse_csv_roster(std::string_view text, const CsvRosterOptions& options) {
  const Settings settings = read_settings(options);
  Errors errors;
  const std::vector<Record> records = RecordReader(text, errors).read_all();
  if (records.empty()) {
    errors.add("/csv", "holds no records; expected the header worker,start,end and one row per shift");
    errors.throw_if_any();
  }
  const Columns columns = read_header(records.front(), errors);
  if (records.size() == 1) errors.add("/csv", "has a header but no shifts; expected one row per shift");
  WorkerList workers;
  for (std::size_t r = 1; r < records.size(); ++r) {
    if (records[r].bad) continue;  // its syntax error is reported already
    if (const std::optional<Row> row = read_row(records[r], columns, settings.zone, errors)) workers.add(*row, errors);
  }
  check_overlaps(workers.workers(), errors);
  if (errors.empty() &&
      std::all_of(workers.workers().begin(), workers.workers().end(), [](const Worker& w) { return w.shifts.empty(); }))
    errors.add("/csv", "has no shifts (only sleep and light rows); expected one row per shift");
  errors.throw_if_any();
  CsvRoster roster = plan_request_of(workers.workers(), settings, horizon_of(workers.workers(), settings));
  if (options.callback_url) {
    roster.request["callback"] = {{"url", *options.callback_url}};
    roster.origins.insert(roster.origins.begin(), {"/callback", "/callback"});
  }
  return roster;
}

}  // namespace vigil::api
