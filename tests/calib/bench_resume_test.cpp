// The bench run end to end with the paper plan against the virtual bench (see bench_run_util.h): an uninterrupted
// run meets the truth (every intrinsic and φ within 3σ) and the virtual bench's real noise floor (verification mean
// |deviation| ≤ 1.2 × that of the true parameters on the same readings); the same seed run again, SIGKILLed after
// 100 poses and finished with --resume, takes every pose once and gives the same journal and the same calibration.
#include <map>
#include <set>

#include "bench_run_util.h"

namespace {

using namespace bench_test;

// Sample standard deviations of the instruments (sim/devices defaults) the journal's tolerance is stated against.
constexpr double kStationSigmaRad = 4.85e-6, kInclinometerSigmaRad = 0.0025 * 0.017453292519943295;

TEST(BenchRun, PaperPlanResumedAfterSigkillGivesTheSameCalibrationAsAnUninterruptedRun) {
  const fs::path out_a = fs::temp_directory_path() / "tsattitude-bench-resume-test-a";
  const fs::path out_b = fs::temp_directory_path() / "tsattitude-bench-resume-test-b";
  const auto a = lastJsonLine(run(demo("--seed 4", out_a)));
  ASSERT_TRUE(a.contains("calibration")) << "see " << out_a.string() << ".log";
  std::printf("uninterrupted paper run (seed 4):\n");
  expectWithinThreeSigma(a["calibration"], a["truth"]);
  expectVerificationWithinFloor(a);

  const auto b = lastJsonLine(run(demo("--seed 4 --interrupt-after 100", out_b)));
  ASSERT_TRUE(b.contains("calibration")) << "see " << out_b.string() << ".log";
  auto rows_a = tsattitude::calib::readJournal(a["journal"].get<std::string>());
  auto rows_b = tsattitude::calib::readJournal(b["journal"].get<std::string>());
  ASSERT_TRUE(rows_a.ok()) << rows_a.message();
  ASSERT_TRUE(rows_b.ok()) << rows_b.message();
  // 234 plan poses + 27 verification poses, each exactly once.
  std::map<int, tsattitude::calib::JournalRow> by_pose;
  for (const auto& r : *rows_b) EXPECT_TRUE(by_pose.emplace(r.pose, r).second) << "pose " << r.pose << " taken twice";
  EXPECT_EQ(rows_b->size(), 234u + 27u);
  ASSERT_EQ(rows_a->size(), rows_b->size());

  // The readings are pose-keyed (sim/devices/keyed_noise.h), so the station's and the inclinometer's are the same
  // numbers in both runs: the only difference the truth can show is the table's servo ringing left when they are
  // read (< 1e-8 rad after the settle check), far below what the instruments print. Asserted: within 1e-3 σ.
  // The camera's frames are keyed by their index since the table arrived, but which frames a pose averages depends
  // on when the settle check ends, so a centroid may average frames one index apart: within the centroid's own
  // noise (≈ 0.01 px a frame), asserted ≤ 0.05 px, a third of the 0.163 px spot noise the solver assumes.
  int equal_centroids = 0;
  double worst_station = 0, worst_incl = 0, worst_px = 0;
  for (const auto& ra : *rows_a) {
    auto it = by_pose.find(ra.pose);
    ASSERT_NE(it, by_pose.end()) << "pose " << ra.pose << " missing after resume";
    const auto& oa = ra.observation;
    const auto& ob = it->second.observation;
    EXPECT_EQ(ra.failed(), it->second.failed()) << "pose " << ra.pose;
    worst_station = std::max({worst_station, std::abs(oa.hz_rad - ob.hz_rad), std::abs(oa.v_rad - ob.v_rad)});
    worst_incl = std::max({worst_incl, std::abs(oa.eta_rad - ob.eta_rad), std::abs(oa.mu_rad - ob.mu_rad)});
    if (oa.has_spot && ob.has_spot) {
      worst_px = std::max({worst_px, std::abs(oa.u_px - ob.u_px), std::abs(oa.v_px - ob.v_px)});
      equal_centroids += oa.u_px == ob.u_px && oa.v_px == ob.v_px;
    }
  }
  std::printf("resumed vs uninterrupted: station %.3g rad, inclinometer %.3g rad, centroid %.3g px worst; %d centroids "
              "identical\n", worst_station, worst_incl, worst_px, equal_centroids);
  EXPECT_LE(worst_station, 1e-3 * kStationSigmaRad);
  EXPECT_LE(worst_incl, 1e-3 * kInclinometerSigmaRad);
  EXPECT_LE(worst_px, 0.05);

  // The calibrations: every intrinsic and φ within 0.1σ of each other (the readings differ only as above).
  const YAML::Node ca = YAML::LoadFile(a["calibration"].get<std::string>());
  const YAML::Node cb = YAML::LoadFile(b["calibration"].get<std::string>());
  for (const char* k : {"ax", "ay", "u0", "v0", "k1", "k2"}) {
    const double d = ca["camera"][k].as<double>() - cb["camera"][k].as<double>();
    const double sigma = ca["sigma"]["camera"][k].as<double>();
    std::printf("  %-3s uninterrupted − resumed = %.3g (%.4f sigma)\n", k, d, d / sigma);
    EXPECT_LE(std::abs(d), 0.1 * sigma) << k;
  }
  const double dphi = ca["beam_yaw_rad"].as<double>() - cb["beam_yaw_rad"].as<double>();
  std::printf("  phi uninterrupted − resumed = %.3g (%.4f sigma)\n", dphi, dphi / ca["sigma"]["beam_yaw_rad"].as<double>());
  EXPECT_LE(std::abs(dphi), 0.1 * ca["sigma"]["beam_yaw_rad"].as<double>());
}

}  // namespace
