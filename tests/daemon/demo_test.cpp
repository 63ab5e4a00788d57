// scripts/demo --no-view, as the README runs it, with this build's programs (--bin) and free ports instead of
// 7400/7401 (a CI machine may have those taken): poses on the protocol port, an ATT on the gpsd-compatible port,
// and SIGTERM stops the script and every child (both ports closed afterwards).
#include <gtest/gtest.h>

#include <netinet/in.h>
#include <sys/socket.h>

#include "daemon_harness.h"

namespace tsattitude::testing {
namespace {

int freePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

TEST(Demo, ServesPosesAndAttUntilStopped) {
  const std::string dir = tempDir();
  const int port = freePort(), gpsd_port = freePort();
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int log = ::open((dir + "/demo.log").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(log, 1);
    ::dup2(log, 2);
    const std::string script = std::string(TSATTITUDE_SOURCE_DIR) + "/scripts/demo";
    const std::string p = std::to_string(port), g = std::to_string(gpsd_port), out = dir + "/out";
    ::execl(script.c_str(), script.c_str(), "--no-view", "--bin", TSATTITUDE_BIN_DIR, "--port", p.c_str(),
            "--gpsd-port", g.c_str(), "--out", out.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  auto exited = [pid, status = -1]() mutable {
    int st;
    if (status < 0 && ::waitpid(pid, &st, WNOHANG) == pid) status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    return status;
  };
  auto log = [&] { return readText(dir + "/demo.log") + readText(dir + "/out/tsattituded.log"); };

  // A valid pose on the protocol port.
  std::optional<nlohmann::json> pose;
  ASSERT_TRUE(waitFor(
      [&] {
        if (exited() >= 0) return true;
        LineClient c(port);
        if (!c.connected()) return false;
        auto j = c.request("pose");
        if (!j || !(*j)["pose"].is_object() || (*j)["pose"]["valid"] != true) return false;
        pose = j;
        return true;
      },
      90))
      << log();
  ASSERT_EQ(exited(), -1) << log();
  ASSERT_TRUE(pose);
  EXPECT_TRUE((*pose)["pose"]["body"]["attitude_deg"]["yaw"].is_number());

  // An ATT on the gpsd-compatible port after ?WATCH.
  LineClient g(gpsd_port);
  ASSERT_TRUE(g.connected());
  ASSERT_TRUE(g.send("?WATCH={\"enable\":true,\"json\":true};\n"));
  bool att = false;
  for (int i = 0; i < 50 && !att; ++i) {
    auto j = g.readJson(10);
    ASSERT_TRUE(j) << log();
    att = (*j)["class"] == "ATT";
    if (att) {
      EXPECT_TRUE((*j)["heading"].is_number());
      EXPECT_TRUE((*j)["pitch"].is_number());
      EXPECT_TRUE((*j)["roll"].is_number());
    }
  }
  EXPECT_TRUE(att);

  // SIGTERM stops the script and its children: the ports close.
  ::kill(pid, SIGTERM);
  ASSERT_TRUE(waitFor([&] { return exited() >= 0; }, 30)) << log();
  EXPECT_TRUE(g.closedByServer(10));
  LineClient after(port);
  EXPECT_FALSE(after.connected()) << "tsattituded still serving after the demo stopped";
}

}  // namespace
}  // namespace tsattitude::testing
