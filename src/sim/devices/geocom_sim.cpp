#include "tsattitude/sim/devices/geocom_sim.h"

#include <cmath>
#include <random>

#include "tsattitude/base/parse.h"
#include "tsattitude/devices/geocom_codec.h"

namespace tsattitude::sim {

using devices::encodeGeoComDouble;
using devices::formatGeoComReply;

GeoComSimulator::GeoComSimulator(GeoComSimConfig config, const InstrumentWorld& world, TableMotion& table)
    : SimulatorBase("geocom-sim", config.seed), config_(std::move(config)), world_(world), table_(table),
      boot_ns_(monotonicNowNs()), keyed_(config_.seed, 1) {}

void GeoComSimulator::injectReturnCode(int rpc, int rc, int count, bool as_com) {
  std::lock_guard<std::mutex> lock(inject_mutex_);
  injections_[rpc] = Injection{rc, count, as_com};
}

void GeoComSimulator::loseLock() {
  lock_status_ = 0;
}

namespace {
constexpr double kPi = 3.14159265358979323846;
double wrapPi(double a) {
  a = std::remainder(a, 2 * kPi);
  return a <= -kPi ? a + 2 * kPi : a;
}
double wrapTwoPi(double a) {
  a = std::fmod(a, 2 * kPi);
  return a < 0 ? a + 2 * kPi : a;
}
}  // namespace

void GeoComSimulator::knock(double dn_m, double de_m, double dh_m, double turn_rad) {
  std::lock_guard<std::mutex> lock(knock_mutex_);
  knock_.dn_m += dn_m;
  knock_.de_m += de_m;
  knock_.dh_m += dh_m;
  knock_.turn_rad += turn_rad;
}

StationTruth GeoComSimulator::afterKnock(StationTruth t) const {
  const Knock k = knocked();
  if (k.dn_m == 0 && k.de_m == 0 && k.dh_m == 0 && k.turn_rad == 0) return t;
  // The prism in the unknocked instrument's frame (x: Hz = 0, y: Hz = 90°, z: up), less the shift carried into
  // that frame (grid → instrument: a turn by −ω), read by the turned instrument.
  const double w = config_.setup.hz_zero_azimuth_deg * kPi / 180;
  const double px = t.slope_distance_m * std::sin(t.v_rad) * std::cos(t.hz_rad) - (k.dn_m * std::cos(w) + k.de_m * std::sin(w));
  const double py = t.slope_distance_m * std::sin(t.v_rad) * std::sin(t.hz_rad) - (-k.dn_m * std::sin(w) + k.de_m * std::cos(w));
  const double pz = t.slope_distance_m * std::cos(t.v_rad) - k.dh_m;
  t.hz_rad = wrapTwoPi(std::atan2(py, px) - k.turn_rad);
  t.v_rad = std::atan2(std::hypot(px, py), pz);
  t.slope_distance_m = std::sqrt(px * px + py * py + pz * pz);
  return t;
}

StationTruth GeoComSimulator::reference(size_t k) const {
  const SimStationSetup& st = config_.setup;
  const SimReferencePrism& p = st.prisms[k];
  const Knock kn = knocked();
  const double dn = p.north_m - (st.north_m + kn.dn_m), de = p.east_m - (st.east_m + kn.de_m);
  const double dh = p.height_m - (st.height_m + kn.dh_m + st.instrument_height_m);
  const double s = std::hypot(dn, de);
  StationTruth t;
  t.hz_rad = wrapTwoPi(std::atan2(de, dn) - st.hz_zero_azimuth_deg * kPi / 180 - kn.turn_rad);
  t.v_rad = std::atan2(s, dh);
  t.slope_distance_m = std::hypot(s, dh);
  t.prism_visible = true;
  return t;
}

StationTruth GeoComSimulator::aimed(const TableAngles& table, MonoNs now) const {
  const int target = target_;
  if (target == -1) return afterKnock(world_.station(table, now));
  if (target >= 0) return reference(size_t(target));
  return StationTruth{aim_hz_rad_, aim_v_rad_, 0, false};
}

bool GeoComSimulator::fineAdjustTo(double range_hz_rad, double range_v_rad, const TableAngles& table, MonoNs now) {
  int best = -2;
  double best_off = HUGE_VAL;
  auto consider = [&](int k, const StationTruth& t) {
    if (!t.prism_visible) return;
    const double dhz = wrapPi(t.hz_rad - aim_hz_rad_), dv = t.v_rad - aim_v_rad_;
    if (std::fabs(dhz) > range_hz_rad || std::fabs(dv) > range_v_rad) return;
    const double off = std::hypot(dhz * std::sin(t.v_rad), dv);
    if (off < best_off) best_off = off, best = k;
  };
  consider(-1, afterKnock(world_.station(table, now)));
  for (size_t k = 0; k < config_.setup.prisms.size(); ++k) consider(int(k), reference(k));
  if (best == -2) return false;
  target_ = best;
  return true;
}

bool GeoComSimulator::aimAt(const std::string& name, double off_hz_rad, double off_v_rad) {
  for (size_t k = 0; k < config_.setup.prisms.size(); ++k) {
    if (config_.setup.prisms[k].name != name) continue;
    const StationTruth t = reference(k);
    std::lock_guard<std::mutex> lock(inject_mutex_);
    pending_aim_ = Aim{wrapTwoPi(t.hz_rad + off_hz_rad), t.v_rad + off_v_rad};
    return true;
  }
  return false;
}

void GeoComSimulator::onBytes(const std::uint8_t* data, std::size_t n, MonoNs now) {
  splitter_.feed(data, n, [&](const serial::LineSplitter::Event& ev) {
    if (ev.kind == serial::LineSplitter::Event::kLine) handleLine(ev.line, now);
  });
}

void GeoComSimulator::handleLine(std::string_view line, MonoNs now) {
  // GeoComPy's abort: "c" → "?" [GCPY behaviour].
  if (trim(line) == "c") {
    countRequest();
    reply("?\r\n");
    return;
  }
  {
    std::lock_guard<std::mutex> lock(inject_mutex_);
    if (pending_aim_) {  // turned by hand: aimed at no prism, in face 1, until AUT_FineAdjust
      aim_hz_rad_ = pending_aim_->hz_rad;
      aim_v_rad_ = pending_aim_->v_rad;
      pending_aim_.reset();
      face_ = 1;
      target_ = -2;
      positioned_ = true;
      fine_adjusted_ = false;
      distance_valid_ = false;
      lock_status_ = 0;
    }
  }
  devices::GeoComParse parsed = devices::parseGeoComLine(line);
  if (parsed.status == devices::GeoComParseStatus::kNotGeoCom && trim(line).empty()) return;
  countRequest();
  if (parsed.status == devices::GeoComParseStatus::kBadChecksum) {
    reply(formatGeoComReply(3101, parsed.message.trid, 0, {}, true));
    return;
  }
  if (parsed.status != devices::GeoComParseStatus::kOk || parsed.message.is_reply) {
    reply(formatGeoComReply(3080, 0, 0, {}, false));
    return;
  }
  const devices::GeoComMessage& req = parsed.message;
  const int rpc = req.code;
  const int trid = req.trid;
  const bool crc = req.had_crc;
  std::vector<std::string> args = req.params.empty() ? std::vector<std::string>{}
                                                     : devices::splitGeoComFields(req.params);
  auto send = [&](int rc, std::vector<std::string> values, int delay_ms = 0) {
    {
      std::lock_guard<std::mutex> lock(inject_mutex_);
      auto it = injections_.find(rpc);
      if (it == injections_.end()) it = injections_.find(-1);
      if (it != injections_.end() && it->second.count > 0) {
        Injection inj = it->second;
        if (--it->second.count == 0) injections_.erase(it);
        reply(formatGeoComReply(inj.as_com ? inj.rc : 0, trid, inj.as_com ? 0 : inj.rc, {}, crc), delay_ms);
        return;
      }
    }
    reply(formatGeoComReply(0, trid, rc, values, crc), delay_ms);
  };
  auto argCount = [&](size_t n) { return args.size() == n; };
  auto argLong = [&](size_t i) -> std::optional<std::int64_t> {
    if (i >= args.size()) return std::nullopt;
    auto v = devices::decodeGeoComLong(args[i]);
    return v.ok() ? std::optional<std::int64_t>(*v) : std::nullopt;
  };
  constexpr int kIvParam = 2;

  TableAngles table = table_.angles(now);
  StationTruth truth = aimed(table, now);
  // The readings in the current face with the instrument's collimation and index error (docs/simulator.md).
  const double arcsec = kPi / 180 / 3600;
  const double c = config_.setup.collimation_arcsec * arcsec / std::sin(truth.v_rad);
  const double i = config_.setup.index_arcsec * arcsec;
  const bool face2 = face_ == 2;
  const bool wrap = face2 || target_ >= 0;
  auto hz = [&] {
    const double read = (face2 ? truth.hz_rad + kPi - c : truth.hz_rad + c) + config_.angle_noise_rad * noise(now);
    return encodeGeoComDouble(wrap ? wrapTwoPi(read) : read);
  };
  auto v = [&] {
    return encodeGeoComDouble((face2 ? 2 * kPi - truth.v_rad : truth.v_rad) + i + config_.angle_noise_rad * noise(now));
  };

  switch (rpc) {
    case 0: send(0, {}); return;
    case 110: send(0, {"1", "20", "0"}); return;
    case 5034: send(0, {"2", "20", "0"}); return;
    case 5004: send(0, {devices::encodeGeoComString(config_.instrument_name)}); return;
    case 5003: send(0, {std::to_string(config_.serial_number)}); return;
    case 5008: send(0, {"2026", "'12'", "'14'", "'12'", "'00'", "'00'"}); return;
    case 108: send(0, {"15"}); return;
    case 18005:
    case 18007: {
      auto on = argLong(0);
      if (!argCount(1) || !on || (*on != 0 && *on != 1)) return send(kIvParam, {});
      if (rpc == 18005) {
        atr_on_ = *on == 1;
        if (!*on) lock_on_ = false;
      } else {
        lock_on_ = *on == 1;
        if (*on) atr_on_ = true;  // LOCK on switches ATR on too (B §1.8)
        if (!*on) lock_status_ = 0;
      }
      return send(0, {});
    }
    case 18006: send(0, {atr_on_ ? "1" : "0"}); return;
    case 18008: send(0, {lock_on_ ? "1" : "0"}); return;
    case 2020: {
      auto m = argLong(0);
      if (!argCount(1) || !m || *m < 0 || *m > 14) return send(kIvParam, {});
      edm_mode_ = static_cast<int>(*m);
      return send(0, {});
    }
    case 2021: send(0, {std::to_string(edm_mode_.load())}); return;
    case 2008: {
      auto cmd = argLong(0);
      if (!argCount(2) || !cmd) return send(kIvParam, {});
      if (*cmd == 0 || *cmd == 3) {
        distance_valid_ = false;
      } else {
        distance_valid_ = truth.prism_visible;
      }
      return send(0, {}, config_.measurement_latency_ms);
    }
    case 2107: {
      if (!argCount(1)) return send(kIvParam, {});
      return send(0, {hz(), v()}, config_.measurement_latency_ms);
    }
    case 2003: {
      if (!argCount(1)) return send(kIvParam, {});
      long ms = static_cast<long>((now - boot_ns_) / 1'000'000);
      return send(0, {hz(), v(), encodeGeoComDouble(config_.angle_noise_rad), std::to_string(ms), "0", "0",
                      encodeGeoComDouble(config_.angle_noise_rad), std::to_string(ms), face_ == 2 ? "1" : "0"},
                  config_.measurement_latency_ms);
    }
    case 2108:
    case 2117: {
      if (rpc == 2108 && !argCount(2)) return send(kIvParam, {});
      if (rpc == 2117) distance_valid_ = truth.prism_visible;
      if (!truth.prism_visible) return send(1292, {"0", "0", "0"}, config_.measurement_latency_ms);
      bool tracking_lost = lock_on_ && lock_status_ == 0 && fine_adjusted_;
      if (!distance_valid_ || tracking_lost) {
        return send(1285, {hz(), v(), "0"}, config_.measurement_latency_ms);
      }
      send(0, {hz(), v(), encodeGeoComDouble(truth.slope_distance_m + config_.distance_noise_m * noise(now), 5)},
           config_.measurement_latency_ms);
      int left = lose_lock_after_.load();
      if (left > 0 && lose_lock_after_.compare_exchange_strong(left, left - 1) && left == 1) lock_status_ = 0;
      return;
    }
    case 9037: {
      if (!argCount(3)) return send(kIvParam, {});
      if (positioned_) {
        auto range_hz = devices::decodeGeoComDouble(args[0]), range_v = devices::decodeGeoComDouble(args[1]);
        if (!range_hz || !range_v) return send(kIvParam, {});
        if (target_ == -2 && !fineAdjustTo(std::fabs(*range_hz), std::fabs(*range_v), table, now)) {
          fine_adjusted_ = false;
          return send(8710, {}, config_.fine_adjust_latency_ms);
        }
        fine_adjusted_ = true;
        return send(0, {}, config_.fine_adjust_latency_ms);
      }
      if (!truth.prism_visible) {
        fine_adjusted_ = false;
        return send(8710, {}, config_.fine_adjust_latency_ms);
      }
      fine_adjusted_ = true;
      return send(0, {}, config_.fine_adjust_latency_ms);
    }
    case 9027: {
      if (!argCount(5)) return send(kIvParam, {});
      auto to_hz = devices::decodeGeoComDouble(args[0]), to_v = devices::decodeGeoComDouble(args[1]);
      if (!to_hz || !to_v || !std::isfinite(*to_hz) || !(*to_v > 0 && *to_v < 2 * kPi)) return send(kIvParam, {});
      face_ = *to_v > kPi ? 2 : 1;
      aim_hz_rad_ = wrapTwoPi(face_ == 2 ? *to_hz - kPi : *to_hz);
      aim_v_rad_ = face_ == 2 ? 2 * kPi - *to_v : *to_v;
      target_ = -2;
      positioned_ = true;
      fine_adjusted_ = false;
      distance_valid_ = false;
      lock_status_ = 0;
      return send(0, {}, config_.positioning_latency_ms);
    }
    case 2026: send(0, {face_ == 2 ? "1" : "0"}); return;
    case 9013: {
      if (!argCount(0)) return send(kIvParam, {});
      if (!lock_on_ || !fine_adjusted_) return send(8714, {});
      lock_status_ = 1;
      return send(0, {});
    }
    case 6021: send(0, {std::to_string(lock_status_.load())}); return;
    case 6002:
    case 6001: send(0, {}); return;
    default:
      reply(formatGeoComReply(3081, trid, 0, {}, crc));
      return;
  }
}

}  // namespace tsattitude::sim
