// Faults the virtual bench injects mid-run by signal (scripts/bench-demo --faults; see bench_run_util.h): the total
// station loses its lock after 30 poses (SIGUSR1), the spot vanishes for about three poses after 60 (SIGUSR2). The
// run survives both: the lock is regained with FineAdjust + LockIn and the pose taken again (journalled
// `relocked|retried`), the spotless poses are journalled as failed with their reason, the report lists them, and the
// calibration still meets the truth within 3σ.
#include "bench_run_util.h"
#include "tsattitude/base/file.h"

namespace {

using namespace bench_test;

TEST(BenchRun, SurvivesALostLockAndAMissingSpotAndJournalsBoth) {
  const fs::path out = outDir("tsattitude-bench-run-test-faults");
  const auto j = lastJsonLine(run(demo("--seed 6 --faults", out)));
  ASSERT_TRUE(j.contains("calibration")) << "see " << out.string() << ".log";
  auto rows = tsattitude::calib::readJournal(j["journal"].get<std::string>());
  ASSERT_TRUE(rows.ok()) << rows.message();
  EXPECT_EQ(rows->size(), 234u + 27u);
  int relocked = 0, hidden = 0;
  for (const auto& r : *rows) {
    if (r.flags.find("relocked") != std::string::npos && !r.failed()) ++relocked;
    // The spot hidden between journal rows 60 and 63 (plan poses 60…70 with the signal's latency).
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
