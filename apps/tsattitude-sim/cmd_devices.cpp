// tsattitude-sim devices [--config SIM.yaml] [--bench --seed N --time-scale K --out DIR]: starts the simulated
// total station, inclinometer and rotary table, prints one JSON line naming where each listens, then runs until
// SIGTERM or SIGINT (the handler only sets a flag).
// With --bench the instruments follow the bench physics (sim::BenchWorld: one truth for all of them) and the
// simulated GigE camera (Aravis's fake camera on 127.0.0.1) shows the spot the true camera model puts at the
// table's current angles; the JSON line then also names the camera and truth.json (written into --out).
// --time-scale K (≥ 1) runs the bench K times faster: table rates ×K and accelerations ×K², instrument latencies
// ÷K, so a test need not wait real motion times (the instruments' noise is unchanged).
// With --bench every instrument's noise is pose-keyed (sim/devices/keyed_noise.h): a function of (seed, the table's
// demanded angles, the reading's index since the table was commanded there; for the camera, the frame's index since
// the table's profile completed), so the same seed gives the same readings at a pose whatever happened before.
// Which frames a run averages depends on when its settle check ends; --camera-noise-period P (P = the frames a pose
// averages) makes the frames at a pose cycle through P noise realisations, so any P consecutive frames are the same
// P images and the pose's averaged centroid is the same number in every run (statistically P independent frames).
// --control FIFO: a named pipe the simulator creates and reads fault commands from, one a line (docs/simulator.md):
//   lock-lost | lock-lost-after K (once the station has answered K more distance measurements) |
//   spot-hidden | spot-shown | interlock-open (held open) | interlock-trip (momentary) |
//   interlock-release | inclinometer-silent | inclinometer-back |
//   station-hangup MS | inclinometer-hangup MS (unplugged for MS ms; −1: until station-back / inclinometer-plugged) |
//   station-garbled | station-clean | inclinometer-garbled | inclinometer-clean | station-silent | station-talk |
//   inclinometer-offset X_DEG Y_DEG | station-override D_M HZ_RAD V_RAD (nan: keep; --motion only) |
//   station-normal | camera-stop | camera-start | camera-packet-loss RATIO |
//   at-move N COMMAND (COMMAND when the table accepts its N-th move, before it answers: a fault the client cannot
//   outrun; a move begins with a position demand on axis 1, the first since start is 1) |
//   station-aim PRISM (the operator turns the telescope by hand roughly onto a reference prism) |
//   station-knock DN_MM DE_MM DH_MM TURN_ARCSEC (the bracket knocked: the instrument moves and turns, cumulatively)
// --motion (with --bench): the virtual sensor moves by itself along a slow smooth trajectory (sim/bench_motion.h;
// --motion-amplitude-deg, --motion-period-s); --out then also gets truth-calibration.yaml (the true sensor model,
// for the daemon) and motion-truth.jsonl, one line per 10 ms: {"mono_ns", "ypr_deg": [yaw, pitch, roll],
// "nenh_m": [N, E, H]}, the body's attitude and the prism's position in the station frame on CLOCK_MONOTONIC.
#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <filesystem>
#include <iostream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>

#include "command.h"
#include "tsattitude/base/file.h"
#include "tsattitude/base/log.h"
#include "tsattitude/base/parse.h"
#include "tsattitude/base/unique_fd.h"
#include "tsattitude/sim/bench.h"
#include "tsattitude/sim/bench_motion.h"
#include "tsattitude/sim/bench_world.h"
#include "tsattitude/sim/devices/instruments.h"
#include "tsattitude/sim/devices/keyed_noise.h"
#include "tsattitude/sim/sim_camera.h"

