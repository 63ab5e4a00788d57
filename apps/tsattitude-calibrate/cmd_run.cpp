// tsattitude-calibrate run --config BENCH.yaml [--resume] [--plan paper|roll]: the bench run (docs/calibration.md
// "The bench run"). Reads BENCH.yaml, opens the instruments, and drives the acquire module (tsattitude/acquire/): the
// plan and verification poses, each taken (acquire::Acquisition) into one fsync'ed journal row, then the solve, the
// verification, the report and the calibration file (atomically), and one JSON line on stdout.
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "command.h"
#include "utc_label.h"
#include "sensor_option.h"
#include "tsattitude/base/file.h"
#include "tsattitude/acquire/acquisition.h"
#include "tsattitude/acquire/run.h"
#include "tsattitude/calib/journal.h"
#include "tsattitude/calib/plan.h"
#include "tsattitude/calib/plan_duration.h"
#include "tsattitude/camera/frame_source.h"
#include "tsattitude/devices/acl.h"
#include "tsattitude/devices/geocom.h"
#include "tsattitude/devices/inclinometer.h"
#include "tsattitude/serial/serial_port.h"
#include "tsattitude/serial/tcp_client.h"

namespace tsattitude::cli {
namespace {

struct BenchConfigFile {
  std::string path, text;
  std::string station_port, inclinometer_port, inclinometer_protocol = "jewell-ascii", table, table_framing = "line";
  int station_baud = 19200, inclinometer_baud = 9600;
  std::string camera, sensor, journal = "journal.csv", calibration = "calibration.yaml", report = "report.html";
  int frames = 5, station_samples = 3, inclinometer_samples = 3, steady_tries = 5, pose_tries = 2;
  double station_window_rad = 2.0e-5, inclinometer_window_rad = 2.0e-4, settle_timeout_s = 60;
  int verification_count = 27;
  std::uint64_t seed = 1;
  double settle_tolerance_deg = 0.0003, settle_hold_s = 0.3;
  int spot_radius_px = 12;  // the spot finder's analysis window half-size (SpotFinderConfig::max_radius_px)
};

std::string folderOf(const std::string& p) {
  const auto s = p.rfind('/');
  return s == std::string::npos ? "." : p.substr(0, s);
}
std::string resolve(const std::string& base, const std::string& p) {
  return p.empty() || p[0] == '/' ? p : base + "/" + p;
}

Result<BenchConfigFile> loadBenchConfig(const std::string& path) {
  BenchConfigFile c;
  c.path = path;
  auto text = readFile(path);
  if (!text) return text.error();
  c.text = *text;
  try {
    const YAML::Node n = YAML::Load(c.text);
    auto str = [&](const YAML::Node& parent, const char* key, std::string& out) {
      if (parent && parent[key]) out = parent[key].as<std::string>();
    };
    if (!n["format"] || n["format"].as<std::string>() != "tsattitude-bench/1") {
      return makeError(path + ": format: expected tsattitude-bench/1");
    }
    for (const auto& kv : n) {
      static const char* known[] = {"format", "total_station", "inclinometer", "table", "camera", "sensor", "journal",
                                    "calibration", "report", "acquisition", "verification_count", "seed"};
      const auto k = kv.first.as<std::string>();
      if (std::find_if(std::begin(known), std::end(known), [&](const char* s) { return k == s; }) == std::end(known)) {
        return makeError(path + ":" + std::to_string(kv.first.Mark().line + 1) + ": unknown key '" + k + "'");
      }
    }
    str(n["total_station"], "port", c.station_port);
    if (n["total_station"] && n["total_station"]["baud"]) c.station_baud = n["total_station"]["baud"].as<int>();
    str(n["inclinometer"], "port", c.inclinometer_port);
    str(n["inclinometer"], "protocol", c.inclinometer_protocol);
    if (n["inclinometer"] && n["inclinometer"]["baud"]) c.inclinometer_baud = n["inclinometer"]["baud"].as<int>();
    str(n["table"], "address", c.table);
    str(n["table"], "framing", c.table_framing);
    str(n["camera"], "source", c.camera);
    if (n["sensor"]) c.sensor = n["sensor"].as<std::string>();
    if (n["journal"]) c.journal = n["journal"].as<std::string>();
    if (n["calibration"]) c.calibration = n["calibration"].as<std::string>();
    if (n["report"]) c.report = n["report"].as<std::string>();
    if (n["verification_count"]) c.verification_count = n["verification_count"].as<int>();
    if (n["seed"]) c.seed = n["seed"].as<std::uint64_t>();
    if (const auto a = n["acquisition"]) {
      if (a["frames"]) c.frames = a["frames"].as<int>();
      if (a["station_samples"]) c.station_samples = a["station_samples"].as<int>();
      if (a["inclinometer_samples"]) c.inclinometer_samples = a["inclinometer_samples"].as<int>();
      if (a["steady_tries"]) c.steady_tries = a["steady_tries"].as<int>();
      if (a["station_window_rad"]) c.station_window_rad = a["station_window_rad"].as<double>();
      if (a["inclinometer_window_rad"]) c.inclinometer_window_rad = a["inclinometer_window_rad"].as<double>();
      if (a["settle_timeout_s"]) c.settle_timeout_s = a["settle_timeout_s"].as<double>();
      if (a["settle_tolerance_deg"]) c.settle_tolerance_deg = a["settle_tolerance_deg"].as<double>();
      if (a["settle_hold_s"]) c.settle_hold_s = a["settle_hold_s"].as<double>();
      if (a["spot_radius_px"]) c.spot_radius_px = a["spot_radius_px"].as<int>();
    }
  } catch (const YAML::Exception& e) {
    return makeError(path + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  if (c.station_port.empty()) return makeError(path + ": total_station.port is required");
  if (c.inclinometer_port.empty()) return makeError(path + ": inclinometer.port is required");
  if (c.table.empty()) return makeError(path + ": table.address is required");
  if (c.camera.empty()) return makeError(path + ": camera.source is required");
  if (c.frames < 1 || c.station_samples < 1 || c.inclinometer_samples < 1) {
    return makeError(path + ": acquisition: frames and sample counts must be at least 1");
  }
  const std::string base = folderOf(path);
  c.journal = resolve(base, c.journal);
  c.calibration = resolve(base, c.calibration);
  c.report = resolve(base, c.report);
  c.sensor = resolve(base, c.sensor);
  return c;
}

acquire::AcquisitionSettings acquisitionSettings(const BenchConfigFile& c) {
  acquire::AcquisitionSettings a;
  a.frames = c.frames, a.station_samples = c.station_samples, a.inclinometer_samples = c.inclinometer_samples;
  a.steady_tries = c.steady_tries, a.pose_tries = c.pose_tries;
  a.station_window_rad = c.station_window_rad, a.inclinometer_window_rad = c.inclinometer_window_rad;
  a.settle_timeout_s = c.settle_timeout_s, a.settle_tolerance_deg = c.settle_tolerance_deg;
  a.settle_hold_s = c.settle_hold_s, a.spot_radius_px = c.spot_radius_px;
  return a;
}

int failRun(const std::string& message) {
  std::cerr << "tsattitude-calibrate run: " << message << "\n";
  return 1;
}

struct RunArgs {
  std::string config, plan = "paper";
  bool resume = false;
};

Result<std::unique_ptr<serial::ByteTransport>> openLink(const std::string& port, int baud) {
  if (!port.empty() && port[0] != '/') {
    auto hp = serial::parseHostPort(port);
    if (!hp) return hp.error();
    return std::unique_ptr<serial::ByteTransport>(std::make_unique<serial::TcpClient>(hp->host, hp->port));
  }
  serial::SerialSettings s;
  s.baud = baud;
  return std::unique_ptr<serial::ByteTransport>(std::make_unique<serial::SerialPort>(port, s));
}

// The instruments, named as the daemon's configuration names them; the camera started.
struct Instruments {
  std::unique_ptr<devices::GeoComTotalStation> station;
  std::unique_ptr<devices::SerialInclinometer> inclinometer;
  std::unique_ptr<devices::AclTable> table;
  std::unique_ptr<camera::FrameSource> camera;
};

Result<Instruments> openInstruments(const BenchConfigFile& c) {
  Instruments in;
  auto ts_link = openLink(c.station_port, c.station_baud);
  if (!ts_link) return makeError("total station: " + ts_link.message());
  in.station = std::make_unique<devices::GeoComTotalStation>(std::move(*ts_link), devices::GeoComOptions{});
  auto inc_link = openLink(c.inclinometer_port, c.inclinometer_baud);
  if (!inc_link) return makeError("inclinometer: " + inc_link.message());
  devices::InclinometerOptions io;
  auto proto = devices::parseInclinometerProtocol(c.inclinometer_protocol);
  if (!proto) return proto.error();
  io.protocol = *proto;
  in.inclinometer = std::make_unique<devices::SerialInclinometer>(std::move(*inc_link), io);
  auto table_link = openLink(c.table, 0);
  if (!table_link) return makeError("table: " + table_link.message());
  auto framing = devices::makeAclFraming(c.table_framing);
  if (!framing) return makeError(c.path + ": table.framing: line or prefixed");
  in.table = std::make_unique<devices::AclTable>(std::move(*table_link), std::move(framing));
  auto cam = acquire::openStartedCamera(c.camera);
  if (!cam) return cam.error();
  in.camera = std::move(*cam);
  return in;
}

// On a terminal one updating line (a failed pose keeps its line); otherwise one log line a pose.
void printProgress(const acquire::PoseProgress& p, bool tty) {
  const bool failed = p.row->failed();
  char line[256];
  std::snprintf(line, sizeof line,
                "pose %d of %d  alpha %6.2f beta %6.2f gamma %6.2f  elapsed %.0f s  remaining %.0f s  faults %d%s%s", p.k,
                p.total, p.pose->pose.alpha_deg, p.pose->pose.beta_deg, p.pose->pose.gamma_deg, p.elapsed_s,
                p.remaining_s, p.faults, failed ? "  FAILED: " : "", failed ? p.row->reason.c_str() : "");
  if (tty) {
    std::fprintf(stderr, "\r\033[K%s", line);
    if (failed) std::fprintf(stderr, "\n");
  } else {
    std::fprintf(stderr, "%s\n", line);
  }
}

int runBench(const RunArgs& a) {
  auto cfg = loadBenchConfig(a.config);
  if (!cfg) return failRun(cfg.message());
  const auto& c = *cfg;
  auto sensor = loadSensor(c.sensor);
  if (!sensor) return failRun(sensor.message());

  const auto poses = acquire::runPoses(a.plan, c.seed, c.verification_count);
  std::vector<calib::PlanPose> pp;
  for (const auto& p : poses) pp.push_back(p.pose);
  const auto duration = calib::predictDuration(pp, calib::BenchTiming{});
  std::fprintf(stderr, "plan %s: %zu poses, predicted %.1f min at the table's nominal 20 deg/s, 40 deg/s2\n",
               a.plan.c_str(), poses.size(), duration.total_s() / 60);

  const calib::JournalHeader header{a.plan, acquire::configIdentity(c.path, c.text),
                                    {"seed: " + std::to_string(c.seed), "started: " + nowUtcLabel()}};
  auto journal = acquire::openJournal(c.journal, header, a.resume);
  if (!journal) return failRun(journal.message());
  auto in = openInstruments(c);
  if (!in) return failRun(in.message());
  if (auto s = in->table->enable(); !s) return failRun("table: " + s.message());
  if (auto s = in->station->startTracking(); !s) {
    std::fprintf(stderr, "total station: %s (re-acquired at the first pose)\n", s.message().c_str());
  }

  acquire::Acquisition acquisition(acquisitionSettings(c), *in->station, *in->inclinometer, *in->table, *in->camera);
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  const Status acquired = acquire::acquirePoses(acquisition, *journal, poses, {c.journal, c.inclinometer_port},
                                              [tty](const acquire::PoseProgress& p) { printProgress(p, tty); });
  if (acquired && tty) std::fprintf(stderr, "\n");
  (void)in->camera->stop();
  if (!acquired) return failRun(acquired.message());

  auto summary = acquire::solveAndWrite(journal->rows(), *sensor, {c.journal, c.calibration, c.report}, nowUtcLabel());
  if (!summary) return failRun(summary.message());
  if (!summary->verification_error.empty()) {
    std::fprintf(stderr, "verification: %s\n", summary->verification_error.c_str());
  }
  std::printf("%s\n", acquire::summaryJson(*summary).c_str());
  return 0;
}

std::function<int()> setupRun(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "the bench run: drive the table, record the journal, solve, verify");
  cmd->add_option("--config", a->config, "BENCH.yaml (docs/calibration.md)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--plan", a->plan, "paper or roll")->check(CLI::IsMember({"paper", "roll"}));
  cmd->add_flag("--resume", a->resume, "continue an interrupted run from its journal");
  return [a] { return runBench(*a); };
}

}  // namespace

TSATTITUDE_REGISTER_COMMAND(setupRun);

}  // namespace tsattitude::cli
