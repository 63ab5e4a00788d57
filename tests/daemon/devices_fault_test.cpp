// Faults through the daemon, against the virtual sensor (real processes, real ptys, the fake GigE camera): each
// fault is injected from outside through the simulator's control FIFO (tsattitude-sim devices --control) and
// must show in `status` (the device named, with why), make poses invalid (never a valid pose with a bad input),
// and clear without restarting the daemon when the device is back. The times to flag and to recover are printed.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "daemon_sim_harness.h"

namespace tsattitude::testing {
namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

class DevicesFault : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = tempDir();
    sim_ = std::make_unique<SimProcess>(dir_, std::vector<std::string>{"--control", dir_ + "/control"});
    ASSERT_TRUE(sim_->ready()) << sim_->log();
    daemon_ = std::make_unique<DaemonProcess>(dir_, sim_->daemonConfig());
    ASSERT_GT(daemon_->port(), 0) << daemon_->log();
    client_ = std::make_unique<LineClient>(daemon_->port());
    ASSERT_TRUE(client_->connected());
    ASSERT_TRUE(waitFor([&] { return allGood() && poseValid(); }, 60)) << daemon_->log();
  }
  void TearDown() override {
    if (daemon_) {
      EXPECT_EQ(daemon_->terminate(), 0) << daemon_->log();
    }
  }

  void control(const std::string& command) {
    const int fd = ::open((dir_ + "/control").c_str(), O_WRONLY | O_NONBLOCK);
    ASSERT_GE(fd, 0);
    const std::string l = command + "\n";
    ASSERT_EQ(::write(fd, l.data(), l.size()), ssize_t(l.size()));
    ::close(fd);
  }
  nlohmann::json status() {
    auto s = client_->request("status");
    return s ? *s : nlohmann::json();
  }
  nlohmann::json device(const char* name) {
    auto s = status();
    return s.is_object() ? s["devices"][name] : nlohmann::json();
  }
  bool allGood() {
    auto s = status();
    if (!s.is_object()) return false;
    for (const char* d : {"camera", "inclinometer", "total_station"}) {
      if (s["devices"][d]["state"] != "good") return false;
    }
    return true;
  }
  // The latest pose (null when none or outdated).
  nlohmann::json pose() {
    auto p = client_->request("pose");
    return p ? (*p)["pose"] : nlohmann::json();
  }
  bool poseValid() {
    auto p = pose();
    return p.is_object() && p["valid"] == true;
  }
  bool poseFlagged(const char* flag) {
    auto p = pose();
    if (!p.is_object() || p["valid"] == true) return false;
    for (const auto& f : p["flags"]) {
      if (f == flag) return true;
    }
    return false;
  }

  // Injects `fault`, waits until `device` leaves good with a reason and the latest pose is invalid with `flag`
  // (flag empty: no current pose at all), checks that no valid pose is served for `hold_s` while the fault lasts,
  // then `clear`s it and waits for the device to be good and poses valid again. Returns the times.
  struct Times {
    double flag_s = -1, recover_s = -1;
  };
  Times faultCycle(const std::string& fault, const char* device_name, const char* flag, const std::string& clear,
                   double hold_s = 1.0, const char* expect_state = nullptr) {
    Times t;
    const auto t0 = Clock::now();
    control(fault);
    std::string reason;
    const bool flagged = waitFor(
        [&] {
          auto d = device(device_name);
          if (!d.is_object() || d["state"] == "good") return false;
          if (expect_state && d["state"] != expect_state) return false;
          reason = d["state"].get<std::string>() + ": " + d["reason"].get<std::string>();
          if (d["reason"].get<std::string>().empty()) return false;
          if (*flag == 0) return pose().is_null();
          return poseFlagged(flag);
        },
        30);
    EXPECT_TRUE(flagged) << fault << ": " << device_name << " " << device(device_name).dump() << "\npose "
                         << pose().dump() << "\n" << daemon_->log();
    t.flag_s = since(t0);
    std::printf("%-34s -> %s %s after %.2f s\n", fault.c_str(), device_name, reason.c_str(), t.flag_s);
    // While it lasts, nothing valid is served.
    const auto hold_end = Clock::now() + std::chrono::duration<double>(hold_s);
    while (Clock::now() < hold_end) {
      EXPECT_FALSE(poseValid()) << fault << ": a valid pose during the fault: " << pose().dump();
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    const auto t1 = Clock::now();
    if (!clear.empty()) control(clear);
    const bool back = waitFor([&] { return allGood() && poseValid(); }, 30);
    EXPECT_TRUE(back) << fault << ": not back: " << status().dump() << "\n" << daemon_->log();
    t.recover_s = since(t1);
    std::printf("%-34s <- recovered %.2f s after %s (%.2f s after the fault)\n", fault.c_str(), t.recover_s,
                clear.empty() ? "the hold" : clear.c_str(), since(t0));
    return t;
  }

  std::string dir_;
  std::unique_ptr<SimProcess> sim_;
  std::unique_ptr<DaemonProcess> daemon_;
  std::unique_ptr<LineClient> client_;
};

