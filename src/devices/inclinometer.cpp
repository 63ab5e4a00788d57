#include "tsattitude/devices/inclinometer.h"

#include <cmath>
#include <cstdio>
#include <optional>

namespace tsattitude::devices {

namespace {
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
}  // namespace

Result<InclinometerProtocol> parseInclinometerProtocol(const std::string& name) {
  if (name == "jewell-ascii") return InclinometerProtocol::kJewellAscii;
  if (name == "bcd68") return InclinometerProtocol::kBcd68;
  if (name == "nivel") return InclinometerProtocol::kNivel;
  return makeError("unknown inclinometer protocol '" + name + "' (jewell-ascii, bcd68, nivel)");
}

const char* toString(InclinometerProtocol protocol) {
  switch (protocol) {
    case InclinometerProtocol::kBcd68: return "bcd68";
    case InclinometerProtocol::kNivel: return "nivel";
    default: return "jewell-ascii";
  }
}

SerialInclinometer::SerialInclinometer(std::unique_ptr<serial::ByteTransport> transport, InclinometerOptions options,
                                       const Clock& clock)
    : Inclinometer(transport->name(), clock, options.stale_after_ns),
      transport_(std::move(transport)),
      options_(std::move(options)) {}

bool SerialInclinometer::connect() {
  if (transport_->isOpen()) return true;
  if (!transport_->ensureOpen(clock())) {
    onDisconnected(transport_->lastOpenError().empty() ? transport_->name() + ": waiting to reopen"
                                                       : transport_->lastOpenError());
    return false;
  }
  lines_.reset();
  frames_.reset();
  nivel_.reset();
  onConnected();
  return true;
}

Result<InclinometerReading> SerialInclinometer::poll() {
  const std::string& dev = transport_->name();
  for (int attempt = 0; attempt <= options_.retries; ++attempt) {
    if (!connect()) return makeError(dev + ": not connected (" + health().detail + ")");
    transport_->discardInput();
    std::string request = options_.protocol == InclinometerProtocol::kBcd68
                              ? bcd68ReadRequest(options_.bcd68_address)
                          : options_.protocol == InclinometerProtocol::kNivel
                              ? nivelRequest(options_.nivel_addresses, "G A")
                              : jewellPollCommand(options_.jewell_target);
    if (!transport_->writeAll(request, options_.timeout_ms).ok()) {
      onDisconnected(dev + ": write failed");
      return makeError(dev + ": not connected (write failed)");
    }
    MonoNs deadline = monotonicNowNs() + static_cast<MonoNs>(options_.timeout_ms) * 1'000'000;
    std::optional<Result<InclinometerReading>> found;
    std::uint8_t buffer[128];
    while (!found) {
      MonoNs left_ms = (deadline - monotonicNowNs()) / 1'000'000;
      if (left_ms <= 0) break;
      serial::ReadOutcome got = transport_->read(buffer, sizeof buffer, static_cast<int>(left_ms));
      if (got.status == serial::IoStatus::kTimeout) break;
      if (got.status != serial::IoStatus::kOk) {
        onDisconnected(got.message);
        return makeError(dev + ": not connected (" + got.message + ")");
      }
      if (options_.protocol == InclinometerProtocol::kNivel) {
        nivel_.feed(buffer, got.n, [&](const std::uint8_t* b, std::size_t n) {
          if (found) return;
          NivelParse p = parseNivelBlock(b, n);
          if (p.status == NivelStatus::kOk && p.has_reading) {
            found = Result<InclinometerReading>(p.reading);
          } else if (p.status == NivelStatus::kOk && p.text.find(" F") != std::string::npos) {
            onDeviceError(0, "NIVEL: outside the working range (F)");
            found = Result<InclinometerReading>(makeError(dev + ": NIVEL says 'F' (outside its working range)"));
          } else {
            onProtocolError();
          }
        });
      } else if (options_.protocol == InclinometerProtocol::kBcd68) {
        frames_.feed(buffer, got.n, [&](const std::uint8_t* f, std::size_t n) {
          if (found) return true;
          Bcd68Parse p = parseBcd68Frame(f, n);
          if (p.status == Bcd68Status::kOk) {
            found = Result<InclinometerReading>(p.reading);
            return true;
          }
          if (p.status == Bcd68Status::kOtherCommand) return true;
          onProtocolError();
          return false;  // resync one byte on
        });
      } else {
        lines_.feed(buffer, got.n, [&](const serial::LineSplitter::Event& e) {
          if (found) return;
          if (e.kind == serial::LineSplitter::Event::kOverlong) {
            onProtocolError();
            return;
          }
          JewellParse p = parseJewellLine(e.line, options_.xdr_order);
          switch (p.kind) {
            case JewellLineKind::kReading: found = Result<InclinometerReading>(p.reading); break;
            case JewellLineKind::kDeviceError:
              onDeviceError(0, p.error);
              found = Result<InclinometerReading>(makeError(dev + ": inclinometer says '" + p.error + "'"));
              break;
            case JewellLineKind::kNotForUs: break;  // an echo of our command, or noise
            default: onProtocolError(); break;
          }
        });
      }
    }
    if (found) return std::move(*found);
    onProtocolError();
  }
  return makeError(dev + ": " + toString(options_.protocol) + " inclinometer: no reply within " +
                   std::to_string(options_.timeout_ms) + " ms (timeout)");
}

Result<InclinationSample> SerialInclinometer::read() {
  auto r = poll();
  if (!r) return r.error();
  MonoNs t = clock().nowNs();
  last_serial_ = r->serial;
  double sx = std::sin(r->x_rad), sy = std::sin(r->y_rad);
  // A reading at the rated limit is a saturated sensor, not a measurement (1e-9 rad absorbs the deg→rad rounding).
  const double limit = options_.rated_range_rad - 1e-9;
  if (std::fabs(r->x_rad) >= limit || std::fabs(r->y_rad) >= limit ||
      sx * sx + sy * sy >= 1.0) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "x %.4f°, y %.4f° outside the rated ±%.3f°", r->x_rad * kRadToDeg,
                  r->y_rad * kRadToDeg, options_.rated_range_rad * kRadToDeg);
    onOutOfRange(t, buf);
    return makeError(transport_->name() + ": out of range: " + buf);
  }
  onGoodSample(t);
  InclinationSample s;
  s.meta = meta(t);
  s.x_rad = r->x_rad;
  s.y_rad = r->y_rad;
  s.temperature_c = r->temperature_c;
  s.has_temperature = r->has_temperature;
  return s;
}

Result<std::string> SerialInclinometer::identify() {
  auto r = poll();
  if (!r) return r.error();
  if (options_.protocol == InclinometerProtocol::kNivel) {
    return "Leica NIVEL200-family inclinometer (" + options_.nivel_addresses + ")";
  }
  if (options_.protocol == InclinometerProtocol::kBcd68) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "0x68 BCD inclinometer at address 0x%02X", options_.bcd68_address);
    return std::string(buf);  // the frame has no identity command in B §2.2
  }
  return "Jewell-style ASCII inclinometer, serial " + (r->serial.empty() ? std::string("unknown") : r->serial);
}

}  // namespace tsattitude::devices
