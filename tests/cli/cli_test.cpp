// Runs the real `vigil` binary, as a user would, and checks exit codes and the problem documents
// it prints on stderr.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "tests/support/shell_run.h"

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

struct Run {
  int exit_code = -1;
  std::string out, err;
};

using vigil::test::slurp;

// A scratch directory per test case, removed afterwards.
class Scratch {
 public:
  Scratch()
      : dir_(fs::temp_directory_path() /
             ("vigil-cli-" + std::to_string(::getpid()) + "-" + std::to_string(counter_++))) {
    fs::create_directories(dir_);
  }
  ~Scratch() { fs::remove_all(dir_); }
  fs::path write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }
  // Runs `vigil <args>` through the shell, after the shell's variable assignments `env` if any, with
  // stdout and stderr captured in files.
  Run vigil(const std::string& args, const std::string& env = "") const {
    const std::string cmd = env + (env.empty() ? "'" : " '") + VIGIL_BINARY + "' " + args + " >'" +
                            (dir_ / "out").string() + "' 2>'" + (dir_ / "err").string() + "'";
    const int status = std::system(cmd.c_str());
    Run r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(dir_ / "out");
    r.err = slurp(dir_ / "err");
    return r;
  }

 private:
  static inline int counter_ = 0;
  fs::path dir_;
};

// Appends rather than `"'" + s + "'"`, which trips GCC 12's false -Wrestrict warning.
std::string quoted(const fs::path& p) {
  std::string q = "'";
  q += p.string();
  q += '\'';
  return q;
}

const char* kValidSmall = R"({"start": "2026-03-02T00:00:00+01:00", "end": "2026-03-02T12:00:00+01:00",
  "step_minutes": 60, "sleep": [{"start": "2026-03-02T00:00:00+01:00", "end": "2026-03-02T07:00:00+01:00"}]})";

}  // namespace

TEST_CASE("vigil simulate: malformed JSON exits 2 with a malformed-json problem", "[cli]") {
  Scratch s;
  const Run r = s.vigil("simulate " + quoted(s.write("bad.json", R"({"start": "2026-03-02T00:00:00Z",)")));
  CHECK(r.exit_code == 2);
  CHECK(r.out.empty());
  const json p = json::parse(r.err);
  CHECK(p["type"] == "https://vigil.dev/problems/malformed-json");
  CHECK(p["status"] == 400);
  CHECK(p["errors"][0]["pointer"] == "");

  const Run huge = s.vigil("simulate " + quoted(s.write("huge.json", R"({"tau_hours": 1e999})")));
  CHECK(huge.exit_code == 2);
  CHECK(json::parse(huge.err)["type"] == "https://vigil.dev/problems/malformed-json");
}

TEST_CASE("vigil simulate: a missing field exits 2 naming it", "[cli]") {
  Scratch s;
  const Run r = s.vigil("simulate " + quoted(s.write("req.json", R"({"end": "2026-03-02T12:00:00+01:00"})")));
  CHECK(r.exit_code == 2);
  const json p = json::parse(r.err);
  CHECK(p["type"] == "https://vigil.dev/problems/invalid-request");
  CHECK(p["status"] == 422);
  REQUIRE(p["errors"].size() == 1);
  CHECK(p["errors"][0]["pointer"] == "/start");
}

TEST_CASE("vigil simulate: end before start exits 2 naming /end, read from stdin", "[cli]") {
  Scratch s;
  const fs::path req =
      s.write("req.json", R"({"start": "2026-03-02T12:00:00+01:00", "end": "2026-03-02T11:00:00+01:00"})");
  const Run r = s.vigil("simulate - < " + quoted(req));
  CHECK(r.exit_code == 2);
  CHECK(json::parse(r.err)["errors"][0]["pointer"] == "/end");
}

TEST_CASE("vigil simulate: an unreadable file exits 2 naming the file", "[cli]") {
  Scratch s;
  const Run r = s.vigil("simulate /nonexistent/vigil-request.json");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("/nonexistent/vigil-request.json"));
}

TEST_CASE("vigil simulate: a valid request exits 0 with the result on stdout", "[cli]") {
  Scratch s;
  const Run r = s.vigil("simulate --pretty " + quoted(s.write("req.json", kValidSmall)));
  CHECK(r.exit_code == 0);
  CHECK(r.err.empty());
  CHECK_THAT(r.out, Catch::Contains("\n  \"model\": \"hybrid_pr\""));  // --pretty indents
  const json out = json::parse(r.out);
  CHECK(out["start"] == "2026-03-02T00:00:00+01:00");
  CHECK(out["trace"]["alertness"].size() == 13);
  CHECK(out["trace"]["asleep"][0] == 1);
  CHECK(out["trace"]["asleep"][8] == 0);
}

