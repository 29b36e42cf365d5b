#include <cmath>

#include <catch2/catch.hpp>

#include "api/simulation_request.h"
#include "api/simulation_response.h"

using nlohmann::json;

namespace {

vigil::api::SimulationRequest request() {
  return vigil::api::parse_simulation_request({{"model", "hybrid_pr"},
                                               {"start", "2026-03-02T23:00:00+01:00"},
                                               {"end", "2026-03-03T00:00:00+01:00"},
                                               {"step_minutes", 30}});
}

// A hand-made result of three samples, so that rendering is tested apart from the models.
vigil::SimulationResult result() {
  vigil::SimulationResult r;
  r.model = vigil::ModelKind::kHybridPr;
  r.trace.t = {0.0, 0.5, 1.0};
  r.trace.alertness = {1.23456789, -0.0000001, 2.0};
  r.trace.asleep = {0, 1, 0};
  r.trace.light_lux = {150.123456789, 0.0, 0.0};
  r.trace.vas = {60.0, NAN, 70.0};
  r.sleep_episodes = {{0.25, 0.75 + 0.4 / 3600.0}};
  r.summary.cumulative_alertness = 1.5;
  r.summary.mean_alertness_on_shift = NAN;
  r.summary.min_alertness_on_shift = NAN;
  r.summary.sleep_episodes = 1;
  r.summary.model_steps = 60;
  r.summary.rhs_evaluations = 240;
  r.entrainment = {12, 1e-9, true};
  return r;
}

}  // namespace

TEST_CASE("the response writes times in the start's offset", "[api][response]") {
  const json out = vigil::api::render_simulation_response(request(), result(), std::nullopt);
  CHECK(out["model"] == "hybrid_pr");
  CHECK(out["start"] == "2026-03-02T23:00:00+01:00");
  CHECK(out["end"] == "2026-03-03T00:00:00+01:00");
  CHECK(out["step_minutes"] == 30.0);
  REQUIRE(out["sleep_episodes"].size() == 1);
  CHECK(out["sleep_episodes"][0]["start"] == "2026-03-02T23:15:00+01:00");
  CHECK(out["sleep_episodes"][0]["end"] == "2026-03-02T23:45:00+01:00");  // rounded to the second
}

TEST_CASE("the trace holds only the model's quantities, rounded, NaN as null", "[api][response]") {
  const json trace = vigil::api::render_simulation_response(request(), result(), std::nullopt)["trace"];
  CHECK(trace.size() == 4);  // alertness, asleep, light_lux, vas; empty vectors are left out
  CHECK_FALSE(trace.contains("W"));
  CHECK_FALSE(trace.contains("t"));
  CHECK(trace["alertness"][0].get<double>() == 1.234568);
  CHECK(trace["alertness"][1].dump() == "0.0");  // no "-0.0"
  CHECK(trace["asleep"] == json({0, 1, 0}));
  CHECK(trace["light_lux"][0].get<double>() == 150.123456789);
  CHECK(trace["vas"][1].is_null());
  CHECK(trace["vas"][2] == 70.0);
}

TEST_CASE("summary, entrainment and calibration", "[api][response]") {
  const json without = vigil::api::render_simulation_response(request(), result(), std::nullopt);
  CHECK_FALSE(without.contains("calibration"));
  CHECK(without["summary"]["mean_alertness_on_shift"].is_null());
  CHECK(without["summary"]["min_alertness_on_shift"].is_null());
  CHECK(without["summary"]["cumulative_alertness"] == 1.5);
  CHECK(without["summary"]["rhs_evaluations"] == 240);
  CHECK(without["entrainment"] == json({{"days", 12}, {"residual", 1e-9}, {"converged", true}}));
  CHECK_THAT(without["predictions_note"].get<std::string>(), Catch::Contains("clamped"));

  vigil::Calibration c;
  c.ok = true;
  c.theta1 = 9.5;
  c.theta2 = 55.0;
  c.nmse = 3.25;
  c.n = 4;
  const json with = vigil::api::render_simulation_response(request(), result(), c);
  CHECK(with["calibration"] == json({{"theta1", 9.5}, {"theta2", 55.0}, {"nmse", 3.25}, {"n", 4}}));
}
