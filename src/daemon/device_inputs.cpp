#include "tsattitude/daemon/device_inputs.h"
#include "tsattitude/daemon/sample_timing.h"

#include <sys/eventfd.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "tsattitude/base/log.h"
#include "tsattitude/camera/frame_source.h"
#include "tsattitude/devices/geocom.h"
#include "tsattitude/devices/inclinometer.h"
#include "tsattitude/serial/serial_port.h"
#include "tsattitude/serial/tcp_client.h"
#include "tsattitude/spot/spot_finder.h"

namespace tsattitude::daemon {

namespace {

constexpr const char* kLog = "tsattituded";
constexpr double kPi = 3.14159265358979323846;
constexpr size_t kRing = 64;
// How often the station's lock is asked for besides the distance's return code.
constexpr MonoNs kLockCheckNs = 1'000'000'000;
// A camera that delivers nothing for this long is reported no_data (the source itself declares it lost later).
constexpr MonoNs kCameraSilentNs = 1'000'000'000;

// A path opens a serial port; HOST:PORT (not starting with '/') a TCP connection (a serial device server).
std::unique_ptr<serial::ByteTransport> openLink(const formats::SerialDeviceConfig& c) {
  if (!c.port.empty() && c.port[0] != '/') {
    auto hp = serial::parseHostPort(c.port);
    if (hp) return std::make_unique<serial::TcpClient>(hp->host, hp->port);
  }
  serial::SerialSettings s;
  s.baud = c.baud;
  return std::make_unique<serial::SerialPort>(c.port, s);
}

DeviceState fromDriver(devices::HealthState s) {
  switch (s) {
    case devices::HealthState::kNotConnected: return DeviceState::kNotConnected;
    case devices::HealthState::kNoData: return DeviceState::kNoData;
    case devices::HealthState::kOutOfRange: return DeviceState::kOutOfRange;
    case devices::HealthState::kDeviceError: return DeviceState::kDeviceError;
    case devices::HealthState::kGood: return DeviceState::kGood;
  }
  return DeviceState::kNotConnected;
}

// The driver's own health, with the failing call's message as the reason (it names the device and the code).
DeviceHealth driverHealth(const devices::DeviceBase& d, const std::string& message) {
  const devices::Health h = d.health();
  DeviceHealth out{fromDriver(h.state), h.error_code, message.empty() ? h.detail : message};
  // A failed call on a device that still counts as good (a timeout within stale_after): no data for now.
  if (out.state == DeviceState::kGood) out.state = DeviceState::kNoData;
  return out;
}

const char* spotReason(std::uint32_t flags) {
  if (flags & spot::kSpotNoSpot) return "no spot in the frame";
  if (flags & spot::kSpotSaturated) return "spot saturated";
  if (flags & spot::kSpotAmbiguous) return "spot ambiguous (a second spot or reflection)";
  if (flags & spot::kSpotEdge) return "spot at the image edge";
  return "spot not measurable";
}

std::string fmt(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

}  // namespace

DeviceInputs::DeviceInputs(const formats::DaemonConfig& config, FrameQueue& frames, LiveImage* image)
    : config_(config),
      frames_(frames),
      image_(image),
      station_source_(config.total_station.protocol + ":" + config.total_station.port),
      inclinometer_source_(config.inclinometer.protocol + ":" + config.inclinometer.port),
      camera_source_(config.camera.source),
      event_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)),
      station_set_up_(config.station) {
  inclinometer_ring_.items.resize(kRing);
  station_ring_.items.resize(kRing);
  station_.report.source = station_source_;
  inclinometer_.report.source = inclinometer_source_;
  camera_.report.source = camera_source_;
  for (Slot* s : {&station_, &inclinometer_, &camera_}) s->report.health = {DeviceState::kNotConnected, 0, "starting"};
}

DeviceInputs::~DeviceInputs() { stop(); }

