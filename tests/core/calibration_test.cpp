#include <catch2/catch.hpp>

#include "core/calibration.h"

using vigil::calibrate;
using vigil::Observation;

TEST_CASE("calibration recovers an exact linear map", "[calibration]") {
  std::vector<double> a = {-1.0, 0.0, 0.5, 1.2, 2.0};
  std::vector<Observation> obs;
  for (size_t i = 0; i < a.size(); ++i) obs.push_back({double(i), 9.5 * a[i] + 55.0, 2.0});
  const auto c = calibrate(a, obs);
  REQUIRE(c.ok);
  CHECK(c.theta1 == Approx(9.5));
  CHECK(c.theta2 == Approx(55.0));
  CHECK(c.nmse == Approx(0.0).margin(1e-18));
  CHECK(c.n == 5);
}

TEST_CASE("NMSE is the paper's weighted sum of squares", "[calibration]") {
  // Three points, unequal SDs: compare with the closed-form weighted least squares.
  std::vector<double> a = {0.0, 1.0, 2.0};
  std::vector<Observation> obs = {{0, 1.0, 1.0}, {1, 2.0, 2.0}, {2, 5.0, 0.5}};
  const auto c = calibrate(a, obs);
  REQUIRE(c.ok);
  double sw = 0, swx = 0, swy = 0, swxx = 0, swxy = 0;
  for (int i = 0; i < 3; ++i) {
    const double w = 1.0 / (obs[i].sd * obs[i].sd);
    sw += w, swx += w * a[i], swy += w * obs[i].value, swxx += w * a[i] * a[i];
    swxy += w * a[i] * obs[i].value;
  }
  const double t1 = (sw * swxy - swx * swy) / (sw * swxx - swx * swx);
  const double t2 = (swy - t1 * swx) / sw;
  double nmse = 0;
  for (int i = 0; i < 3; ++i) {
    const double r = obs[i].value - (t1 * a[i] + t2);
    nmse += r * r / (obs[i].sd * obs[i].sd);
  }
  CHECK(c.theta1 == Approx(t1));
  CHECK(c.theta2 == Approx(t2));
  CHECK(c.nmse == Approx(nmse));
  CHECK(c.nmse > 0.1);
}

TEST_CASE("calibration refuses an undetermined fit", "[calibration]") {
  CHECK_FALSE(calibrate({1.0}, {{0, 1.0, 1.0}}).ok);
  CHECK_FALSE(calibrate({1.0, 1.0, 1.0}, {{0, 1, 1}, {1, 2, 1}, {2, 3, 1}}).ok);
}
