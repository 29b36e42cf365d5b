// VAS (0-100) and SSS (1-7) predictions in every result: simulation traces, plan traces and the
// spontaneous baseline's trace, labeled as model predictions; plan summaries carry their means on shift.
#include <filesystem>
#include <fstream>
#include <string>

#include <catch2/catch.hpp>

#include "api/iso_time.h"
#include "api/optimize.h"
#include "api/simulate.h"

using nlohmann::json;

namespace {

void check_scales(const json& trace) {
  REQUIRE(trace.contains("vas"));
  REQUIRE(trace.contains("sss"));
  REQUIRE(trace.contains("asleep"));
  const std::size_t n = trace["alertness"].size();
  REQUIRE(trace["vas"].size() == n);
  REQUIRE(trace["sss"].size() == n);
  for (std::size_t i = 0; i < n; ++i) {
    const bool asleep = trace["asleep"][i] == 1;
    CHECK(trace["vas"][i].is_null() == asleep);
    CHECK(trace["sss"][i].is_null() == asleep);
    if (asleep) continue;
    CHECK(trace["vas"][i].get<double>() >= 0.0);
    CHECK(trace["vas"][i].get<double>() <= 100.0);
    CHECK(trace["sss"][i].get<double>() >= 1.0);
    CHECK(trace["sss"][i].get<double>() <= 7.0);
  }
}

}  // namespace

TEST_CASE("simulation results carry VAS and SSS, labeled as model predictions", "[api][predictions]") {
  for (const char* model : {"hybrid_pr", "full_pr", "three_process"}) {
    INFO(model);
    const json result = vigil::api::run_simulation(
        {{"model", model}, {"start", "2026-03-02T06:00:00+00:00"}, {"end", "2026-03-03T06:00:00+00:00"}});
    check_scales(result["trace"]);
    CHECK_THAT(result["predictions_note"].get<std::string>(), Catch::Contains("model predictions"));
  }
}

TEST_CASE("plans carry VAS and SSS in their traces and their means on shift in the summaries", "[api][predictions]") {
  std::ifstream in(std::filesystem::path(VIGIL_SOURCE_DIR) / "examples" / "optimize-three-nights.json");
  const json plan = vigil::api::run_optimization(json::parse(in));
  const json& w = plan["workers"][0];
  check_scales(w["trace"]);
  const json& baseline = w["baselines"]["spontaneous"];
  check_scales(baseline["trace"]);
  CHECK(baseline["trace"]["alertness"].size() == w["trace"]["alertness"].size());
  CHECK_THAT(w["predictions_note"].get<std::string>(), Catch::Contains("model predictions"));

  // The summary's mean is the mean of the trace's samples inside the shifts.
  const auto mean_on_shift = [&](const json& trace, const char* key) {
    const double start = vigil::api::parse_iso_time(trace["start"].get<std::string>()).unix_seconds;
    const double step = trace["step_minutes"].get<double>() * 60.0;
    double sum = 0;
    int n = 0;
    for (std::size_t i = 0; i < trace[key].size(); ++i) {
      const double t = start + static_cast<double>(i) * step;
      for (const json& s : w["shifts"])
        if (vigil::api::parse_iso_time(s["start"].get<std::string>()).unix_seconds <= t &&
            t < vigil::api::parse_iso_time(s["end"].get<std::string>()).unix_seconds) {
          sum += trace[key][i].get<double>();
          ++n;
        }
    }
    return sum / n;
  };
  CHECK(w["summary"]["mean_vas_on_shift"].get<double>() == Approx(mean_on_shift(w["trace"], "vas")).margin(1e-6));
  CHECK(w["summary"]["mean_sss_on_shift"].get<double>() == Approx(mean_on_shift(w["trace"], "sss")).margin(1e-6));
  CHECK(baseline["summary"]["mean_vas_on_shift"].get<double>() ==
        Approx(mean_on_shift(baseline["trace"], "vas")).margin(1e-6));
  // The optimized plan is more alert on shift than the spontaneous baseline, on the VAS scale too.
  CHECK(w["summary"]["mean_vas_on_shift"].get<double>() > baseline["summary"]["mean_vas_on_shift"].get<double>());
}