TEST_CASE("vigil simulate: the shipped examples run", "[cli]") {
  Scratch s;
  for (const char* name : {"simulate-night-shifts.json", "simulate-schedule.json"}) {
    const Run r = s.vigil("simulate " + quoted(fs::path(VIGIL_SOURCE_DIR) / "examples" / name));
    INFO(name << ": " << r.err);
    CHECK(r.exit_code == 0);
    const json out = json::parse(r.out);
    CHECK(out["summary"]["shift_hours"] == 24.0);
    CHECK(out["sleep_episodes"].size() > 0);
  }
}

TEST_CASE("vigil --version and a missing subcommand", "[cli]") {
  Scratch s;
  const Run v = s.vigil("--version");
  CHECK(v.exit_code == 0);
  CHECK_THAT(v.out, Catch::StartsWith("vigil "));
  CHECK(s.vigil("").exit_code != 0);
}

namespace {

const fs::path kOptimizeExample = fs::path(VIGIL_SOURCE_DIR) / "examples" / "optimize-three-nights.json";

// A plan request whose worker's second shift overlaps the first.
const char* kOverlappingShifts = R"({
  "horizon": {"start": "2026-03-02T08:00:00+01:00", "end": "2026-03-05T07:00:00+01:00"},
  "workers": [{"id": "w1", "shifts": [{"start": "2026-03-02T23:00:00+01:00", "end": "2026-03-03T07:00:00+01:00"},
                                       {"start": "2026-03-03T06:00:00+01:00", "end": "2026-03-03T09:00:00+01:00"}]}]})";

}  // namespace

TEST_CASE("vigil optimize: an invalid plan request exits 2 with the problem on stderr", "[cli]") {
  Scratch s;
  const Run r = s.vigil("optimize " + quoted(s.write("req.json", kOverlappingShifts)));
  CHECK(r.exit_code == 2);
  CHECK(r.out.empty());
  const json p = json::parse(r.err);
  CHECK(p["type"] == "https://vigil.dev/problems/invalid-request");
  CHECK(p["status"] == 422);
  REQUIRE(p["errors"].size() == 1);
  CHECK(p["errors"][0]["pointer"] == "/workers/0/shifts/1");
  CHECK(p["errors"][0]["detail"] == "overlaps /workers/0/shifts/0");

  const json bad = {{"horizon", {{"start", "2026-03-02T08:00:00+01:00"}, {"end", "2026-03-02T07:00:00+01:00"}}},
                    {"method", "newton"},
                    {"light", {{"max_lux", -1}}},
                    {"workers", json::array()}};
  const Run many = s.vigil("optimize - < " + quoted(s.write("bad.json", bad.dump())));
  CHECK(many.exit_code == 2);
  const json problem = json::parse(many.err);
  std::vector<std::string> pointers;
  for (const json& e : problem["errors"]) pointers.push_back(e["pointer"]);
  CHECK(pointers == std::vector<std::string>{"/method", "/horizon/end", "/light/max_lux", "/workers"});

  const Run malformed = s.vigil("optimize " + quoted(s.write("m.json", "{\"workers\": [")));
  CHECK(malformed.exit_code == 2);
  CHECK(json::parse(malformed.err)["type"] == "https://vigil.dev/problems/malformed-json");
  CHECK(s.vigil("optimize /nonexistent/plan.json").exit_code == 2);
}

TEST_CASE("vigil optimize: the example's plan, fed back into vigil simulate, reproduces its trace", "[cli]") {
  Scratch s;
  const Run r = s.vigil("optimize --pretty " + quoted(kOptimizeExample));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.empty());
  CHECK_THAT(r.out, Catch::Contains("\n  \"workers\": ["));  // --pretty indents
  const json plan = json::parse(r.out);
  const json request = json::parse(slurp(kOptimizeExample));
  const json& w = plan["workers"][0];
  CHECK(w["improvement"]["vs_spontaneous"].get<double>() >= -1e-6);

  json sleep = json::array();
  for (const json& e : w["sleep_episodes"]) sleep.push_back({{"start", e["start"]}, {"end", e["end"]}});
  const json& worker = request["workers"][0];
  const json sim_request = {{"start", plan["window"]["start"]},
                            {"end", plan["window"]["end"]},
                            {"shifts", worker["shifts"]},
                            {"habitual_light", worker["habitual_light"]},
                            {"tau_hours", worker["tau_hours"]},
                            {"light", w["light"]},
                            {"sleep", sleep},
                            {"step_minutes", request["step_minutes"]}};
  const Run sim = s.vigil("simulate - < " + quoted(s.write("sim.json", sim_request.dump())));
  INFO(sim.err);
  REQUIRE(sim.exit_code == 0);
  const json simulated = json::parse(sim.out);
  for (const auto& [key, values] : simulated["trace"].items()) {
    INFO("trace." << key);
    CHECK(w["trace"][key] == values);
  }
  for (const char* key : {"cumulative_alertness", "shift_alertness", "mean_alertness_on_shift"}) {
    INFO(key);
    CHECK(w["summary"][key].get<double>() ==
          Approx(simulated["summary"][key].get<double>()).epsilon(1e-6).margin(2e-6));
  }
}

