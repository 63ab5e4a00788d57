// Honest while moving (docs/daemon.md "Timing"): tsattituded against the virtual sensor swinging as scripts/demo
// swings it (3° amplitude over 120 s: up to 0.16°/s) and ten times faster (up to 1.0°/s). Every valid pose of a
// 25 s window is compared with the simulator's truth at the pose's own mono_ns. Per axis:
//  * the normalised error rms (error / served σ) must lie within 0.85–1.15: the σ neither hides the errors nor
//    overstates them, timing included;
//  * the error regressed on the true rate (error = a + b · rate) gives b, the time offset between what a pose says
//    and the instant it measured: within ±0.5 ms, or 6 standard errors of b where the noise allows no better
//    (pitch and roll at the demo's rates: the inclinometer's 0.0025° over 25 s pins b to about ±1 ms).
// Statistics: ≈ 2500 poses a window; the rms of N Gaussian draws is 1 ± 1/√(2N) = 1 ± 0.014 (poses sharing one
// station or inclinometer sample are correlated, so a few times that), far inside ±0.15; b's standard error is
// σ / (sd(rate) · √N) ≈ 0.1 ms for the yaw at the slower motion (σ 3e-4°, sd(rate) ≥ 0.04°/s over 25 s).
#include <gtest/gtest.h>

#include <cmath>

#include "daemon_sim_harness.h"

namespace tsattitude::testing {
namespace {

struct Motion {
  const char* name;
  double amplitude_deg, period_s;
};

class DevicesTiming : public ::testing::TestWithParam<Motion> {};

TEST_P(DevicesTiming, NormalisedErrorsNearOneAndNoTimeOffset) {
  const Motion m = GetParam();
  const std::string dir = tempDir();
  SimProcess sim(dir, {"--motion-amplitude-deg", std::to_string(m.amplitude_deg), "--motion-period-s",
                       std::to_string(m.period_s)});
  ASSERT_TRUE(sim.ready()) << sim.log();
  DaemonProcess daemon(dir, sim.daemonConfig());
  ASSERT_GT(daemon.port(), 0) << daemon.log();
  LineClient client(daemon.port());
  ASSERT_TRUE(client.connected());
  ASSERT_TRUE(waitFor([&] { return devicesGoodAndPoseValid(client); }, 60)) << daemon.log();
  auto sub = client.request("subscribe");
  ASSERT_TRUE(sub && (*sub)["type"] == "subscribed");
  std::vector<nlohmann::json> poses;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(25);
  while (std::chrono::steady_clock::now() < end) {
    auto j = client.readJson(10);
    ASSERT_TRUE(j) << daemon.log();
    if ((*j)["type"] == "pose" && (*j)["pose"]["valid"] == true) poses.push_back((*j)["pose"]);
  }
  ASSERT_GE(poses.size(), 1000u);

  MotionTruth truth;
  truth.load(sim.get("motion_truth"));
  const char* axes[3] = {"yaw", "pitch", "roll"};
  struct Axis {
    double sum_z2 = 0;
    // Least squares of error on rate: sums for a + b · rate.
    double n = 0, sr = 0, se = 0, srr = 0, sre = 0, see = 0, max_rate = 0;
  } ax[3];
  for (const auto& p : poses) {
    const MonoNs t = p["mono_ns"].get<MonoNs>();
    const auto at = truth.at(t), before = truth.at(t - 20'000'000), after = truth.at(t + 20'000'000);
    if (!at || !before || !after) continue;
    for (size_t k = 0; k < 3; ++k) {
      const double err = p["body"]["attitude_deg"][axes[k]].get<double>() - (*at)[k];
      const double sigma = p["body"]["attitude_sigma_deg"][axes[k]].get<double>();
      const double rate = ((*after)[k] - (*before)[k]) / 0.04;
      Axis& a = ax[k];
      a.sum_z2 += (err / sigma) * (err / sigma);
      a.n += 1, a.sr += rate, a.se += err, a.srr += rate * rate, a.sre += rate * err, a.see += err * err;
      a.max_rate = std::max(a.max_rate, std::abs(rate));
    }
  }
  ASSERT_GE(ax[0].n, 1000.0);
  for (size_t k = 0; k < 3; ++k) {
    const Axis& a = ax[k];
    const double rms = std::sqrt(a.sum_z2 / a.n);
    const double det = a.n * a.srr - a.sr * a.sr;
    ASSERT_GT(det, 0.0) << axes[k];
    const double b = (a.n * a.sre - a.sr * a.se) / det, c = (a.se - b * a.sr) / a.n;
    // b's standard error from the residuals as if the poses were independent; poses between the same two
    // inclinometer or station samples are not, so 6 of these are about 4 real σ.
    const double resid2 = std::max(0.0, a.see - c * a.se - b * a.sre) / (a.n - 2);
    const double se_ms = std::sqrt(resid2 * a.n / det) * 1e3, offset_ms = b * 1e3;
    const double bound_ms = std::max(0.5, 6 * se_ms);
    std::printf("%s motion, %s: %zu poses, largest rate %.3f deg/s, normalised rms %.3f, time offset %+.3f ms "
                "(standard error %.3f ms, bound %.2f ms)\n",
                m.name, axes[k], poses.size(), a.max_rate, rms, offset_ms, se_ms, bound_ms);
    EXPECT_GE(rms, 0.85) << axes[k] << ": the served σ is larger than the errors";
    EXPECT_LE(rms, 1.15) << axes[k] << ": the errors exceed the served σ";
    EXPECT_LE(std::abs(offset_ms), bound_ms) << axes[k] << ": a pose's time is off from the instant it measured";
  }
  EXPECT_EQ(daemon.terminate(), 0) << daemon.log();
}

INSTANTIATE_TEST_SUITE_P(Motions, DevicesTiming,
                         ::testing::Values(Motion{"demo", 3.0, 120.0}, Motion{"fast", 3.0, 18.85}),
                         [](const ::testing::TestParamInfo<Motion>& i) { return std::string(i.param.name); });

}  // namespace
}  // namespace tsattitude::testing