Status DeviceInputs::start() {
  if (!event_.valid()) return makeError("devices: eventfd failed");
  spawn("total station", &DeviceInputs::stationThread);
  spawn("inclinometer", &DeviceInputs::inclinometerThread);
  spawn("camera", &DeviceInputs::cameraThread);
  return {};
}

void DeviceInputs::spawn(const char* name, void (DeviceInputs::*body)()) {
  size_t index;
  {
    std::lock_guard<std::mutex> lock(stop_mutex_);
    index = ended_.size();
    ended_.push_back(false);
    thread_names_.push_back(name);
  }
  threads_.emplace_back([this, body, index] {
    (this->*body)();
    std::lock_guard<std::mutex> lock(stop_mutex_);
    ended_[index] = true;
    stop_cv_.notify_all();  // under the lock: a waiting destructor cannot free the condition variable before
  });
}

bool DeviceInputs::stop(int budget_ms) {
  std::unique_lock<std::mutex> lock(stop_mutex_);
  stop_ = true;
  stop_cv_.notify_all();
  auto all_ended = [this] {
    for (bool e : ended_) {
      if (!e) return false;
    }
    return true;
  };
  if (budget_ms < 0) {
    stop_cv_.wait(lock, all_ended);
  } else {
    stop_cv_.wait_for(lock, std::chrono::milliseconds(budget_ms), all_ended);
  }
  std::vector<bool> ended = ended_;
  lock.unlock();
  std::string left;
  for (size_t i = 0; i < threads_.size(); ++i) {
    if (!threads_[i].joinable()) continue;
    if (ended[i]) {
      threads_[i].join();
      continue;
    }
    if (left.empty()) {
      std::lock_guard<std::mutex> handover(handover_mutex_);
      abandoned_ = true;
    }
    left += std::string(left.empty() ? "" : ", ") + thread_names_[i];
    threads_[i].detach();
  }
  if (left.empty()) return true;
  log::warning(kLog, "stopping without waiting for the " + left + " (still inside its driver after " +
                         std::to_string(budget_ms) + " ms: a device that does not answer); its courtesy commands are "
                         "skipped");
  return false;
}

bool DeviceInputs::pause(int ms) {
  std::unique_lock<std::mutex> lock(stop_mutex_);
  return !stop_cv_.wait_for(lock, std::chrono::milliseconds(ms), [this] { return stop_.load(); });
}

void DeviceInputs::signal() {
  const std::uint64_t one = 1;
  ssize_t n = ::write(event_.get(), &one, sizeof one);
  (void)n;  // EAGAIN: the counter is already set, the loop is awake anyway
}

void DeviceInputs::setHealth(Slot& slot, DeviceHealth health, std::uint32_t errors, const char* who) {
  if (abandoned_) return;  // the service is exiting without this thread
  bool changed;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    changed = slot.report.health.state != health.state || slot.report.health.reason != health.reason;
    slot.report.errors = errors;
    if (changed) slot.report.health = health;
  }
  if (!changed) return;
  if (health.state == DeviceState::kGood) {
    log::notice(kLog, std::string(who) + " " + slot.report.source + ": good");
  } else {
    log::warning(kLog, std::string(who) + " " + slot.report.source + ": " + toString(health.state) + ": " + health.reason);
  }
}

void DeviceInputs::drain(const std::function<void(const InclinometerSample&)>& on_inclinometer,
                         const std::function<void(const StationSample&)>& on_station) {
  std::uint64_t v;
  ssize_t n = ::read(event_.get(), &v, sizeof v);  // re-arm first: a push after this wakes the loop again
  (void)n;
  for (;;) {
    InclinometerSample inc;
    StationSample sta;
    bool have_inc = false, have_sta = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      have_inc = inclinometer_ring_.pop(&inc);
      have_sta = station_ring_.pop(&sta);
    }
    if (!have_inc && !have_sta) return;
    if (have_inc) on_inclinometer(inc);
    if (have_sta) on_station(sta);
  }
}

