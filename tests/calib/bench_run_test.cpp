// The bench run end to end against the virtual bench (scripts/bench-demo: `tsattitude-sim devices --bench`, time
// scaled, and `tsattitude-calibrate run` through the real drivers on ptys, TCP and Aravis's fake GigE camera on
// 127.0.0.1): every intrinsic and φ within 3σ of the truth; and a run killed with SIGKILL mid-way and finished
// with --resume has every pose exactly once and a calibration that agrees with the truth as well.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "tsattitude/base/file.h"
#include "tsattitude/calib/journal.h"

namespace {

namespace fs = std::filesystem;

std::string run(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p) != nullptr) out += buf;
  const int rc = ::pclose(p);
  EXPECT_EQ(rc, 0) << cmd;
  return out;
}

nlohmann::json lastJsonLine(const std::string& out) {
  std::istringstream in(out);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '{') last = line;
  }
  return last.empty() ? nlohmann::json() : nlohmann::json::parse(last);
}

// Every intrinsic and φ within 3σ (the solver's own σ, validated as honest by calib_honest_sigma_test) of the truth.
void expectWithinThreeSigma(const std::string& calibration, const std::string& truth_path) {
  const YAML::Node c = YAML::LoadFile(calibration);
  std::ifstream tf(truth_path);
  const auto t = nlohmann::json::parse(tf);
  for (const char* k : {"ax", "ay", "u0", "v0", "k1", "k2"}) {
    const double est = c["camera"][k].as<double>(), sigma = c["sigma"]["camera"][k].as<double>();
    EXPECT_LE(std::abs(est - t["camera"][k].get<double>()), 3 * sigma) << k;
  }
  EXPECT_LE(std::abs(c["beam_yaw_rad"].as<double>() - t["beam_yaw_rad"].get<double>()),
            3 * c["sigma"]["beam_yaw_rad"].as<double>());
}

std::string demo(const std::string& args, const fs::path& out) {
  fs::remove_all(out);
  return std::string(TSATTITUDE_SOURCE_DIR) + "/scripts/bench-demo --no-build --bin " + std::string(TSATTITUDE_BIN_DIR) + " --time-scale 20 --out " + out.string() +
         " " + args + " 2>" + out.string() + ".log";
}

TEST(BenchRun, InterruptedBySigkillAndResumedTakesEveryPoseOnceAndCalibrates) {
  const fs::path out = fs::temp_directory_path() / "tsattitude-bench-run-test-resume";
  const auto j = lastJsonLine(run(demo("--seed 4 --interrupt-after 100", out)));
  ASSERT_TRUE(j.contains("calibration")) << "see " << out.string() << ".log";
  auto rows = tsattitude::calib::readJournal(j["journal"].get<std::string>());
  ASSERT_TRUE(rows.ok()) << rows.message();
  // 234 plan poses + 27 verification poses, each exactly once.
  std::set<int> poses;
  for (const auto& r : *rows) EXPECT_TRUE(poses.insert(r.pose).second) << "pose " << r.pose << " taken twice";
  EXPECT_EQ(rows->size(), 234u + 27u);
  EXPECT_EQ(poses.size(), 234u + 27u);
  expectWithinThreeSigma(j["calibration"], j["truth"]);
  EXPECT_TRUE(fs::exists(j["report"].get<std::string>()));
}

// Faults the virtual bench injects mid-run (scripts/bench-demo --faults): the total station loses its lock after 30
// poses, the spot vanishes for about three poses after 60. The run survives both: the lock is regained with
// FineAdjust + LockIn and the pose taken again (journalled `relocked|retried`), the spotless poses are journalled as
// failed with their reason, the report lists them, and the calibration still meets the truth within 3σ.
TEST(BenchRun, SurvivesALostLockAndAMissingSpotAndJournalsBoth) {
  const fs::path out = fs::temp_directory_path() / "tsattitude-bench-run-test-faults";
  const auto j = lastJsonLine(run(demo("--seed 6 --faults", out)));
  ASSERT_TRUE(j.contains("calibration")) << "see " << out.string() << ".log";
  auto rows = tsattitude::calib::readJournal(j["journal"].get<std::string>());
  ASSERT_TRUE(rows.ok()) << rows.message();
  EXPECT_EQ(rows->size(), 234u + 27u);
  int relocked = 0, hidden = 0;
  for (const auto& r : *rows) {
    if (r.flags.find("relocked") != std::string::npos && !r.failed()) ++relocked;
    // The spot hidden between journal rows 60 and 63 (plan poses 60…66 with the signal's latency).
    if (r.failed() && r.pose >= 60 && r.pose <= 70 && r.reason.find("no spot") != std::string::npos) ++hidden;
  }
  EXPECT_GE(relocked, 1);
  EXPECT_GE(hidden, 1);
  auto report = tsattitude::readFile(j["report"].get<std::string>());
  ASSERT_TRUE(report.ok()) << report.message();
  const std::string& html = *report;
  EXPECT_NE(html.find("Bench run faults"), std::string::npos);
  EXPECT_NE(html.find("relocked"), std::string::npos);
  expectWithinThreeSigma(j["calibration"], j["truth"]);
}

}  // namespace