TEST_CASE("vigil serve: the command line and the environment reach the serve configuration", "[cli]") {
  Scratch s;
  const Run help = s.vigil("serve --help");
  CHECK(help.exit_code == 0);
  CHECK_THAT(help.out, Catch::StartsWith("Serve the API over HTTP/1.1"));
  CHECK_THAT(help.out, Catch::Contains("--request-threads INT:INT in [1 - 1024] (Env:VIGIL_REQUEST_THREADS)"));

  const Run bad_flag = s.vigil("serve --memory --port 70000");
  CHECK(bad_flag.exit_code == 105);
  CHECK(bad_flag.err == "--port: Value 70000 not in range 0 to 65535\nRun with --help for more information.\n");

  const Run bad_variable = s.vigil("serve --memory --port 0 --workers 2 </dev/null", "VIGIL_SIMULATION_THREADS=0");
  CHECK(bad_variable.exit_code == 105);
  CHECK(bad_variable.err ==
        "VIGIL_SIMULATION_THREADS: Value 0 not in range 1 to 1024\nRun with --help for more information.\n");

  const Run unexpected = s.vigil("serve --memory extra");
  CHECK(unexpected.exit_code == 109);
  CHECK_THAT(unexpected.err, Catch::StartsWith("The following argument was not expected: extra\n"));
}

TEST_CASE("vigil simulate --history and vigil optimize --history read a wearable export", "[cli][export]") {
  Scratch s;
  // An Actiware-shaped export: 48 hourly epochs on the watch's +01:00 clock, asleep 23:00-07:00.
  std::string csv = "\"Line\",\"Date\",\"Time\",\"Activity\",\"White Light\",\"Sleep/Wake\"\r\n";
  for (int i = 0; i < 48; ++i) {
    const int hour = (8 + i) % 24, day = 2 + (8 + i) / 24;
    const bool asleep = hour >= 23 || hour < 7;
    // Appended piece by piece (GCC 12's false -Wrestrict, as above).
    csv += '"';
    csv += std::to_string(i + 1);
    csv += "\",\"3/";
    csv += std::to_string(day);
    csv += "/2026\",\"";
    csv += std::to_string(hour % 12 == 0 ? 12 : hour % 12);
    csv += hour < 12 ? ":00:00 AM\",\"" : ":00:00 PM\",\"";
    csv += asleep ? "1\",\"0\",\"0\"\r\n" : "250\",\"200\",\"1\"\r\n";
  }
  const fs::path file = s.write("actiwatch.csv", csv);
  const fs::path request =
      s.write("req.json", R"({"start": "2026-03-04T08:00:00+01:00", "end": "2026-03-05T08:00:00+01:00"})");
  Run r = s.vigil("simulate " + quoted(request) + " --history " + quoted(file) + " --device-clock +01:00");
  REQUIRE(r.exit_code == 0);
  json out = json::parse(r.out);
  CHECK(out["initial_state"]["source"] == "history");
  CHECK(out["history_import"]["format"] == "actiware");
  CHECK(out["history_sleep_episodes"].size() == 2);
  CHECK(out["history_markers"]["cbt_min"].size() == 2);

  r = s.vigil("simulate " + quoted(request) + " --history /nonexistent/export.csv");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("/nonexistent/export.csv"));

  const fs::path plan =
      s.write("plan.json", R"({"horizon": {"start": "2026-03-04T08:00:00+01:00", "end": "2026-03-05T08:00:00+01:00"},
    "workers": [{"id": "w1", "shifts": [{"start": "2026-03-04T09:00:00+01:00", "end": "2026-03-04T17:00:00+01:00"}]}]})");
  r = s.vigil("optimize " + quoted(plan) + " --history nobody=" + quoted(file));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("has no worker \\\"nobody\\\""));
}

TEST_CASE("vigil assess: the shipped example ranks its alternatives as the HTTP API does", "[cli][assessment]") {
  Scratch s;
  Run r = s.vigil("assess " + quoted(fs::path(VIGIL_SOURCE_DIR) / "examples" / "assess-two-rosters.json"));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const json out = json::parse(r.out);
  CHECK(out["kind"] == "assessment");
  REQUIRE(out["ranking"].size() == 2);
  CHECK(out["ranking"][0]["name"] == "B-two-and-two");  // docs/api.md, "Assessments"
  CHECK(out["ranking"][0]["minutes_kss_7_or_more"] == 1820.0);
  CHECK(out["ranking"][1]["minutes_kss_7_or_more"] == 1860.0);
  const fs::path bad = s.write("bad.json", R"({"horizon": {"start": "2026-03-02T00:00:00+01:00",
    "end": "2026-03-03T00:00:00+01:00"}, "workers": [{"id": "a"}], "traces": 1})");
  r = s.vigil("assess " + quoted(bad));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("/traces"));
}