DeviceReport DeviceInputs::camera() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return camera_.report;
}
DeviceReport DeviceInputs::inclinometer() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return inclinometer_.report;
}
DeviceReport DeviceInputs::station() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return station_.report;
}

void DeviceInputs::setStation(const formats::StationConfig& station) {
  std::lock_guard<std::mutex> lock(check_mutex_);
  station_set_up_ = station;
  ++set_up_generation_;
  moved_ = false;
}

DeviceInputs::CheckCounts DeviceInputs::checkCounts() const {
  std::lock_guard<std::mutex> lock(check_mutex_);
  return counts_;
}

std::optional<ReferenceCheckReport> DeviceInputs::lastCheck() const {
  std::lock_guard<std::mutex> lock(check_mutex_);
  return last_check_;
}

bool DeviceInputs::runReferenceCheck(devices::GeoComTotalStation& ts, bool have_back, double back_hz_rad,
                                     double back_v_rad) {
  const formats::ReferenceCheckConfig& rc = *config_.reference_check;
  checking_ = true;
  const MonoNs t0 = monotonicNowNs();
  formats::StationConfig st;
  std::uint64_t generation;
  {
    std::lock_guard<std::mutex> lock(check_mutex_);
    st = station_set_up_;
    generation = set_up_generation_;
  }
  log::info(kLog, "reference check: turning to " + std::to_string(rc.control_points.size()) + " reference point(s)");
  (void)ts.stopTracking();  // TMC_STOP, LOCK off: the telescope turns freely
  std::string error;
  if (auto s = ts.setUserAtrState(true); !s) error = s.message();
  const Eigen::Vector4d set_up(st.north_m, st.east_m, st.height_m, st.hz_zero_azimuth_deg * kPi / 180);
  model::ControlPoints control;
  std::vector<model::FaceObservation> rows;
  std::vector<std::string> missing;
  for (const auto& p : rc.control_points) {
    if (!error.empty() || stop_) break;
    const model::ControlPoint c{p.north_m, p.east_m, p.height_m, p.target_height_m};
    control[p.point] = c;
    const auto predicted = model::predictObservation(set_up, st.instrument_height_m, c);
    const double hz = std::fmod(predicted.hz_v_d[0] + 2 * kPi, 2 * kPi), v = predicted.hz_v_d[1];
    for (int face = 1; face <= rc.faces; ++face) {
      const double to_hz = face == 1 ? hz : std::fmod(hz + kPi, 2 * kPi), to_v = face == 1 ? v : 2 * kPi - v;
      const std::string what = p.point + " face " + std::to_string(face) + ": ";
      Status s = ts.makePositioning(to_hz, to_v);
      if (!s) {
        error = what + s.message();
        break;
      }
      if (s = ts.fineAdjust(rc.search_rad, rc.search_rad); !s) {
        if (!devices::geocomIsNoTarget(ts.lastError().rc)) {
          error = what + s.message();  // the instrument failing is no evidence that the station moved
          break;
        }
        // Not at its predicted direction: the station moved more than the search range, or the prism is gone.
        missing.push_back(p.point);
        log::warning(kLog, "reference check: " + what + "not found: " + s.message());
        break;
      }
      if (s = ts.doMeasure(1, 1); !s) {  // TMC_DEF_DIST
        error = what + s.message();
        break;
      }
      auto m = ts.measure();
      (void)ts.doMeasure(3, 1);  // TMC_CLEAR
      if (!m || !m->distance_valid) {
        error = what + (m ? std::string("no distance") : m.message());
        break;
      }
      rows.push_back({p.point, face, std::fmod(m->hz_rad + 2 * kPi, 2 * kPi), m->v_rad, m->slope_distance_m, true});
    }
  }
  // Rows of a point not found on one face are left out; the point is reported as failed.
  std::vector<model::FaceObservation> complete;
  for (const auto& r : rows) {
    bool gone = false;
    for (const auto& m : missing) gone = gone || m == r.point;
    if (!gone) complete.push_back(r);
  }
  ReferenceCheckReport report;
  report.utc_ns = wallNowNs();
  auto reduced = model::reduceFaces(complete);
  if (!reduced && error.empty()) error = reduced.message();
  if (reduced) {
    model::ReferenceCheckOptions o;
    o.angle_sigma_rad = config_.noise.station_angle_sigma_arcsec * kPi / 180 / 3600;
    o.distance_sigma_m = config_.noise.distance_sigma_mm * 1e-3;
    o.distance_sigma_ppm = config_.noise.distance_sigma_ppm;
    o.instrument_height_m = st.instrument_height_m;
    if (st.sigma) {
      o.station_sigma = Eigen::Vector4d(st.sigma->north_m, st.sigma->east_m, st.sigma->height_m,
                                        st.sigma->hz_zero_azimuth_arcsec * kPi / 180 / 3600);
    }
    o.hz_tolerance_rad = rc.hz_arcsec * kPi / 180 / 3600;
    o.v_tolerance_rad = rc.v_arcsec * kPi / 180 / 3600;
    o.distance_tolerance_m = rc.distance_mm * 1e-3;
    o.k_sigma = rc.k_sigma;
    report.result = model::checkReferences(set_up, control, *reduced, o);
  }
  for (const auto& m : missing) {
    model::ReferencePointCheck c;
    c.point = m;
    c.passed = false;
    c.why = "prism not found within ±" + fmt(rc.search_rad) + " rad of its predicted direction";
    report.result.points.push_back(c);
    report.result.passed = false;
  }
  report.error = error;
  report.passed = error.empty() && report.result.passed;
  // Back to the sensor's prism, and tracking again.
  bool tracking = false;
  if (have_back) {
    if (auto s = ts.makePositioning(back_hz_rad, back_v_rad); !s) {
      log::warning(kLog, "reference check: could not turn back to the sensor's prism: " + s.message());
    }
  }
  if (auto s = ts.startTracking(); s) {
    tracking = true;
  } else {
    log::warning(kLog, "reference check: tracking not set up again yet: " + s.message());
  }
  report.duration_s = (monotonicNowNs() - t0) * 1e-9;
  std::string summary;
  for (const auto& c : report.result.points) {
    char b[200];
    std::snprintf(b, sizeof b, "%s%s ΔHz %.1f″ ΔV %.1f″ Δd %.1f mm%s%s", summary.empty() ? "" : "; ", c.point.c_str(),
                  c.dhz_rad * 180 / kPi * 3600, c.dv_rad * 180 / kPi * 3600, c.dd_m * 1000, c.passed ? "" : ": ",
                  c.why.c_str());
    summary += b;
  }
  if (report.result.has_shift) {
    char b[160];
    std::snprintf(b, sizeof b, "; implied station shift N %.1f E %.1f H %.1f mm, turn %.1f″", report.result.shift[0] * 1000,
                  report.result.shift[1] * 1000, report.result.shift[2] * 1000, report.result.shift[3] * 180 / kPi * 3600);
    summary += b;
  }
  {
    std::lock_guard<std::mutex> lock(check_mutex_);
    ++counts_.checks;
    if (!report.passed) ++counts_.failed;
    last_check_ = report;
    // A set-up loaded while the check ran is not judged by a check of the old one.
    if (!report.passed && report.error.empty() && generation == set_up_generation_) moved_ = true;
  }
  if (report.passed) {
    log::notice(kLog, "reference check passed in " + fmt(report.duration_s) + " s: " + summary);
  } else if (!report.error.empty()) {
    log::warning(kLog, "reference check not completed: " + report.error + (summary.empty() ? "" : "; " + summary) +
                           " (the set-up is not judged; the next check is due in " + fmt(rc.every_s) + " s)");
  } else {
    log::error(kLog, "reference check FAILED (the station moved?) in " + fmt(report.duration_s) + " s: " + summary +
                         (error.empty() ? "" : "; " + error) + "; poses flagged station_moved until a new set-up is loaded");
  }
  checking_ = false;
  return tracking;
}

