// The iCalendar export, parsed back as a calendar app would: CRLF lines of at most 75 octets,
// unfolded, split into properties, TEXT unescaped; every event checked against the plan.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "api/calendar_ics.h"
#include "api/iso_time.h"
#include "api/optimize.h"

using nlohmann::json;
using vigil::api::ics_escape_text;
using vigil::api::ics_fold_line;
using vigil::api::render_plan_ics;

namespace {

using Properties = std::map<std::string, std::string>;

struct Calendar {
  Properties properties;
  std::vector<Properties> events;
};

std::string unescape_text(const std::string& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i] != '\\' || i + 1 == v.size()) {
      out += v[i];
      continue;
    }
    const char c = v[++i];
    out += (c == 'n' || c == 'N') ? '\n' : c;
  }
  return out;
}

// Checks the line structure, unfolds, and reads the components (REQUIREs on violations).
Calendar parse_ics(const std::string& text) {
  REQUIRE(text.size() >= 2);
  REQUIRE(text.substr(text.size() - 2) == "\r\n");
  std::vector<std::string> physical;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t lf = text.find('\n', pos);
    REQUIRE(lf != std::string::npos);
    REQUIRE(lf > pos);
    REQUIRE(text[lf - 1] == '\r');  // no bare LF
    const std::string line = text.substr(pos, lf - 1 - pos);
    REQUIRE(line.find('\r') == std::string::npos);
    INFO(line);
    REQUIRE(line.size() <= 75);  // octets
    physical.push_back(line);
    pos = lf + 1;
  }
  std::vector<std::string> logical;
  for (const std::string& l : physical) {
    if (!l.empty() && (l[0] == ' ' || l[0] == '\t')) {
      REQUIRE(!logical.empty());
      logical.back() += l.substr(1);
    } else {
      logical.push_back(l);
    }
  }
  Calendar cal;
  std::vector<std::string> stack;
  for (const std::string& l : logical) {
    const std::size_t colon = l.find(':');
    REQUIRE(colon != std::string::npos);
    const std::string name = l.substr(0, std::min(colon, l.find(';'))), value = l.substr(colon + 1);
    if (name == "BEGIN") {
      stack.push_back(value);
      if (value == "VEVENT") cal.events.emplace_back();
      continue;
    }
    if (name == "END") {
      REQUIRE(!stack.empty());
      REQUIRE(stack.back() == value);
      stack.pop_back();
      continue;
    }
    REQUIRE(!stack.empty());
    Properties& target = stack.back() == "VEVENT" ? cal.events.back() : cal.properties;
    REQUIRE(target.count(name) == 0);  // no property twice
    target[name] = value;
  }
  REQUIRE(stack.empty());
  REQUIRE(logical.front() == "BEGIN:VCALENDAR");
  REQUIRE(logical.back() == "END:VCALENDAR");
  return cal;
}

std::string utc(const std::string& iso) {
  const double t = vigil::api::parse_iso_time(iso).unix_seconds;
  std::string s = vigil::api::format_iso_time(t, 0).substr(0, 19), out;
  for (char c : s)
    if (c != '-' && c != ':') out += c;
  return out + "Z";
}

json synthetic_plan(const std::string& id = "nurse-1") {
  const auto t = [](const std::string& local) { return local + "+01:00"; };
  json worker = {
      {"id", id},
      {"sleep_episodes",
       {{{"start", t("2026-03-02T09:00:00")}, {"end", t("2026-03-02T10:00:00")}, {"kind", "main"},
         {"onset_cause", "scheduled"}, {"wake_cause", "comfort_limit"}},
        {{"start", t("2026-03-02T21:00:00")}, {"end", t("2026-03-02T22:30:00")}, {"kind", "nap"}},
        {{"start", t("2026-03-03T07:00:00")}, {"end", t("2026-03-03T12:00:00")}, {"kind", "main"}}}},
      {"shifts",
       {{{"start", t("2026-03-02T23:00:00")}, {"end", t("2026-03-03T07:00:00")}},
        {{"start", t("2026-03-03T13:00:00")}, {"end", t("2026-03-03T14:00:00")}}}},
      {"light",
       {{{"start", t("2026-03-02T08:00:00")}, {"end", t("2026-03-02T12:00:00")}, {"lux", 150}},
        {{"start", t("2026-03-02T12:00:00")}, {"end", t("2026-03-02T23:00:00")}, {"lux", 0}},
        {{"start", t("2026-03-02T23:00:00")}, {"end", t("2026-03-03T01:00:00")}, {"lux", 75}},
        {{"start", t("2026-03-03T01:00:00")}, {"end", t("2026-03-03T07:00:00")}, {"lux", 150}},
        {{"start", t("2026-03-03T07:00:00")}, {"end", t("2026-03-03T14:00:00")}, {"lux", 10}}}}};
  return {{"workers", json::array({worker})},
          {"window", {{"start", t("2026-03-02T08:00:00")}, {"end", t("2026-03-03T14:00:00")}}},
          {"request", {{"light", {{"max_lux", 150}}}}}};
}