namespace tsattitude::cli {
namespace {

volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) { g_stop = 1; }

// Control commands keyed to the table's moves (`at-move N COMMAND`): run on the table simulator's thread when it
// accepts move N, before its reply, so the client cannot outrun them. The mutex also keeps the main loop's commands
// from running at the same time as these.
struct MoveFaults {
  std::mutex mutex;
  std::multimap<std::uint64_t, std::string> due;
  std::function<void(const std::string&)> run;
};

struct DevicesArgs {
  std::string config_path;
  bool bench = false;
  std::uint64_t seed = 1;
  double time_scale = 1.0;
  std::string out;
  bool motion = false;
  sim::BenchMotion motion_config;
  std::string control;
  int camera_noise_period = 0;
  double camera_fps = 100.0;
};

int scaledMs(int ms, double k) { return std::max(0, int(std::lround(ms / k))); }

int runDevices(const DevicesArgs& a) {
  sim::DeviceSimConfig config;
  if (!a.config_path.empty()) {
    auto loaded = sim::loadDeviceSimConfig(a.config_path);
    if (!loaded) {
      log::error("sim", loaded.message());
      return 1;
    }
    config = *loaded;
  }
  std::unique_ptr<sim::BenchWorld> world;
  std::unique_ptr<sim::MovingBenchWorld> moving;
  std::string truth_path, motion_truth_path;
  std::FILE* motion_truth = nullptr;
  if (a.bench) {
    const double k = a.time_scale;
    for (auto& l : config.table_limits) {
      l.max_rate_deg_s *= k;
      l.max_accel_deg_s2 *= k * k;
      l.ring_tau_s /= k;
      l.ring_hz *= k;
    }
    config.total_station.measurement_latency_ms = scaledMs(config.total_station.measurement_latency_ms, k);
    config.total_station.fine_adjust_latency_ms = scaledMs(config.total_station.fine_adjust_latency_ms, k);
    config.total_station.positioning_latency_ms = scaledMs(config.total_station.positioning_latency_ms, k);
    config.inclinometer.latency_ms = scaledMs(config.inclinometer.latency_ms, k);
    // Per-seed noise of each instrument, distinct streams.
    config.total_station.seed = std::uint32_t(a.seed * 3 + 1);
    config.inclinometer.seed = std::uint32_t(a.seed * 3 + 2);
    config.total_station.pose_keyed_noise = true;
    config.inclinometer.pose_keyed_noise = true;
    sim::BenchConfig bench;
    bench.seed = a.seed;
    auto rec = sim::simulateBench(bench);  // for truth.json (the truth, the noise model, the floor)
    if (!rec) {
      log::error("sim", rec.message());
      return 1;
    }
    const std::string out = a.out.empty() ? (std::filesystem::temp_directory_path() / ("tsattitude-bench-" + std::to_string(a.seed))).string() : a.out;
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    truth_path = std::filesystem::absolute(std::filesystem::path(out) / "truth.json").string();
    if (auto s = writeFileAtomically(truth_path, sim::truthJson(*rec)); !s) {
      log::error("sim", s.message());
      return 1;
    }
    world = std::make_unique<sim::BenchWorld>(bench.truth);
    if (a.motion) {
      if (auto s = sim::writeBench(*rec, out); !s) {
        log::error("sim", s.message());
        return 1;
      }
      moving = std::make_unique<sim::MovingBenchWorld>(*world, a.motion_config, monotonicNowNs());
      motion_truth_path = std::filesystem::absolute(std::filesystem::path(out) / "motion-truth.jsonl").string();
      motion_truth = std::fopen(motion_truth_path.c_str(), "w");
      if (motion_truth == nullptr) {
        log::error("sim", motion_truth_path + ": cannot write");
        return 1;
      }
    }
  }
  struct sigaction sa{};
  sa.sa_handler = onSignal;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  MoveFaults move_faults;  // (before the instruments: their threads, which call it, stop first)
  sim::SimulatedInstruments instruments(config, moving ? static_cast<const sim::InstrumentWorld*>(moving.get())
                                                      : static_cast<const sim::InstrumentWorld*>(world.get()));
  instruments.table().setMoveHook([&move_faults](std::uint64_t move) {
    std::lock_guard<std::mutex> lock(move_faults.mutex);
    auto [first, last] = move_faults.due.equal_range(move);
    for (auto it = first; it != last; ++it) {
      log::info("sim", "at move " + std::to_string(move) + ":");
      move_faults.run(it->second);
    }
    move_faults.due.erase(first, last);
  });
  if (auto s = instruments.start(); !s) {
    log::error("sim", s.message());
    return 1;
  }
  std::unique_ptr<sim::SimCamera> camera;
  if (a.bench) {
    sim::SimCameraConfig cc;
    cc.width = world->truth().width_px;
    cc.height = world->truth().height_px;
    cc.seed = a.seed * 3 + 3;
    cc.frame_rate_hz = a.camera_fps;  // a pose waits for frames exposed after it settled: less waiting
    cc.mono16 = true;  // the spot (2e5 e⁻, σ 1.5 px: ≈ 14000 e⁻ at its peak) fits Mono16 at 1 e⁻/DN unsaturated
    sim::BenchWorld* w = world.get();
    sim::TableMotion* motion = &instruments.tableMotion();
    const sim::MovingBenchWorld* mv = moving.get();
    auto cam = sim::SimCamera::create(cc, [w, motion, mv](MonoNs t) -> std::optional<sim::SpotTruth> {
      const auto uv = mv ? mv->spot(t) : w->spot(motion->angles(t));
      if (!uv) return std::nullopt;
      sim::SpotTruth s;
      s.u_px = uv->x();
      s.v_px = uv->y();
      return s;
    });
    if (!cam) {
      log::error("sim", cam.message());
      return 1;
    }
    camera = std::move(*cam);
    // The frame's noise: keyed by the pose and the frame's index since the table's profile completed there (runs on
    // the fake camera's thread only, so the count needs no lock).
    struct FrameCount {
      std::uint64_t epoch = ~std::uint64_t{0};
      std::uint64_t index = 0;
    };
    auto count = std::make_shared<FrameCount>();
    const std::uint64_t seed = a.seed;
    const std::uint64_t period = std::uint64_t(std::max(0, a.camera_noise_period));
    camera->setNoiseSeedFunction([motion, count, seed, period](MonoNs t) -> std::optional<std::uint64_t> {
      const auto d = motion->demand(t);
      if (d.epoch != count->epoch) count->epoch = d.epoch, count->index = 0;
      if (!d.complete) return std::nullopt;
      const std::uint64_t k = count->index++;
      return sim::poseNoiseKey(seed, d.angles, 3, period > 0 ? k % period : k);
    });
    if (auto s = camera->start(); !s) {
      log::error("sim", s.message());
      return 1;
    }
  }
  if (a.bench) {
    auto j = nlohmann::json::parse(instruments.describeJson());
    j["camera"] = "aravis:" + camera->address();
    j["camera_serial"] = camera->config().serial;
    j["truth"] = truth_path;
    j["time_scale"] = a.time_scale;
    // When the instruments measure (docs/daemon.md "Timing"): the station and the inclinometer take their reading
    // when a request arrives; the camera stamps a frame with the host's wall clock as its exposure ends.
    j["instrument_timing"] = "request";
    j["camera_clock"] = "realtime";
    j["camera_marks"] = "exposure_end";
    j["seed"] = a.seed;
    if (moving) {
      j["motion_truth"] = motion_truth_path;
      j["calibration"] = std::filesystem::absolute(std::filesystem::path(truth_path).parent_path() / "truth-calibration.yaml").string();
    }
    std::cout << j.dump() << std::endl;
  } else {
    std::cout << instruments.describeJson() << std::endl;
  }
  // The control FIFO (opened read-write so that a writer closing it never gives EOF).
  UniqueFd control;
  std::string control_buffer;
  if (!a.control.empty()) {
    ::unlink(a.control.c_str());
    if (::mkfifo(a.control.c_str(), 0600) != 0) {
      log::error("sim", a.control + ": mkfifo: " + std::strerror(errno));
      return 1;
    }
    control.reset(::open(a.control.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC));
    if (!control.valid()) {
      log::error("sim", a.control + ": open: " + std::strerror(errno));
      return 1;
    }
  }
  auto command = [&](const std::string& text) {
    std::istringstream in(text);
    std::string c;
    in >> c;
    auto number = [&in](double fallback) {
      std::string v;
      if (!(in >> v)) return fallback;
      if (v == "nan") return std::nan("");
      char* end = nullptr;
      const double d = std::strtod(v.c_str(), &end);
      return end && *end == 0 ? d : fallback;
    };
    if (c == "at-move") {
      std::uint64_t move = 0;
      std::string rest;
      if (!(in >> move) || !std::getline(in >> std::ws, rest) || rest.empty() || move == 0) {
        log::warning("sim", a.control + ": '" + text + "': at-move wants a move number (1…) and a command");
        return;
      }
      const std::uint64_t done = instruments.table().moves();
      if (move <= done) {
        log::warning("sim", a.control + ": '" + text + "': the table has made " + std::to_string(done) +
                                " moves already; not scheduled");
        return;
      }
      move_faults.due.emplace(move, rest);
      log::info("sim", "scheduled: " + text);
      return;
    } else if (c == "lock-lost") {
      instruments.totalStation().loseLock();
    } else if (c == "lock-lost-after") {
      instruments.totalStation().loseLockAfter(int(number(1)));
    } else if (c == "spot-hidden" && world) {
      world->setSpotHidden(true);
    } else if (c == "spot-shown" && world) {
      world->setSpotHidden(false);
    } else if (c == "interlock-open") {
      instruments.table().holdInterlockOpen(true);
    } else if (c == "interlock-trip") {
      instruments.table().tripInterlock();
    } else if (c == "interlock-release") {
      instruments.table().holdInterlockOpen(false);
    } else if (c == "inclinometer-silent") {
      instruments.inclinometer().setSilent(true);
    } else if (c == "inclinometer-back") {
      instruments.inclinometer().setSilent(false);
    } else if (c == "station-hangup") {
      instruments.totalStation().hangUp(int(number(-1)));
    } else if (c == "inclinometer-hangup") {
      instruments.inclinometer().hangUp(int(number(-1)));
    } else if (c == "station-back") {
      instruments.totalStation().comeBack();
    } else if (c == "inclinometer-plugged") {
      instruments.inclinometer().comeBack();
    } else if (c == "station-garbled" || c == "station-clean") {
      instruments.totalStation().setGarbled(c == "station-garbled");
    } else if (c == "inclinometer-garbled" || c == "inclinometer-clean") {
      instruments.inclinometer().setGarbled(c == "inclinometer-garbled");
    } else if (c == "station-silent" || c == "station-talk") {
      instruments.totalStation().setSilent(c == "station-silent");
    } else if (c == "inclinometer-offset") {
      const double x = number(0), y = number(0);
      instruments.inclinometer().setOffsetDeg(x, y);
    } else if (c == "station-override" && moving) {
      const double d = number(std::nan("")), hz = number(std::nan("")), v = number(std::nan(""));
      moving->overrideStation(d, hz, v);
    } else if (c == "station-normal" && moving) {
      moving->overrideStation(std::nan(""), std::nan(""), std::nan(""));
    } else if (c == "station-knock") {
      const double dn = number(0), de = number(0), dh = number(0), turn = number(0);
      instruments.totalStation().knock(dn * 1e-3, de * 1e-3, dh * 1e-3, turn * 3.14159265358979323846 / 180 / 3600);
    } else if (c == "station-aim") {
      std::string prism;
      in >> prism;
      if (!instruments.totalStation().aimAt(prism)) {
        log::warning("sim", a.control + ": no reference prism '" + prism + "'");
        return;
      }
    } else if (c == "camera-stop" && camera) {
      camera->stop();
    } else if (c == "camera-start" && camera) {
      if (auto s = camera->start(); !s) log::error("sim", s.message());
    } else if (c == "camera-packet-loss" && camera) {
      camera->setPacketLossRatio(number(0));
    } else {
      log::warning("sim", a.control + ": unknown command '" + text + "'");
      return;
    }
    log::info("sim", "fault: " + text);
  };
  move_faults.run = command;  // (only called for commands scheduled below, so set before any is)
  while (!g_stop) {
    if (control.valid()) {
      char buf[256];
      ssize_t got;
      while ((got = ::read(control.get(), buf, sizeof buf)) > 0) control_buffer.append(buf, size_t(got));
      for (size_t nl; (nl = control_buffer.find('\n')) != std::string::npos;) {
        std::string line(trim(std::string_view(control_buffer).substr(0, nl)));
        control_buffer.erase(0, nl + 1);
        if (line.empty()) continue;
        std::lock_guard<std::mutex> lock(move_faults.mutex);
        command(line);
      }
    }
    ::poll(nullptr, 0, 10);  // the simulators run on their own threads
    if (motion_truth) {
      const MonoNs t = monotonicNowNs();
      const sim::MotionTruth m = moving->truth(t);
      std::fprintf(motion_truth, "{\"mono_ns\":%lld,\"ypr_deg\":[%.10f,%.10f,%.10f],\"nenh_m\":[%.7f,%.7f,%.7f]}\n",
                   static_cast<long long>(t), m.ypr_deg[0], m.ypr_deg[1], m.ypr_deg[2], m.nenh_m[0], m.nenh_m[1],
                   m.nenh_m[2]);
      std::fflush(motion_truth);
    }
  }
  if (camera) camera->stop();
  instruments.stop();
  if (motion_truth) std::fclose(motion_truth);
  if (!a.control.empty()) ::unlink(a.control.c_str());
  return 0;
}

std::function<int()> setupDevices(CLI::App& app) {
  auto a = std::make_shared<DevicesArgs>();
  CLI::App* cmd = app.add_subcommand("devices", "simulated instruments speaking their real bytes (pty and TCP)");
  cmd->add_option("--config", a->config_path, "SIM.yaml (keys in docs/simulator.md)")->check(CLI::ExistingFile);
  cmd->add_flag("--bench", a->bench, "the whole virtual bench: instruments and camera following one truth");
  cmd->add_option("--seed", a->seed, "with --bench: the instruments' noise seed");
  cmd->add_option("--time-scale", a->time_scale, "with --bench: run K times faster (K >= 1)")
      ->check(CLI::Range(1.0, 1000.0));
  cmd->add_option("--camera-noise-period", a->camera_noise_period,
                  "with --bench: the frames at a pose cycle through P noise realisations (P = the frames a pose "
                  "averages: any P consecutive frames are then the same images)")
      ->check(CLI::Range(0, 1000));
  cmd->add_option("--camera-fps", a->camera_fps, "with --bench: the camera's frame rate (default 100)")
      ->check(CLI::Range(1.0, 400.0));
  cmd->add_option("--control", a->control, "a FIFO to create and read fault commands from (docs/simulator.md)");
  cmd->add_flag("--motion", a->motion, "with --bench: the sensor moves by itself along a slow smooth trajectory");
  cmd->add_option("--motion-amplitude-deg", a->motion_config.amplitude_deg, "with --motion: the table's largest swing")
      ->check(CLI::Range(0.0, 10.0));
  cmd->add_option("--motion-period-s", a->motion_config.period_s, "with --motion: the slowest axis' period")
      ->check(CLI::Range(1.0, 1e6));
  cmd->add_option("--out", a->out, "with --bench: folder for truth.json (default /tmp/tsattitude-bench-SEED)");
  return [a] { return runDevices(*a); };
}

}  // namespace

TSATTITUDE_REGISTER_COMMAND(setupDevices);

}  // namespace tsattitude::cli