void DeviceInputs::stationThread() {
  RoundTripFloor rtt_floor;  // for the stamps (sample_timing.h)
  devices::GeoComOptions options;
  devices::GeoComTotalStation ts(openLink(config_.total_station), options);
  bool tracking = false;
  MonoNs next_lock_check = 0;
  const MonoNs check_every_ns =
      config_.reference_check ? static_cast<MonoNs>(config_.reference_check->every_s * 1e9) : 0;
  MonoNs next_check = monotonicNowNs() + check_every_ns;
  bool have_back = false;
  double back_hz = 0, back_v = 0;  // the sensor's prism's last direction
  auto push = [this](const StationSample& s) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (station_ring_.push(s)) dropped_.fetch_add(1);
    }
    signal();
  };
  auto errors = [&ts] { return static_cast<std::uint32_t>(ts.errorCount()); };
  while (!stop_) {
    // Only once the sensor's prism has been tracked: the check must know where to turn back to.
    if (config_.reference_check && have_back && (check_requested_.exchange(false) || monotonicNowNs() >= next_check)) {
      tracking = runReferenceCheck(ts, have_back, back_hz, back_v);
      next_check = monotonicNowNs() + check_every_ns;
      if (tracking) next_lock_check = monotonicNowNs() + kLockCheckNs;
      continue;
    }
    if (!tracking) {
      // B §1.8: LOCK (ATR with it), FineAdjust onto the prism, LockIn, EDM tracking mode, continuous distance.
      Status s = ts.startTracking();
      if (!s) {
        const bool connected = ts.health().state != devices::HealthState::kNotConnected;
        setHealth(station_, connected ? DeviceHealth{DeviceState::kNoData, 0, "not locked on the prism: " + s.message()}
                                      : driverHealth(ts, s.message()),
                  errors(), "total station");
        if (!pause(connected ? 200 : 100)) break;
        continue;
      }
      tracking = true;
      next_lock_check = monotonicNowNs() + kLockCheckNs;
      log::notice(kLog, "total station " + station_source_ + ": tracking the prism (LOCK, ATR, EDM continuous)");
    }
    const MonoNs t0 = monotonicNowNs();
    auto m = ts.measure();
    const MonoNs t1 = monotonicNowNs();
    if (!m) {
      setHealth(station_, driverHealth(ts, m.message()), errors(), "total station");
      if (ts.health().state == devices::HealthState::kNotConnected) {
        tracking = false;  // after a reconnect the instrument may have restarted: set it up again
        if (!pause(50)) break;
      }
      continue;
    }
    StationSample s;
    const Stamp at = polledStamp(config_.total_station.timing, t0, t1, rtt_floor.add(t1 - t0));
    s.t_ns = at.t_ns;
    s.sigma_t_ns = at.sigma_ns;
    s.hz_rad = m->hz_rad;
    s.v_rad = m->v_rad;
    s.slope_distance_m = m->slope_distance_m;
    s.source = station_source_.c_str();
    s.error_count = errors();
    if (!(m->hz_rad >= 0 && m->hz_rad < 2 * kPi) || !(m->v_rad >= 0 && m->v_rad <= kPi)) {
      setHealth(station_, {DeviceState::kOutOfRange, 0, "angles outside their range: Hz " + fmt(m->hz_rad) +
                                                            " rad, V " + fmt(m->v_rad) + " rad"},
                errors(), "total station");
      continue;
    }
    if (!m->distance_valid && m->return_code == 0) {
      // The instrument says the distance is good, but it is not positive: a corrupt reading.
      setHealth(station_, {DeviceState::kOutOfRange, 0, "slope distance " + fmt(m->slope_distance_m) + " m outside [" +
                                                            fmt(kMinSlopeDistanceM) + ", " + fmt(kMaxSlopeDistanceM) + "] m"},
                errors(), "total station");
      continue;
    }
    if (!m->distance_valid) {
      // No distance (1285 and the like: the lock is lost, or the EDM has nothing yet). The angles go on as an
      // unlocked sample, so poses are flagged not locked rather than stale, and the lock is asked for.
      s.locked = false;
      push(s);
      auto lock = ts.lockStatus();
      if (lock && *lock == devices::LockStatus::kLockedIn) continue;  // the EDM's first distance is on its way
      setHealth(station_, {DeviceState::kNoData, m->return_code,
                           std::string("not locked on the prism (") +
                               (lock ? devices::toString(*lock) : "lock status unknown") + ", return code " +
                               std::to_string(m->return_code) + "); re-acquiring"},
                errors(), "total station");
      tracking = false;
      continue;
    }
    if (!(m->slope_distance_m >= kMinSlopeDistanceM && m->slope_distance_m <= kMaxSlopeDistanceM)) {
      setHealth(station_, {DeviceState::kOutOfRange, 0, "slope distance " + fmt(m->slope_distance_m) + " m outside [" +
                                                            fmt(kMinSlopeDistanceM) + ", " + fmt(kMaxSlopeDistanceM) + "] m"},
                errors(), "total station");
      continue;
    }
    s.locked = true;
    push(s);
    have_back = true;
    back_hz = m->hz_rad;
    back_v = m->v_rad;
    setHealth(station_, {DeviceState::kGood, 0, "locked on the prism"}, errors(), "total station");
    if (t1 >= next_lock_check) {
      next_lock_check = t1 + kLockCheckNs;
      auto lock = ts.lockStatus();
      if (lock && *lock != devices::LockStatus::kLockedIn) {
        setHealth(station_, {DeviceState::kNoData, 0, std::string("not locked on the prism (") +
                                                          devices::toString(*lock) + "); re-acquiring"},
                  errors(), "total station");
        tracking = false;
      }
    }
  }
  (void)ts.stopTracking();
}

