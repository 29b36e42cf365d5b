// `vigil risk-view` through the real binary: the heat map of an assessment document, its CSV with
// --csv, and exit status 2 with a message for a plan without per-shift risk and for non-JSON.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "tests/support/shell_run.h"
#include "tests/support/temp_dir.h"
#include "tests/support/xml_check.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using vigil::test::run_shell;
using vigil::test::slurp;

}  // namespace

TEST_CASE("vigil risk-view prints the heat map, or the CSV, of a risk document", "[cli][risk_views]") {
  const vigil::test::TempDir scratch("vigil-risk-view-");
  const fs::path& dir = scratch.path;
  const json shift = {{"index", 0},
                      {"start", "2026-03-02T23:00:00+01:00"},
                      {"end", "2026-03-03T07:00:00+01:00"},
                      {"kind", "night"},
                      {"kss_mean", 7.0},
                      {"kss_peak", 8.4},
                      {"minutes_kss_7_or_more", 200},
                      {"expected_lapses", 3.2},
                      {"alertness_min", -1.1},
                      {"risk", "high"}};
  const json doc = {{"kind", "assessment"}, {"workers", {{{"id", "w1"}, {"shifts", {shift}}}}}};
  std::ofstream(dir / "assessment.json") << doc.dump();
  const std::string binary = std::string("'") + VIGIL_BINARY + "' risk-view ";

  REQUIRE(run_shell(binary + "'" + (dir / "assessment.json").string() + "' > '" + (dir / "out.svg").string() + "'") ==
          0);
  const auto svg = vigil::test::parse_xml(slurp(dir / "out.svg"));
  int cells = 0;
  for (const auto& e : svg) cells += e.has_class("cell") && e.has_class("risk-high");
  CHECK(cells == 1);

  REQUIRE(run_shell(binary + "--csv < '" + (dir / "assessment.json").string() + "' > '" + (dir / "out.csv").string() +
                    "'") == 0);
  CHECK(slurp(dir / "out.csv") ==
        "worker,timezone,shift_index,date,start,end,kind,kss_mean,kss_peak,minutes_kss_7_or_more,expected_lapses,"
        "alertness_min,risk\r\nw1,,0,2026-03-02,2026-03-02T23:00:00+01:00,2026-03-03T07:00:00+01:00,night,7.00,8.40,"
        "200.0,3.20,-1.100,high\r\n");

  // A plan without per-shift risk, and a file that is not JSON: exit 2, said on stderr.
  std::ofstream(dir / "plan.json") << json{{"workers", {{{"id", "w1"}, {"shifts", json::array()}}}}}.dump();
  CHECK(run_shell(binary + "'" + (dir / "plan.json").string() + "' > /dev/null 2> '" + (dir / "err.txt").string() +
                  "'") == 2);
  CHECK(slurp(dir / "err.txt").find("no per-shift risk") != std::string::npos);
  std::ofstream(dir / "bad.json") << "not json";
  CHECK(run_shell(binary + "'" + (dir / "bad.json").string() + "' > /dev/null 2> /dev/null") == 2);
}