constexpr double kStamp = 1772434800.0;  // 2026-03-02T07:00:00Z

}  // namespace

TEST_CASE("render_plan_ics writes sleep, bright-light and light-avoidance events at the plan's times", "[api][ics]") {
  const Calendar cal = parse_ics(render_plan_ics(synthetic_plan(), "nurse-1", kStamp));
  CHECK(cal.properties.at("VERSION") == "2.0");
  CHECK(cal.properties.at("CALSCALE") == "GREGORIAN");
  CHECK(cal.properties.count("PRODID") == 1);
  struct Expected {
    std::string start, end, summary;
  };
  // Bright light: 150 lux around the 09:00 sleep, then 75 + 150 lux merged (mean (2*75 + 6*150)/8 = 131);
  // dark: 0 lux while awake, not in the 23:00 shift, around the nap.
  const std::vector<Expected> expected = {
      {"20260302T070000Z", "20260302T080000Z", "Bright light (150 lux)"},
      {"20260302T080000Z", "20260302T090000Z", "Sleep"},
      {"20260302T090000Z", "20260302T110000Z", "Bright light (150 lux)"},
      {"20260302T110000Z", "20260302T200000Z", "Avoid light: dim light / blue-blocking glasses"},
      {"20260302T200000Z", "20260302T213000Z", "Nap"},
      {"20260302T213000Z", "20260302T220000Z", "Avoid light: dim light / blue-blocking glasses"},
      {"20260302T220000Z", "20260303T060000Z", "Bright light (131 lux)"},
      {"20260303T060000Z", "20260303T110000Z", "Sleep"},
  };
  REQUIRE(cal.events.size() == expected.size());
  std::set<std::string> uids;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const Properties& e = cal.events[i];
    INFO(i);
    CHECK(e.at("DTSTART") == expected[i].start);
    CHECK(e.at("DTEND") == expected[i].end);
    CHECK(unescape_text(e.at("SUMMARY")) == expected[i].summary);
    CHECK(e.at("DTSTAMP") == "20260302T070000Z");
    CHECK(e.at("UID").ends_with("@vigil"));
    uids.insert(e.at("UID"));
  }
  CHECK(uids.size() == expected.size());
  CHECK(unescape_text(cal.events[1].at("DESCRIPTION")).find("edge of the comfortable window") != std::string::npos);
  // The same plan gives the same file; another worker id gives other UIDs.
  CHECK(render_plan_ics(synthetic_plan(), "nurse-1", kStamp) == render_plan_ics(synthetic_plan(), "nurse-1", kStamp));
  const Calendar other = parse_ics(render_plan_ics(synthetic_plan("nurse-2"), "nurse-2", kStamp));
  CHECK(other.events.front().at("UID") != cal.events.front().at("UID"));
  CHECK_THROWS_AS(render_plan_ics(synthetic_plan(), "nobody", kStamp), std::out_of_range);
  CHECK_THROWS_AS(render_plan_ics(json::object(), "nurse-1", kStamp), std::invalid_argument);
}