void DeviceInputs::inclinometerThread() {
  RoundTripFloor rtt_floor;  // for the stamps (sample_timing.h)
  devices::InclinometerOptions options;
  if (auto p = devices::parseInclinometerProtocol(config_.inclinometer.protocol)) options.protocol = *p;
  if (options.protocol != devices::InclinometerProtocol::kNivel) {
    options.rated_range_rad = config_.noise.inclinometer_range_deg * kPi / 180;
  }
  devices::SerialInclinometer inc(openLink(config_.inclinometer), options);
  auto errors = [&inc] { return static_cast<std::uint32_t>(inc.errorCount()); };
  while (!stop_) {
    const MonoNs t0 = monotonicNowNs();
    auto r = inc.read();
    const MonoNs t1 = monotonicNowNs();
    if (!r) {
      setHealth(inclinometer_, driverHealth(inc, r.message()), errors(), "inclinometer");
      if (inc.health().state == devices::HealthState::kNotConnected && !pause(50)) break;
      continue;
    }
    InclinometerSample s;
    const Stamp at = polledStamp(config_.inclinometer.timing, t0, t1, rtt_floor.add(t1 - t0));
    s.t_ns = at.t_ns;
    s.sigma_t_ns = at.sigma_ns;
    s.eta_rad = r->x_rad;
    s.mu_rad = r->y_rad;
    s.source = inclinometer_source_.c_str();
    s.error_count = errors();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (inclinometer_ring_.push(s)) dropped_.fetch_add(1);
    }
    signal();
    setHealth(inclinometer_, {DeviceState::kGood, 0, "reading"}, errors(), "inclinometer");
  }
}

