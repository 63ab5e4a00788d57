// tsattitude_loadbench [--seconds S] [--subscribers N] [--query-threads T]: starts tsattituded with its synthetic
// source at 100 frames/s on loopback and measures, in phases: (1) idle serving: frame-to-pose latency p50/p99 (as
// the daemon measures it, camera hand-over → pose published to every subscriber) and the daemon's CPU share from
// /proc/PID/stat; (2) the same with N subscribers at full rate, checking each receives every pose; (3) `pose`
// queries per second from T closed-loop clients with their round-trip p50/p99. Prints a Markdown table.
#include <CLI/CLI.hpp>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <memory>
#include <thread>
#include <vector>

#include "daemon/daemon_harness.h"

namespace tsattitude::testing {
namespace {

double cpuSeconds(pid_t pid) {
  const std::string s = readText("/proc/" + std::to_string(pid) + "/stat");
  const size_t close = s.rfind(')');
  if (close == std::string::npos) return 0;
  std::istringstream in(s.substr(close + 2));
  std::string field;
  unsigned long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && in >> field; ++i) {
    if (i == 14) utime = std::stoull(field);
    if (i == 15) stime = std::stoull(field);
  }
  return static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

struct Phase {
  double cpu_share = 0;
  double p50_us = 0, p99_us = 0, max_us = 0;
  double rate_hz = 0;
};

Phase measure(DaemonProcess& d, LineClient& control, double seconds) {
  const double cpu0 = cpuSeconds(d.pid());
  const MonoNs t0 = monotonicNowNs();
  const auto s0 = *control.request("status");
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));  // the measurement window itself
  const auto s1 = *control.request("status");
  const double wall = (monotonicNowNs() - t0) * 1e-9;
  Phase p;
  p.cpu_share = (cpuSeconds(d.pid()) - cpu0) / wall;
  p.p50_us = s1["latency"]["p50_us"].get<double>();
  p.p99_us = s1["latency"]["p99_us"].get<double>();
  p.max_us = s1["latency"]["max_us"].get<double>();
  p.rate_hz = (s1["frames"].get<double>() - s0["frames"].get<double>()) / wall;
  return p;
}

int run(double seconds, int subscribers, int query_threads) {
  const std::string dir = tempDir();
  DaemonProcess d(dir, "calibration: " + std::string(TSATTITUDE_TEST_DATA_DIR) +
                           "/bench-seed1/truth-calibration.yaml\nsource: synthetic\n"
                           "synthetic: {frame_rate_hz: 100}\nserver: {port: 0, max_clients: 256}\n");
  if (d.port() <= 0) {
    std::fprintf(stderr, "tsattituded did not start:\n%s\n", d.log().c_str());
    return 1;
  }
  LineClient control(d.port());
  waitFor([&] { return (*control.request("pose"))["pose"].is_object(); });
  std::printf("| phase | frames/s | latency p50 | latency p99 | latency max | daemon CPU (one core) |\n");
  std::printf("| --- | --- | --- | --- | --- | --- |\n");
  const Phase idle = measure(d, control, seconds);
  std::printf("| 100 frames/s, no subscriber | %.1f | %.0f µs | %.0f µs | %.0f µs | %.1f %% |\n", idle.rate_hz,
              idle.p50_us, idle.p99_us, idle.max_us, 100 * idle.cpu_share);

  // Subscribers: each a thread reading its stream and counting gaps in the sequence.
  std::atomic<bool> stop{false};
  std::atomic<long> received{0}, gaps{0};
  std::vector<std::thread> readers;
  std::atomic<int> subscribed{0};
  for (int i = 0; i < subscribers; ++i) {
    readers.emplace_back([&] {
      LineClient c(d.port());
      c.request(R"({"request":"subscribe"})");
      ++subscribed;
      std::uint64_t last = 0;
      while (!stop) {
        auto j = c.readJson(2);
        if (!j || (*j)["type"] != "pose") continue;
        const auto seq = (*j)["pose"]["seq"].get<std::uint64_t>();
        if (last && seq != last + 1) gaps += static_cast<long>(seq - last - 1);
        last = seq;
        ++received;
      }
    });
  }
  waitFor([&] { return subscribed == subscribers; });
  received = 0;
  gaps = 0;
  const Phase subs = measure(d, control, seconds);
  std::printf("| 100 frames/s, %d subscribers at full rate | %.1f | %.0f µs | %.0f µs | %.0f µs | %.1f %% |\n",
              subscribers, subs.rate_hz, subs.p50_us, subs.p99_us, subs.max_us, 100 * subs.cpu_share);
  stop = true;
  for (auto& t : readers) t.join();
  std::printf("\nsubscribers: %ld poses received in the window (%.1f per subscriber per second), %ld missed\n",
              received.load(), received.load() / (seconds * subscribers), gaps.load());

  // Closed-loop pose queries.
  std::vector<std::vector<double>> rtts(static_cast<size_t>(query_threads));
  std::vector<std::thread> queriers;
  std::atomic<bool> qstop{false};
  for (int i = 0; i < query_threads; ++i) {
    queriers.emplace_back([&, i] {
      LineClient c(d.port());
      auto& v = rtts[static_cast<size_t>(i)];
      v.reserve(1 << 20);
      while (!qstop) {
        const MonoNs t = monotonicNowNs();
        if (!c.send("pose\n") || !c.readLine(5)) break;
        v.push_back((monotonicNowNs() - t) * 1e-3);
      }
    });
  }
  const double cpu0 = cpuSeconds(d.pid());
  const MonoNs q0 = monotonicNowNs();
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  qstop = true;
  for (auto& t : queriers) t.join();
  const double wall = (monotonicNowNs() - q0) * 1e-9;
  const double qcpu = (cpuSeconds(d.pid()) - cpu0) / wall;
  std::vector<double> all;
  for (auto& v : rtts) all.insert(all.end(), v.begin(), v.end());
  std::sort(all.begin(), all.end());
  auto pct = [&](double q) { return all.empty() ? 0.0 : all[std::min(all.size() - 1, static_cast<size_t>(q * all.size()))]; };
  std::printf("pose queries: %d clients, %.0f queries/s, round trip p50 %.0f µs, p99 %.0f µs; daemon CPU %.1f %%\n",
              query_threads, all.size() / wall, pct(0.5), pct(0.99), 100 * qcpu);
  const int rc = d.terminate();
  return rc == 0 ? 0 : 1;
}

}  // namespace
}  // namespace tsattitude::testing

int main(int argc, char** argv) {
  CLI::App app{"tsattitude_loadbench: tsattituded's latency, CPU share, subscribers and query rate on loopback"};
  double seconds = 10;
  int subscribers = 64, threads = 2;
  app.add_option("--seconds", seconds, "length of each measurement window")->capture_default_str();
  app.add_option("--subscribers", subscribers, "subscribed clients in phase 2")->capture_default_str();
  app.add_option("--query-threads", threads, "closed-loop pose clients in phase 3")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  return tsattitude::testing::run(seconds, subscribers, threads);
}
