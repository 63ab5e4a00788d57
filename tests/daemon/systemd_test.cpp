// systemd integration as systemd sees it: tsattituded's notifications on a real NOTIFY_SOCKET (READY, STATUS,
// WATCHDOG at half of WATCHDOG_USEC, STOPPING), the unit's exposure score by systemd-analyze, and what
// `cmake --install` places under a prefix of its own (the prefixes /usr and /usr/local and the packages:
// tests/package).
#include <gtest/gtest.h>

#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>


#include "daemon/daemon_harness.h"
#include "fakes/run_command.h"

namespace tsattitude::testing {
namespace {

const std::string kCalibration = std::string(TSATTITUDE_TEST_DATA_DIR) + "/bench-seed1/truth-calibration.yaml";

TEST(SystemdTest, NotifiesReadyStatusWatchdogAndStopping) {
  const std::string dir = tempDir();
  const std::string sock_path = dir + "/notify.sock";
  const int sock = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", sock_path.c_str());
  ASSERT_EQ(::bind(sock, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ::setenv("NOTIFY_SOCKET", sock_path.c_str(), 1);
  ::setenv("WATCHDOG_USEC", "400000", 1);  // pings expected every 200 ms
  DaemonProcess d(dir, syntheticConfig(kCalibration));
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
  ASSERT_GT(d.port(), 0) << d.log();
  bool ready = false, status = false;
  int watchdogs = 0;
  const MonoNs t0 = monotonicNowNs();
  while ((!ready || !status || watchdogs < 3) && monotonicNowNs() - t0 < 20'000'000'000) {
    pollfd p{sock, POLLIN, 0};
    if (::poll(&p, 1, 500) <= 0) continue;
    char buf[4096];
    const ssize_t n = ::recv(sock, buf, sizeof buf - 1, 0);
    if (n <= 0) continue;
    const std::string msg(buf, static_cast<size_t>(n));
    if (msg.find("READY=1") != std::string::npos) ready = true;
    if (msg.find("STATUS=") != std::string::npos) status = true;
    if (msg.find("WATCHDOG=1") != std::string::npos) ++watchdogs;
  }
  EXPECT_TRUE(ready);
  EXPECT_TRUE(status);
  EXPECT_GE(watchdogs, 3);
  EXPECT_EQ(d.terminate(), 0);
  bool stopping = false;
  pollfd p{sock, POLLIN, 0};
  while (!stopping && ::poll(&p, 1, 2000) > 0) {
    char buf[4096];
    const ssize_t n = ::recv(sock, buf, sizeof buf, 0);
    if (n <= 0) break;
    stopping = std::string(buf, static_cast<size_t>(n)).find("STOPPING=1") != std::string::npos;
  }
  EXPECT_TRUE(stopping);
  ::close(sock);
}

TEST(SystemdTest, UnitExposureScoreIsAtMostTwo) {
  // The unit as configured (apps/tsattituded/CMakeLists.txt writes it from config/tsattituded.service.in).
  const std::string unit = std::string(TSATTITUDE_BIN_DIR) + "/../config/tsattituded.service";
  const CommandResult r = runCommand("systemd-analyze security --offline=true --no-pager " + unit + " 2>&1");
  const std::string marker = "Overall exposure level for tsattituded.service: ";
  const size_t at = r.out.find(marker);
  if (r.exit_code != 0 || at == std::string::npos) {
    GTEST_SKIP() << "systemd-analyze security --offline does not work here: " << r.out.substr(0, 300);
  }
  EXPECT_LE(std::stod(r.out.substr(at + marker.size(), 8)), 2.0) << r.out;
  const std::string text = readText(unit);
  for (const char* line : {"Type=notify", "Restart=on-failure", "WatchdogSec=", "NoNewPrivileges=yes",
                           "ProtectSystem=strict", "DevicePolicy=closed", "SupplementaryGroups=dialout video",
                           "RestrictAddressFamilies=", "SystemCallFilter=@system-service"}) {
    EXPECT_NE(text.find(line), std::string::npos) << line;
  }
}

TEST(SystemdTest, InstallPlacesBinariesUnitAndExampleConfiguration) {
  const std::string build = std::string(TSATTITUDE_BIN_DIR) + "/..";
  const std::string prefix = tempDir();
  const CommandResult r =
      runCommand("cmake --install " + build + " --prefix " + prefix + " --component sensor 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  struct stat st;
  for (const char* f : {"/bin/tsattituded", "/bin/tsattitude", "/lib/systemd/system/tsattituded.service",
                        "/etc/tsattitude/tsattituded.yaml"}) {
    EXPECT_EQ(::stat((prefix + f).c_str(), &st), 0) << f;
  }
  // The unit written for this prefix, not for /usr.
  const std::string unit = readText(prefix + "/lib/systemd/system/tsattituded.service");
  EXPECT_NE(unit.find("\nExecStart=" + prefix + "/bin/tsattituded --config " + prefix +
                      "/etc/tsattitude/tsattituded.yaml\n"),
            std::string::npos)
      << unit;
  EXPECT_NE(unit.find("\nReadOnlyPaths=" + prefix + "/etc/tsattitude\n"), std::string::npos) << unit;
  runCommand("rm -rf " + prefix);
}

}  // namespace
}  // namespace tsattitude::testing