void DeviceInputs::cameraThread() {
  spot::SpotFinderConfig fc;
  spot::SpotFinder finder(fc);
  std::unique_ptr<camera::FrameSource> source;
  double exposure_ns = 0;
  DeviceClockMapper device_clock;
  MonoNs last_frame_ns = 0;
  std::uint64_t seq = 0;
  std::uint32_t errors = 0;
  auto spec = camera::parseSourceSpec(config_.camera.source);
  while (!stop_) {
    if (!spec) {
      setHealth(camera_, {DeviceState::kNotConnected, 0, spec.message()}, errors, "camera");
      if (!pause(1000)) break;
      continue;
    }
    if (!source) {
      auto opened = camera::openFrameSource(*spec);
      Status started = opened ? (*opened)->start() : Status(opened.error());
      if (!started) {
        ++errors;
        setHealth(camera_, {DeviceState::kNotConnected, 0, started.message()}, errors, "camera");
        if (!pause(1000)) break;
        continue;
      }
      source = std::move(*opened);
      auto exposure = source->exposureUs();
      exposure_ns = exposure ? *exposure * 1000.0 : 0.0;
      device_clock.reset();  // a reconnected camera may have restarted its clock
      last_frame_ns = monotonicNowNs();
      finder.reset();
      std::lock_guard<std::mutex> lock(mutex_);
      camera_.report.detail = source->describe();
    }
    auto f = source->nextFrame(200'000'000);
    const MonoNs now = monotonicNowNs();
    if (!f) {
      ++errors;
      setHealth(camera_, {DeviceState::kNotConnected, 0, f.message()}, errors, "camera");
      finder.reset();
      if (!pause(100)) break;
      continue;
    }
    if (!*f) {
      if (now - last_frame_ns > kCameraSilentNs) {
        setHealth(camera_, {DeviceState::kNoData, 0, "no frame for " + std::to_string((now - last_frame_ns) / 1'000'000) +
                                                         " ms (" + std::string(camera::sourceStateName(source->state())) + ")"},
                  errors, "camera");
      }
      continue;
    }
    last_frame_ns = now;
    const camera::Frame& frame = **f;
    const spot::SpotResult r = finder.find(frame.view());
    // At most 5 times a second a copy of the region around the spot (microseconds); never an encoding here.
    if (image_ != nullptr) image_->offer(frame.view(), r, seq + 1, now);
    SpotSample s;
    s.frame_seq = ++seq;
    FrameTimingInput timing;
    timing.device_timestamp_ns = frame.device_timestamp_ns;
    timing.host_completion_ns = frame.host_timestamp_ns;
    timing.exposure_ns = exposure_ns;
    timing.payload_bytes = frame.stride_bytes * static_cast<std::size_t>(frame.height);
    timing.realtime_minus_mono_ns = wallNowNs() - monotonicNowNs();
    const Stamp at = exposureMidpoint(config_.camera.timing, timing, device_clock);
    s.t_ns = at.t_ns;
    s.sigma_t_ns = at.sigma_ns;
    s.valid = r.valid();
    if (s.valid) {
      s.u_px = r.u_px;
      s.v_px = r.v_px;
      s.sigma_u_px = r.sigma_u_px;
      s.sigma_v_px = r.sigma_v_px;
    } else {
      s.reason = spotReason(r.flags);
    }
    f->reset();  // the buffer goes back to the pool before the hand-over
    if ((seq & 15) == 0) {
      const camera::SourceStats st = source->stats();
      std::lock_guard<std::mutex> lock(mutex_);
      camera_.report.frames_dropped = st.frames_dropped;
      camera_.report.frames_incomplete = st.frames_incomplete;
      camera_.report.missing_packets = st.missing_packets;
      camera_.report.resent_packets = st.resent_packets;
      camera_.report.reconnects = st.reconnects;
    }
    s.delivered_ns = monotonicNowNs();
    {
      std::lock_guard<std::mutex> handover(handover_mutex_);
      if (abandoned_) break;
      frames_.push(s);
    }
    setHealth(camera_, {DeviceState::kGood, 0, "streaming"}, errors, "camera");
  }
  if (source) (void)source->stop();
}

}  // namespace tsattitude::daemon
