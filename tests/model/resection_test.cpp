// The resection (model/resection.h): its Jacobian against numeric differences, exact recovery from noiseless
// synthetic data in both faces with collimation and index error, data snooping of one gross error, the
// singular geometries and the χ² quantiles.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tsattitude/model/resection.h"

namespace tsattitude::model {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kArcsec = kPi / 180 / 3600;

struct Truth {
  Eigen::Vector4d station{1000.0, 2000.0, 50.0, 0.7};  // N, E, H, azimuth of Hz = 0
  double instrument_height_m = 0.2;
  double collimation_rad = 8 * kArcsec;
  double index_rad = -5 * kArcsec;
};

ControlPoints somePoints() {
  return {{"A", {1100.0, 2010.0, 52.0, 0.1}},
          {"B", {950.0, 1900.0, 49.0, 0.0}},
          {"C", {1020.0, 2090.0, 51.5, 0.05}},
          {"D", {880.0, 2050.0, 48.0, 0.0}},
          {"E", {1060.0, 1950.0, 50.5, 0.0}}};
}

// Both faces of each point as the instrument reads them: face 1 Hz + c/sin V, V + i; face 2 Hz + 180° − c/sin V,
// 360° − V + i.
std::vector<FaceObservation> observe(const ControlPoints& control, const Truth& t, bool two_faces = true) {
  std::vector<FaceObservation> rows;
  for (const auto& [name, c] : control) {
    const auto p = predictObservation(t.station, t.instrument_height_m, c);
    const double hz = p.hz_v_d[0], v = p.hz_v_d[1], d = p.hz_v_d[2];
    const double dc = t.collimation_rad / std::sin(v);
    rows.push_back({name, 1, std::fmod(hz + dc + 2 * kPi, 2 * kPi), v + t.index_rad, d, true});
    if (two_faces) rows.push_back({name, 2, std::fmod(hz + kPi - dc + 2 * kPi, 2 * kPi), 2 * kPi - v + t.index_rad, d, true});
  }
  return rows;
}

TEST(Resection, JacobianMatchesNumericDifferences) {
  const ControlPoint c{1100.0, 2010.0, 52.0, 0.1};
  const Eigen::Vector4d x(1000.0, 2000.0, 50.0, 0.7);
  const auto p = predictObservation(x, 0.2, c);
  for (int j = 0; j < 4; ++j) {
    const double h = j == 3 ? 1e-7 : 1e-5;
    Eigen::Vector4d xp = x, xm = x;
    xp[j] += h;
    xm[j] -= h;
    const Eigen::Vector3d numeric =
        (predictObservation(xp, 0.2, c).hz_v_d - predictObservation(xm, 0.2, c).hz_v_d) / (2 * h);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(p.jacobian(i, j), numeric[i], 1e-8) << "row " << i << " column " << j;
  }
}

TEST(Resection, RecoversTheTruthFromNoiselessTwoFaceObservations) {
  const Truth t;
  const auto control = somePoints();
  auto reduced = reduceFaces(observe(control, t));
  ASSERT_TRUE(reduced.ok()) << reduced.message();
  for (const auto& p : *reduced) {
    EXPECT_EQ(p.faces, 2);
    EXPECT_NEAR(p.collimation_rad, t.collimation_rad, 1e-12);
    EXPECT_NEAR(p.index_rad, t.index_rad, 1e-12);
  }
  ResectionOptions o;
  o.instrument_height_m = t.instrument_height_m;
  auto r = solveResection(control, *reduced, o);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_NEAR(r->north_m, t.station[0], 1e-8);
  EXPECT_NEAR(r->east_m, t.station[1], 1e-8);
  EXPECT_NEAR(r->height_m, t.station[2], 1e-8);
  EXPECT_NEAR(r->hz_zero_azimuth_rad, t.station[3], 1e-11);
  EXPECT_EQ(r->dof, 15 - 4);
  EXPECT_LT(r->sigma0, 1e-3);
  EXPECT_TRUE(r->rejected.empty());
  EXPECT_TRUE(r->one_face.empty());
  EXPECT_EQ(r->two_face_points, 5);
  EXPECT_NEAR(r->collimation_rad, t.collimation_rad, 1e-12);
  EXPECT_NEAR(r->index_rad, t.index_rad, 1e-12);
}

TEST(Resection, OneFaceIsReportedAndCarriesTheInstrumentErrors) {
  Truth t;
  t.collimation_rad = t.index_rad = 0;
  const auto control = somePoints();
  auto rows = observe(control, t, false);
  rows.front().face = 2;  // a face-2 reading reduces to face 1
  rows.front().hz_rad = std::fmod(rows.front().hz_rad + kPi, 2 * kPi);
  rows.front().v_rad = 2 * kPi - rows.front().v_rad;
  auto reduced = reduceFaces(rows);
  ASSERT_TRUE(reduced.ok()) << reduced.message();
  ResectionOptions o;
  o.instrument_height_m = t.instrument_height_m;
  auto r = solveResection(control, *reduced, o);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->one_face.size(), 5u);
  EXPECT_EQ(r->two_face_points, 0);
  EXPECT_NEAR(r->hz_zero_azimuth_rad, t.station[3], 1e-11);
}