TEST_F(DevicesFault, TotalStationUnpluggedAndBack) {
  // Unplugged for 3 s (the pty link disappears, the driver sees POLLHUP), then plugged in again.
  const auto t = faultCycle("station-hangup 3000", "total_station", "total_station_stale", "", 1.0, "not_connected");
  EXPECT_LT(t.flag_s, 5.0);
  EXPECT_LT(t.recover_s, 20.0);
}

TEST_F(DevicesFault, TotalStationLosesLockAndReacquires) {
  faultCycle("lock-lost", "total_station", "total_station_not_locked", "", 0.0);
}

TEST_F(DevicesFault, InclinometerUnpluggedSilentAndBack) {
  faultCycle("inclinometer-hangup 3000", "inclinometer", "inclinometer_stale", "", 1.0, "not_connected");
  // Silent: the port stays open, nothing answers.
  faultCycle("inclinometer-silent", "inclinometer", "inclinometer_stale", "inclinometer-back", 2.0);
}

TEST_F(DevicesFault, InstrumentsBabblingGarbage) {
  faultCycle("station-garbled", "total_station", "total_station_stale", "station-clean", 2.0);
  faultCycle("inclinometer-garbled", "inclinometer", "inclinometer_stale", "inclinometer-clean", 2.0);
}

TEST_F(DevicesFault, AbsurdValuesAreNeverServed) {
  // Valid frames with values the instruments cannot give: out_of_range, and poses go stale.
  faultCycle("inclinometer-offset 20 0", "inclinometer", "inclinometer_stale", "inclinometer-offset 0 0", 1.0,
             "out_of_range");
  faultCycle("station-override 1e6 nan nan", "total_station", "total_station_stale", "station-normal", 1.0,
             "out_of_range");
  faultCycle("station-override 0 nan nan", "total_station", "total_station_stale", "station-normal", 1.0,
             "out_of_range");
  faultCycle("station-override nan 7 nan", "total_station", "total_station_stale", "station-normal", 1.0,
             "out_of_range");
  faultCycle("station-override nan nan 4", "total_station", "total_station_stale", "station-normal", 1.0,
             "out_of_range");
  // No pose in the history that is valid with such a value.
  auto h = client_->request("history 2000");
  ASSERT_TRUE(h);
  size_t valid = 0;
  for (const auto& p : (*h)["poses"]) {
    if (p["valid"] != true) continue;
    ++valid;
    const auto& r = p["raw"];
    EXPECT_LT(std::abs(r["eta_rad"].get<double>()), 15 * M_PI / 180) << p.dump();
    EXPECT_GT(r["slope_distance_m"].get<double>(), 0.5) << p.dump();
    EXPECT_LT(r["slope_distance_m"].get<double>(), 1e4) << p.dump();
    EXPECT_LT(r["hz_rad"].get<double>(), 2 * M_PI) << p.dump();
    EXPECT_LT(r["v_rad"].get<double>(), M_PI) << p.dump();
  }
  EXPECT_GT(valid, 0u);
}

TEST_F(DevicesFault, CameraVanishesAndComesBack) {
  // The GigE camera disappears mid-stream: no frames, so no current pose, and the camera is not good.
  const auto t = faultCycle("camera-stop", "camera", "", "camera-start", 2.0);
  EXPECT_LT(t.flag_s, 5.0);
  EXPECT_LT(t.recover_s, 30.0);
}

