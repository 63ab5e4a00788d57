#include "tsattitude/daemon/device_inputs.h"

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
      event_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {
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

void DeviceInputs::stationThread() {
  devices::GeoComOptions options;
  devices::GeoComTotalStation ts(openLink(config_.total_station), options);
  bool tracking = false;
  MonoNs next_lock_check = 0;
  auto push = [this](const StationSample& s) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (station_ring_.push(s)) dropped_.fetch_add(1);
    }
    signal();
  };
  auto errors = [&ts] { return static_cast<std::uint32_t>(ts.errorCount()); };
  while (!stop_) {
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
    s.t_ns = t0 + (t1 - t0) / 2;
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
    s.t_ns = t0 + (t1 - t0) / 2;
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
  double half_exposure_ns = 0;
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
      half_exposure_ns = exposure ? *exposure * 500.0 : 0.0;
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
    s.t_ns = frame.host_timestamp_ns - static_cast<MonoNs>(half_exposure_ns);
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