TEST(Resection, TwoPointsWithDistancesSuffice) {
  const Truth t;
  ControlPoints control{{"A", {1100.0, 2010.0, 52.0, 0.1}}, {"B", {950.0, 1900.0, 49.0, 0.0}}};
  auto reduced = reduceFaces(observe(control, t));
  ASSERT_TRUE(reduced.ok());
  ResectionOptions o;
  o.instrument_height_m = t.instrument_height_m;
  auto r = solveResection(control, *reduced, o);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->dof, 2);
  EXPECT_NEAR(r->north_m, t.station[0], 1e-7);
  EXPECT_NEAR(r->east_m, t.station[1], 1e-7);
}

TEST(Resection, DirectionsAloneFromThreePoints) {
  const Truth t;
  const auto control = somePoints();
  auto rows = observe(control, t);
  for (auto& r : rows) r.has_distance = false;
  auto reduced = reduceFaces(rows);
  ASSERT_TRUE(reduced.ok());
  ResectionOptions o;
  o.instrument_height_m = t.instrument_height_m;
  auto r = solveResection(control, *reduced, o);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_NEAR(r->north_m, t.station[0], 1e-7);
  EXPECT_NEAR(r->east_m, t.station[1], 1e-7);
  EXPECT_NEAR(r->height_m, t.station[2], 1e-7);
}

TEST(Resection, DataSnoopingRejectsTheDisturbedPointOnly) {
  const Truth t;
  auto control = somePoints();
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 1);
  auto rows = observe(control, t);
  for (auto& r : rows) {
    r.hz_rad += kArcsec * n(rng);
    r.v_rad += kArcsec * n(rng);
    r.slope_distance_m += 0.001 * n(rng);
  }
  auto reduced = reduceFaces(rows);
  ASSERT_TRUE(reduced.ok());
  ControlPoints surveyed = control;
  surveyed["C"].east_m += 0.05;  // the mark moved 5 cm since it was surveyed
  ResectionOptions o;
  o.instrument_height_m = t.instrument_height_m;
  auto r = solveResection(surveyed, *reduced, o);
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_EQ(r->rejected.size(), 1u);
  EXPECT_EQ(r->rejected[0].point, "C");
  EXPECT_GT(r->rejected[0].w, 4);
  EXPECT_EQ(r->residuals.size(), 4u);
  EXPECT_NEAR(r->north_m, t.station[0], 3 * r->sigma_north_m + 1e-9);
  EXPECT_NEAR(r->east_m, t.station[1], 3 * r->sigma_east_m + 1e-9);
  EXPECT_NEAR(r->hz_zero_azimuth_rad, t.station[3], 3 * r->sigma_hz_zero_azimuth_rad);
}