TEST_F(DevicesFault, CameraPacketLossNeverGivesWrongPoses) {
  // GVSP packets lost at a ratio of 2e-4: with ≈ 1900 packets a frame, about one frame in three misses some
  // (Aravis's fake camera does not answer resend requests), and such a frame is discarded, never measured. The
  // other frames give poses; every valid one agrees with the truth within 5σ.
  control("camera-packet-loss 2e-4");
  MonoNs lossy_from = 0;
  ASSERT_TRUE(waitFor(
      [&] {
        auto s = status();
        if (!s.is_object() || !(s["devices"]["camera"]["counters"]["missing_packets"].get<double>() > 0)) return false;
        lossy_from = s["mono_ns"].get<MonoNs>();
        return true;
      },
      30))
      << device("camera").dump() << "\n" << daemon_->log();
  MotionTruth truth;
  size_t checked = 0;
  auto check = [&] {
    auto h = client_->request("history 2000");
    if (!h) return false;
    truth.load(sim_->get("motion_truth"));
    checked = 0;
    for (const auto& p : (*h)["poses"]) {
      if (p["valid"] != true || p["mono_ns"].get<MonoNs>() < lossy_from) continue;
      auto tr = truth.at(p["mono_ns"].get<MonoNs>());
      if (!tr) continue;
      const char* axes[3] = {"yaw", "pitch", "roll"};
      for (int k = 0; k < 3; ++k) {
        const double err = p["body"]["attitude_deg"][axes[k]].get<double>() - (*tr)[size_t(k)];
        EXPECT_LT(std::abs(err), 5 * p["body"]["attitude_sigma_deg"][axes[k]].get<double>()) << axes[k] << p.dump();
      }
      ++checked;
    }
    return checked >= 200;
  };
  EXPECT_TRUE(waitFor(check, 40)) << checked << " valid poses since the loss began\n" << device("camera").dump();
  const auto c = device("camera")["counters"];
  std::printf("packet loss 2e-4: %s, %zu valid poses checked against the truth\n", c.dump().c_str(), checked);
  EXPECT_GT(c["frames_incomplete"].get<double>() + c["frames_dropped"].get<double>(), 0) << c.dump();
  control("camera-packet-loss 0");
  EXPECT_TRUE(waitFor([&] { return allGood() && poseValid(); }, 30));
}

// SIGTERM → exit within 2 s whatever the instruments do (a service's stop must not wait on a device that no longer
// answers: Aravis retries each GigE Vision control command 5 × 500 ms). The daemon's own budget for its device
// threads is 1 s; 2 s is what the service promises (docs/daemon.md).
class DevicesStop : public DevicesFault {
 protected:
  // SIGTERM to the daemon; the seconds until it has exited (its exit code checked).
  double terminateTimed() {
    const auto t0 = Clock::now();
    ::kill(daemon_->pid(), SIGTERM);
    EXPECT_TRUE(waitFor([&] { return daemon_->exited(); }, 20)) << daemon_->log();
    const double s = since(t0);
    EXPECT_EQ(daemon_->exitCode(), 0) << daemon_->log();
    std::printf("SIGTERM to exit: %.3f s\n", s);
    log_ = daemon_->log();
    daemon_.reset();  // reaped: TearDown must not signal its pid again
    return s;
  }
  std::string log_;
};

TEST_F(DevicesStop, SigtermExitsWithinTwoSecondsWithTheInstrumentsGone) {
  // As scripts/demo stops on Ctrl-C: the virtual sensor first (ptys closed, the camera gone mid-stream), then the
  // daemon at once, before it has even noticed that the camera is gone.
  sim_->stop();
  const double s = terminateTimed();
  EXPECT_LT(s, 2.0);
}

TEST_F(DevicesStop, SigtermExitsWithinTwoSecondsWithTheInstrumentsSilent) {
  // Connected but mute: the station and the inclinometer answer nothing (each request waits out its timeout), the
  // camera has stopped answering.
  control("station-silent");
  control("inclinometer-silent");
  control("camera-stop");
  ASSERT_TRUE(waitFor([&] { return device("camera")["state"] != "good" && device("total_station")["state"] != "good"; },
                      30))
      << status().dump();
  const double s = terminateTimed();
  EXPECT_LT(s, 2.0);
}

TEST_F(DevicesStop, SigtermWithTheInstrumentsAliveStillStopsThemPolitely) {
  // Everything answering: the courtesy commands (tracking off, acquisition stopped) are sent, and the daemon still
  // leaves no thread behind (nothing about skipped courtesy commands in its log).
  const double s = terminateTimed();
  EXPECT_LT(s, 2.0);
  EXPECT_EQ(log_.find("stopping without waiting"), std::string::npos) << log_;
  EXPECT_NE(log_.find("stopped"), std::string::npos) << log_;
}

}  // namespace
}  // namespace tsattitude::testing
