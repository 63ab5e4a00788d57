// tsattitude-calibrate run --config BENCH.yaml [--resume] [--plan paper|roll]: the bench run (docs/calibration.md
// "The bench run"). Drives the three-axis table through the plan, at each pose waits for the settle check, makes
// sure the total station is locked (FineAdjust + LockIn when not), takes steady station and inclinometer readings
// and N camera frames (centroids combined with median/MAD rejection), and appends one fsync'ed journal row. A pose
// that fails is journalled with its reason and the run goes on; a table that will not move ends the run with a
// message. Then random verification poses, the solve, the verification, the report and the calibration file
// (atomically).
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <random>
#include <string>
#include <thread>

#include "command.h"
#include "utc_label.h"
#include "sensor_option.h"
#include "tsattitude/base/file.h"
#include "tsattitude/calib/calibrate.h"
#include "tsattitude/calib/journal.h"
#include "tsattitude/calib/plan.h"
#include "tsattitude/calib/plan_duration.h"
#include "tsattitude/calib/report.h"
#include "tsattitude/calib/verify.h"
#include "tsattitude/camera/frame_source.h"
#include "tsattitude/devices/acl.h"
#include "tsattitude/devices/geocom.h"
#include "tsattitude/devices/inclinometer.h"
#include "tsattitude/formats/calibration.h"
#include "tsattitude/serial/serial_port.h"
#include "tsattitude/serial/tcp_client.h"
#include "tsattitude/spot/spot_finder.h"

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

std::string configIdentity(const BenchConfigFile& c) {
  return c.path + " (hash " + std::to_string(std::hash<std::string>{}(c.text)) + ")";
}