TEST(Resection, AGrossErrorWithoutRedundancyToSpareIsNamedNotRejected) {
  const Truth t;
  ControlPoints control{{"A", {1100.0, 2010.0, 52.0, 0.1}}, {"B", {950.0, 1900.0, 49.0, 0.0}}};
  auto rows = observe(control, t);
  auto reduced = reduceFaces(rows);
  ASSERT_TRUE(reduced.ok());
  control["B"].height_m += 0.05;
  ResectionOptions o;
  o.instrument_height_m = t.instrument_height_m;
  auto r = solveResection(control, *reduced, o);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_TRUE(r->rejected.empty());
  EXPECT_FALSE(r->suspect.empty());
  EXPECT_GT(r->suspect_w, 4);
  EXPECT_FALSE(r->chi2_passed);
}

TEST(Resection, SingularGeometriesAreClearErrors) {
  const Truth t;
  const auto control = somePoints();
  ResectionOptions o;
  o.instrument_height_m = t.instrument_height_m;
  auto all = reduceFaces(observe(control, t));
  ASSERT_TRUE(all.ok());
  std::vector<PointObservation> one(all->begin(), all->begin() + 1);
  auto r1 = solveResection(control, one, o);
  ASSERT_FALSE(r1.ok());
  EXPECT_NE(r1.message().find("at least two control points"), std::string::npos) << r1.message();

  std::vector<PointObservation> two(all->begin(), all->begin() + 2);
  for (auto& p : two) p.has_distance = false;
  auto r2 = solveResection(control, two, o);
  ASSERT_FALSE(r2.ok());
  EXPECT_NE(r2.message().find("without distances"), std::string::npos) << r2.message();

  // Three points on one line through the station, directions only.
  ControlPoints line{{"P", {1100.0, 2100.0, 50.0, 0}}, {"Q", {1200.0, 2200.0, 51.0, 0}}, {"R", {900.0, 1900.0, 49.0, 0}}};
  auto rows = observe(line, t);
  for (auto& r : rows) r.has_distance = false;
  auto in_line = reduceFaces(rows);
  ASSERT_TRUE(in_line.ok());
  auto r3 = solveResection(line, *in_line, o);
  ASSERT_FALSE(r3.ok());
  EXPECT_NE(r3.message().find("one line with the station"), std::string::npos) << r3.message();

  std::vector<PointObservation> unknown = *all;
  unknown[0].point = "Z";
  auto r4 = solveResection(control, unknown, o);
  ASSERT_FALSE(r4.ok());
  EXPECT_NE(r4.message().find("Z has no control coordinates"), std::string::npos);
}

TEST(Resection, FacesThatDisagreeAreAnError) {
  const Truth t;
  auto rows = observe(somePoints(), t);
  rows[1].hz_rad += 0.05;  // face 2 of the first point aimed elsewhere
  auto reduced = reduceFaces(rows);
  ASSERT_FALSE(reduced.ok());
  EXPECT_NE(reduced.message().find("the two faces disagree"), std::string::npos) << reduced.message();
  rows = observe(somePoints(), t);
  rows.push_back(rows.front());
  auto twice = reduceFaces(rows);
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.message().find("given twice"), std::string::npos);
}

TEST(Resection, ChiSquaredQuantilesMatchTables) {
  EXPECT_NEAR(chiSquaredQuantile(0.025, 8), 2.1797, 1e-4);
  EXPECT_NEAR(chiSquaredQuantile(0.975, 8), 17.5345, 1e-4);
  EXPECT_NEAR(chiSquaredQuantile(0.95, 1), 3.8415, 1e-4);
  EXPECT_NEAR(chiSquaredQuantile(0.975, 30), 46.9792, 1e-4);
}

}  // namespace
}  // namespace tsattitude::model