TEST_CASE("render_plan_ics escapes TEXT and folds long lines", "[api][ics]") {
  const std::string id = "ward 7, bed 3; night\\day\nsecond line " + std::string(80, 'x');
  const std::string ics = render_plan_ics(synthetic_plan(id), id, kStamp);
  CHECK(ics.find("\r\n ") != std::string::npos);  // something was folded
  const Calendar cal = parse_ics(ics);
  CHECK(unescape_text(cal.properties.at("X-WR-CALNAME")) == "vigil plan: " + id);
  CHECK(cal.properties.at("X-WR-CALNAME").find("7\\, bed 3\\; night\\\\day\\nsecond") != std::string::npos);
  CHECK(unescape_text(cal.events[1].at("DESCRIPTION")).find(id) != std::string::npos);

  CHECK(ics_escape_text("a\\b;c,d\ne\r") == "a\\\\b\\;c\\,d\\ne");
  CHECK(ics_fold_line("SHORT:x") == "SHORT:x\r\n");
  // Multi-octet UTF-8 is never split: every physical line is at most 75 octets and none starts
  // (after the folding space) with a continuation byte.
  std::string line = "SUMMARY:";
  for (int i = 0; i < 100; ++i) line += "\xC3\xA9";  // é
  const std::string folded = ics_fold_line(line);
  std::size_t pos = 0;
  std::string rejoined;
  while (pos < folded.size()) {
    const std::size_t end = folded.find("\r\n", pos);
    std::string physical = folded.substr(pos, end - pos);
    CHECK(physical.size() <= 75);
    if (pos > 0) {
      REQUIRE(physical[0] == ' ');
      physical.erase(0, 1);
      CHECK((static_cast<unsigned char>(physical[0]) & 0xC0) != 0x80);
    }
    rejoined += physical;
    pos = end + 2;
  }
  CHECK(rejoined == line);
}

TEST_CASE("render_plan_ics of a real plan: every event matches the plan", "[api][ics]") {
  std::ifstream in(std::filesystem::path(VIGIL_SOURCE_DIR) / "examples" / "optimize-three-nights.json");
  const json plan = vigil::api::run_optimization(json::parse(in));
  const json& w = plan["workers"][0];
  const Calendar cal = parse_ics(render_plan_ics(plan, w["id"], kStamp));
  const auto seconds = [](const std::string& basic) {
    // 20260302T070000Z -> ISO, then Unix seconds.
    const std::string iso = basic.substr(0, 4) + "-" + basic.substr(4, 2) + "-" + basic.substr(6, 2) + "T" +
                            basic.substr(9, 2) + ":" + basic.substr(11, 2) + ":" + basic.substr(13, 2) + "Z";
    return vigil::api::parse_iso_time(iso).unix_seconds;
  };
  const auto t = [](const json& iso) { return vigil::api::parse_iso_time(iso.get<std::string>()).unix_seconds; };
  const auto lux_at = [&](double s) {
    for (const json& l : w["light"])
      if (t(l["start"]) <= s && s < t(l["end"])) return l["lux"].get<double>();
    return -1.0;
  };
  const auto inside = [&](const json& list, double s) {
    for (const json& e : list)
      if (t(e["start"]) <= s && s < t(e["end"])) return true;
    return false;
  };
  std::size_t sleep_events = 0, bright = 0, dark = 0;
  for (const Properties& e : cal.events) {
    const std::string summary = unescape_text(e.at("SUMMARY"));
    const double a = seconds(e.at("DTSTART")), b = seconds(e.at("DTEND"));
    REQUIRE(b > a);
    if (summary == "Sleep" || summary == "Nap") {
      const json& episode = w["sleep_episodes"][sleep_events++];
      CHECK(e.at("DTSTART") == utc(episode["start"]));
      CHECK(e.at("DTEND") == utc(episode["end"]));
      CHECK(summary == (episode["kind"] == "nap" ? "Nap" : "Sleep"));
      continue;
    }
    // Light events: every minute inside holds the event's condition, and the block is maximal
    // (the minute before and after does not, or is asleep / in a shift / outside the window).
    const bool is_bright = summary.starts_with("Bright light (");
    const bool is_dark = summary == "Avoid light: dim light / blue-blocking glasses";
    REQUIRE((is_bright || is_dark));
    const auto holds = [&](double s) {
      if (inside(w["sleep_episodes"], s)) return false;
      const double lux = lux_at(s);
      return is_bright ? lux >= 75.0 : (lux == 0.0 && !inside(w["shifts"], s));
    };
    for (double s = a + 30; s < b; s += 60) CHECK(holds(s));
    CHECK_FALSE(holds(a - 30));
    CHECK_FALSE(holds(b + 30));
    CHECK(b - a >= 300);
    (is_bright ? bright : dark)++;
  }
  CHECK(sleep_events == w["sleep_episodes"].size());
  CHECK(bright > 0);
  CHECK(dark > 0);
}