struct Stats {
  double mean = 0, spread = 0;
};
// Summed in sorted order, so that the same samples taken in another order give the same bits (a resumed run).
Stats stats(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  Stats s;
  if (x.empty()) return s;
  for (double v : x) s.mean += v;
  s.mean /= double(x.size());
  if (x.size() > 1) {
    double q = 0;
    for (double v : x) q += (v - s.mean) * (v - s.mean);
    s.spread = std::sqrt(q / double(x.size() - 1));
  }
  return s;
}
double median(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  const size_t n = x.size();
  return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

struct Pose {
  int index = 0;
  calib::PlanPose pose;
};

class Bench {
 public:
  Bench(const BenchConfigFile& c, devices::GeoComTotalStation& ts, devices::SerialInclinometer& inc,
        devices::AclTable& table, camera::FrameSource& cam)
      : c_(c), ts_(ts), inc_(inc), table_(table), cam_(cam) {
    spot::SpotFinderConfig sc;
    sc.track = false;
    sc.max_radius_px = c.spot_radius_px;
    finder_ = std::make_unique<spot::SpotFinder>(sc);
  }

  // Error: the run cannot go on (the table will not move). A failed pose is a row with flags "failed".
  Result<calib::JournalRow> take(const Pose& p) {
    last_inclinometer_silent_ = false;
    calib::JournalRow row;
    row.pose = p.index;
    auto& o = row.observation;
    o.step = p.pose.step;
    o.alpha_deg = p.pose.alpha_deg;
    o.beta_deg = p.pose.beta_deg;
    o.gamma_deg = p.pose.gamma_deg;
    std::string flags;
    auto fail = [&](const std::string& why) {
      row.flags = flags.empty() ? "failed" : "failed|" + flags;
      row.reason = why;
      return row;
    };
    for (int attempt = 0; attempt < c_.pose_tries; ++attempt) {
      if (attempt > 0) flags += flags.empty() ? "retried" : "|retried";
      if (auto s = move(p.pose); !s) return s.error();
      // The station: locked, else re-acquire (FineAdjust + LockIn) and go on with this try's readings. Regaining
      // the lock does not use up a try: a lock lost during the last try's readings is seen at the next try's check,
      // and that try must still take the pose (it used to end the pose as "lock not regained" with the lock back).
      auto lock = ts_.lockStatus();
      if (!lock || *lock != devices::LockStatus::kLockedIn) {
        flags += flags.empty() ? "relocked" : "|relocked";
        if (auto s = ts_.startTracking(); !s) {
          if (attempt + 1 < c_.pose_tries) continue;
          return fail("lock not regained: " + s.message());
        }
      }
      // Steady station angles.
      std::vector<double> hz, v, d;
      bool steady = false;
      std::string why;
      for (int t = 0; t < c_.steady_tries && !steady; ++t) {
        hz.clear(), v.clear(), d.clear();
        for (int k = 0; k < c_.station_samples; ++k) {
          auto m = ts_.measure();
          if (!m || !m->distance_valid) {
            why = m ? "no distance (return code " + std::to_string(m->return_code) + ")" : m.message();
            break;
          }
          hz.push_back(m->hz_rad), v.push_back(m->v_rad), d.push_back(m->slope_distance_m);
        }
        if (int(hz.size()) != c_.station_samples) continue;
        steady = stats(hz).spread <= c_.station_window_rad && stats(v).spread <= c_.station_window_rad;
        if (!steady) why = "station angles not steady within " + std::to_string(c_.station_window_rad) + " rad";
      }
      if (!steady) {
        if (attempt + 1 < c_.pose_tries) continue;
        return fail("total station: " + why);
      }
      // Steady inclinometer.
      std::vector<double> eta, mu;
      steady = false;
      bool silent = false;  // no reply: the sensor is silent, further tries would only wait their timeouts
      for (int t = 0; t < c_.steady_tries && !steady && !silent; ++t) {
        eta.clear(), mu.clear();
        for (int k = 0; k < c_.inclinometer_samples; ++k) {
          auto s = inc_.read();
          if (!s) {
            why = s.message();
            silent = why.find("no reply") != std::string::npos;
            break;
          }
          eta.push_back(s->eta_rad), mu.push_back(s->mu_rad);
        }
        if (int(eta.size()) != c_.inclinometer_samples) continue;
        steady = stats(eta).spread <= c_.inclinometer_window_rad && stats(mu).spread <= c_.inclinometer_window_rad;
        if (!steady) why = "readings not steady";
      }
      if (!steady) {
        last_inclinometer_silent_ = silent;
        return fail("inclinometer: " + why);
      }
      last_inclinometer_silent_ = false;
      // Frames exposed after the table settled: the first frame complete after the settle may have been exposed
      // before it (it was in flight), so it is skipped; and the frames combined are consecutive (a gap in the
      // camera's frame ids, a frame lost on the way, starts the count again).
      const MonoNs settled = monotonicNowNs();
      std::vector<double> us, vs;
      int seen = 0;
      bool skipped_first = false;
      std::uint64_t last_id = 0;
      const MonoNs deadline = settled + 10'000'000'000;
      while (seen < c_.frames && monotonicNowNs() < deadline) {
        auto f = cam_.nextFrame(2'000'000'000);
        if (!f) {
          why = "camera: " + f.message();
          continue;
        }
        if (!*f || (*f)->host_timestamp_ns < settled) continue;
        const std::uint64_t id = (*f)->device_frame_id;
        if (!skipped_first) {
          skipped_first = true;
          last_id = id;
          continue;
        }
        if (((id - last_id) & 0xFFFF) != 1) seen = 0, us.clear(), vs.clear();
        last_id = id;
        ++seen;
        const auto r = finder_->find((*f)->view());
        if (r.valid()) {
          us.push_back(r.u_px), vs.push_back(r.v_px);
        } else {
          why = "spot finder: " + r.flagsText();
        }
      }
      const auto hs = stats(hz), vs_ = stats(v), ds = stats(d), es = stats(eta), ms = stats(mu);
      o.hz_rad = hs.mean, o.v_rad = vs_.mean, o.dist_m = ds.mean, o.eta_rad = es.mean, o.mu_rad = ms.mean;
      row.hz_spread_rad = hs.spread, row.v_spread_rad = vs_.spread, row.eta_spread_rad = es.spread,
      row.mu_spread_rad = ms.spread;
      if (o.step == formats::Step::kInclinometer) {
        row.flags = flags;
        return row;
      }
      if (us.empty()) {
        row.frames = seen;
        return fail("no spot in " + std::to_string(seen) + " frames" + (why.empty() ? "" : " (" + why + ")"));
      }
      // Median and MAD: a frame more than 5 robust σ (at least 0.5 px) from the median is rejected.
      const double mu_u = median(us), mu_v = median(vs);
      std::vector<double> dist;
      for (size_t i = 0; i < us.size(); ++i) dist.push_back(std::hypot(us[i] - mu_u, vs[i] - mu_v));
      const double limit = std::max(0.5, 5 * 1.4826 * median(dist));
      std::vector<double> ku, kv;
      for (size_t i = 0; i < us.size(); ++i) {
        if (dist[i] <= limit) ku.push_back(us[i]), kv.push_back(vs[i]);
      }
      if (ku.size() < us.size()) flags += flags.empty() ? "frames-rejected" : "|frames-rejected";
      const auto su = stats(ku), sv = stats(kv);
      o.has_spot = true, o.u_px = su.mean, o.v_px = sv.mean;
      row.u_spread_px = su.spread, row.v_spread_px = sv.spread;
      row.frames = int(ku.size());
      row.flags = flags;
      return row;
    }
    return fail("no try made (pose_tries " + std::to_string(c_.pose_tries) + ")");
  }
  // Whether the last take() failed because the inclinometer did not answer at all.
  bool inclinometerSilent() const { return last_inclinometer_silent_; }

 private:
  Status move(const calib::PlanPose& p) {
    const std::array<double, 3> demand{p.alpha_deg, p.beta_deg, p.gamma_deg};
    devices::SettleCriteria crit;
    crit.tolerance_deg = c_.settle_tolerance_deg;
    crit.hold_ns = MonoNs(c_.settle_hold_s * 1e9);
    for (int attempt = 0; attempt < 2; ++attempt) {
      Status s;
      for (int axis = 1; axis <= 3 && s.ok(); ++axis) s = table_.moveTo(axis, demand[size_t(axis - 1)]);
      if (s) {
        auto st = table_.waitSettled(0b111, demand, int(c_.settle_timeout_s * 1000), crit);
        if (st) return {};
        s = st.error();
      }
      if (attempt == 0) {
        // An opened interlock refuses demands: close it once (Interlock reset and close, position mode) and retry.
        if (auto e = table_.enable(); !e) {
          return makeError("table: " + s.message() + "; enabling again failed: " + e.message());
        }
        continue;
      }
      return makeError("table: " + s.message());
    }
    return {};
  }

  const BenchConfigFile& c_;
  devices::GeoComTotalStation& ts_;
  devices::SerialInclinometer& inc_;
  devices::AclTable& table_;
  camera::FrameSource& cam_;
  std::unique_ptr<spot::SpotFinder> finder_;
  bool last_inclinometer_silent_ = false;
};

// A silent inclinometer fails a pose (journalled with its reason); silent at this many poses in a row, the run ends
// with a message instead of failing every pose that is left (that last pose is not journalled: --resume takes it).
constexpr int kSilentPosesToStop = 3;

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

int runBench(const RunArgs& a) {
  auto cfg = loadBenchConfig(a.config);
  if (!cfg) return failRun(cfg.message());
  const auto& c = *cfg;
  auto sensor = loadSensor(c.sensor);
  if (!sensor) return failRun(sensor.message());

  // The poses: the plan, then the verification poses (random, seeded, index 1000 + k).
  std::vector<Pose> poses;
  const auto plan = calib::calibrationPlan(a.plan);
  for (size_t i = 0; i < plan.size(); ++i) poses.push_back({int(i), plan[i]});
  std::mt19937_64 rng(c.seed);
  std::uniform_real_distribution<double> ua(-15, 15), ub(-12, 12), ug(-10, 10);
  for (int k = 0; k < c.verification_count; ++k) {
    poses.push_back({1000 + k, {formats::Step::kVerification, ua(rng), ub(rng), ug(rng)}});
  }
  std::vector<calib::PlanPose> pp;
  for (const auto& p : poses) pp.push_back(p.pose);
  const auto duration = calib::predictDuration(pp, calib::BenchTiming{});
  std::fprintf(stderr, "plan %s: %zu poses, predicted %.1f min at the table's nominal 20 deg/s, 40 deg/s2\n",
               a.plan.c_str(), poses.size(), duration.total_s() / 60);

  const calib::JournalHeader header{a.plan, configIdentity(c), {"seed: " + std::to_string(c.seed), "started: " + nowUtcLabel()}};
  auto journal = a.resume ? calib::Journal::resume(c.journal, header) : calib::Journal::create(c.journal, header);
  if (!journal) return failRun(journal.message());
  const auto taken = journal->posesTaken();

  // Instruments, named as the daemon's configuration names them.
  auto ts_link = openLink(c.station_port, c.station_baud);
  if (!ts_link) return failRun("total station: " + ts_link.message());
  devices::GeoComTotalStation ts(std::move(*ts_link), devices::GeoComOptions{});
  auto inc_link = openLink(c.inclinometer_port, c.inclinometer_baud);
  if (!inc_link) return failRun("inclinometer: " + inc_link.message());
  devices::InclinometerOptions io;
  auto proto = devices::parseInclinometerProtocol(c.inclinometer_protocol);
  if (!proto) return failRun(proto.message());
  io.protocol = *proto;
  devices::SerialInclinometer inc(std::move(*inc_link), io);
  auto table_link = openLink(c.table, 0);
  if (!table_link) return failRun("table: " + table_link.message());
  auto framing = devices::makeAclFraming(c.table_framing);
  if (!framing) return failRun(c.path + ": table.framing: line or prefixed");
  devices::AclTable table(std::move(*table_link), std::move(framing));
  auto spec = camera::parseSourceSpec(c.camera);
  if (!spec) return failRun(spec.message());
  // A run killed a moment ago still holds the GigE Vision control privilege until its heartbeat times out (3 s by
  // default), so the camera is retried for up to 15 s before the run gives up.
  Result<std::unique_ptr<camera::FrameSource>> cam = makeError("camera: not opened");
  for (auto until = std::chrono::steady_clock::now() + std::chrono::seconds(15);;) {
    cam = camera::openFrameSource(*spec);
    Status started = cam ? (*cam)->start() : Status(cam.error());
    if (started) break;
    if (std::chrono::steady_clock::now() > until) return failRun("camera: " + started.message());
    cam = makeError("camera: not started");
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  if (auto s = table.enable(); !s) return failRun("table: " + s.message());
  if (auto s = ts.startTracking(); !s) std::fprintf(stderr, "total station: %s (re-acquired at the first pose)\n", s.message().c_str());

  Bench bench(c, ts, inc, table, **cam);
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  const auto t0 = std::chrono::steady_clock::now();
  int done = 0, todo = 0, faults = 0, silent_poses = 0;
  for (const auto& r : journal->rows()) faults += r.failed() ? 1 : 0;
  for (const auto& p : poses) todo += taken.count(p.index) ? 0 : 1;
  int k = 0;
  for (const auto& p : poses) {
    ++k;
    if (taken.count(p.index)) continue;
    auto row = bench.take(p);
    if (!row) {
      (void)(*cam)->stop();
      return failRun("pose " + std::to_string(k) + " of " + std::to_string(poses.size()) + ": " + row.message() +
                  " — the journal " + c.journal + " keeps every pose taken; fix the bench and run again with --resume");
    }
    silent_poses = bench.inclinometerSilent() ? silent_poses + 1 : 0;
    if (silent_poses >= kSilentPosesToStop) {
      (void)(*cam)->stop();
      return failRun("pose " + std::to_string(k) + " of " + std::to_string(poses.size()) + ": the inclinometer (" +
                  c.inclinometer_port + ") is silent at " + std::to_string(silent_poses) + " poses in a row (" +
                  row->reason + ") — the journal " + c.journal +
                  " keeps every pose taken; check its cable and power and run again with --resume");
    }
    if (auto s = journal->append(*row); !s) {
      (void)(*cam)->stop();
      return failRun("pose " + std::to_string(k) + " of " + std::to_string(poses.size()) + ": " + s.message() +
                  " — the run stops; the journal keeps every pose taken before; free space and run again with --resume");
    }
    ++done;
    if (row->failed()) ++faults;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double remaining = elapsed / done * (todo - done);
    char line[256];
    std::snprintf(line, sizeof line, "pose %d of %zu  alpha %6.2f beta %6.2f gamma %6.2f  elapsed %.0f s  remaining %.0f s  faults %d%s%s",
                  k, poses.size(), p.pose.alpha_deg, p.pose.beta_deg, p.pose.gamma_deg, elapsed, remaining, faults,
                  row->failed() ? "  FAILED: " : "", row->failed() ? row->reason.c_str() : "");
    if (tty) {
      std::fprintf(stderr, "\r\033[K%s", line);
      if (row->failed()) std::fprintf(stderr, "\n");
    } else {
      std::fprintf(stderr, "%s\n", line);
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  (void)(*cam)->stop();

  // Solve, verify, report, calibration file.
  const auto& rows = journal->rows();
  auto obs = calib::usableObservations(rows, false, c.journal);
  auto ver = calib::usableObservations(rows, true, c.journal);
  auto data = calib::prepareBenchData(obs, *sensor);
  if (!data) return failRun(data.message());
  auto solution = calib::calibrate(*data, *sensor, calib::SolveOptions{});
  if (!solution) return failRun(solution.message());
  solution->calibration.created = nowUtcLabel();
  calib::ReportInput report;
  report.observations_source = c.journal;
  report.solution = &*solution;
  report.sensor = &*sensor;
  report.robust = true;
  auto v = calib::verifyCalibration(solution->calibration, ver);
  if (v) {
    report.verification = *v;
    report.verification_source = c.journal + " (verification rows)";
  } else {
    std::fprintf(stderr, "verification: %s\n", v.message().c_str());
  }
  std::string faults_text;
  for (const auto& r : rows) {
    if (r.failed() || !r.flags.empty()) {
      faults_text += "pose " + std::to_string(r.pose) + ": " + r.flags + (r.reason.empty() ? "" : " — " + r.reason) + "\n";
    }
  }
  std::string html = calib::renderReport(report);
  if (!faults_text.empty()) {
    const auto at = html.rfind("</body>");
    std::string section = "<h2>Bench run faults</h2><pre>";
    for (char ch : faults_text) section += ch == '<' ? std::string("&lt;") : ch == '&' ? std::string("&amp;") : std::string(1, ch);
    section += "</pre>";
    if (at != std::string::npos) html.insert(at, section);
  }
  if (auto s = formats::writeCalibration(c.calibration, solution->calibration); !s) return failRun(s.message());
  if (auto s = writeFileAtomically(c.report, html); !s) return failRun(s.message());
  const auto& cal = solution->calibration;
  std::printf("{\"calibration\":\"%s\",\"report\":\"%s\",\"journal\":\"%s\",\"faults\":%d,\"beam_yaw_rad\":%.9g,"
              "\"verification_mean_abs_deg\":[%.6g,%.6g,%.6g]}\n",
              c.calibration.c_str(), c.report.c_str(), c.journal.c_str(), faults, cal.beam_yaw_rad,
              v ? v->mean_abs_rad.x() * 57.29577951308232 : -1.0, v ? v->mean_abs_rad.y() * 57.29577951308232 : -1.0,
              v ? v->mean_abs_rad.z() * 57.29577951308232 : -1.0);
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
