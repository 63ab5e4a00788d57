// The bench run end to end with the paper plan against the virtual bench (see bench_run_util.h): an uninterrupted
// run meets the truth (every intrinsic and φ within 3σ) and the virtual bench's real noise floor (verification mean
// |deviation| ≤ 1.2 × that of the true parameters on the same readings); the same seed run again, SIGKILLed after
// 100 poses and finished with --resume, takes every pose once and gives the same journal rows and the same
// calibration, exactly.
#include <map>
#include <set>

#include "bench_run_util.h"

namespace {

using namespace bench_test;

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

  // The readings are pose-keyed (sim/devices/keyed_noise.h) and read with the table exactly at its demand (the
  // settle hold outlasts the ringing, bench_run_util.h); the camera's frames at a pose cycle through as many noise
  // realisations as a pose averages (--camera-noise-period), so whichever frames the settle check's timing picks are
  // the same images. Hence the tolerance asserted: none. Every journal row (readings, spreads, flags, reasons) is
  // the same text, and so is the calibration.
  int identical = 0;
  for (const auto& ra : *rows_a) {
    auto it = by_pose.find(ra.pose);
    ASSERT_NE(it, by_pose.end()) << "pose " << ra.pose << " missing after resume";
    EXPECT_EQ(tsattitude::calib::formatJournalRow(ra), tsattitude::calib::formatJournalRow(it->second));
    identical += tsattitude::calib::formatJournalRow(ra) == tsattitude::calib::formatJournalRow(it->second);
  }
  std::printf("resumed vs uninterrupted: %d of %zu journal rows identical\n", identical, rows_a->size());
  const YAML::Node ca = YAML::LoadFile(a["calibration"].get<std::string>());
  const YAML::Node cb = YAML::LoadFile(b["calibration"].get<std::string>());
  for (const char* k : {"ax", "ay", "u0", "v0", "k1", "k2"}) {
    EXPECT_EQ(ca["camera"][k].as<double>(), cb["camera"][k].as<double>()) << k;
    EXPECT_EQ(ca["sigma"]["camera"][k].as<double>(), cb["sigma"]["camera"][k].as<double>()) << k;
  }
  EXPECT_EQ(ca["beam_yaw_rad"].as<double>(), cb["beam_yaw_rad"].as<double>());
  for (size_t i = 0; i < 9; ++i) {
    EXPECT_EQ(ca["camera_from_table"][i].as<double>(), cb["camera_from_table"][i].as<double>()) << i;
    EXPECT_EQ(ca["inclinometer_from_table"][i].as<double>(), cb["inclinometer_from_table"][i].as<double>()) << i;
  }
}

}  // namespace
