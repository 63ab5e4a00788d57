#include "tsattitude/formats/daemon_config.h"

#include <arpa/inet.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <initializer_list>
#include <set>
#include <sstream>

#include "tsattitude/base/file.h"
#include "tsattitude/base/parse.h"
#include "yaml_load.h"

namespace tsattitude::formats {

namespace {

// Reads fields of the YAML tree; remembers the first error with the file, line, column and field path.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}
  bool failed() const { return !error_.empty(); }
  const std::string& error() const { return error_; }

  void fail(const YAML::Node& node, const std::string& field, const std::string& what) {
    if (failed()) return;
    std::ostringstream s;
    s << source_;
    if (node.IsDefined() && node.Mark().line >= 0) s << ":" << node.Mark().line + 1 << ":" << node.Mark().column + 1;
    s << ": " << field << ": " << what;
    error_ = s.str();
  }

  // A section that must be a map when present; rejects keys it does not know (a typo is an error, not ignored).
  bool section(const YAML::Node& n, const std::string& field, std::initializer_list<const char*> keys) {
    if (failed() || !n.IsDefined() || n.IsNull()) return false;
    if (!n.IsMap()) {
      fail(n, field, "expected a map");
      return false;
    }
    std::set<std::string> known;
    for (const char* k : keys) known.insert(k);
    for (const auto& kv : n) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : "?";
      if (!known.count(key)) {
        std::string list;
        for (const char* k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
        fail(kv.first, join(field, key), "unknown field (this section has: " + list + ")");
        return false;
      }
    }
    return true;
  }

  void number(const YAML::Node& map, const std::string& parent, const char* key, double* out,
              double min = -HUGE_VAL, double max = HUGE_VAL) {
    if (failed()) return;
    YAML::Node n = map[key];
    if (!n.IsDefined() || n.IsNull()) return;
    const std::string field = join(parent, key);
    if (!n.IsScalar()) return fail(n, field, "expected a number");
    auto v = parseDouble(trim(n.Scalar()));
    if (!v || !std::isfinite(*v)) return fail(n, field, "expected a finite number, got '" + n.Scalar() + "'");
    if (*v < min || *v > max) {
      return fail(n, field, "must be within [" + formatDouble(min) + ", " + formatDouble(max) + "], got " + n.Scalar());
    }
    *out = *v;
  }

  void integer(const YAML::Node& map, const std::string& parent, const char* key, int* out, int min, int max) {
    if (failed()) return;
    YAML::Node n = map[key];
    if (!n.IsDefined() || n.IsNull()) return;
    const std::string field = join(parent, key);
    auto v = n.IsScalar() ? parseInt(trim(n.Scalar())) : std::nullopt;
    if (!v) return fail(n, field, "expected an integer, got '" + (n.IsScalar() ? n.Scalar() : std::string("?")) + "'");
    if (*v < min || *v > max) {
      return fail(n, field,
                  "must be within [" + std::to_string(min) + ", " + std::to_string(max) + "], got " + n.Scalar());
    }
    *out = static_cast<int>(*v);
  }

  void text(const YAML::Node& map, const std::string& parent, const char* key, std::string* out) {
    if (failed()) return;
    YAML::Node n = map[key];
    if (!n.IsDefined() || n.IsNull()) return;
    if (!n.IsScalar() || n.Scalar().empty()) return fail(n, join(parent, key), "expected non-empty text");
    *out = n.Scalar();
  }

  void boolean(const YAML::Node& map, const std::string& parent, const char* key, bool* out) {
    if (failed()) return;
    YAML::Node n = map[key];
    if (!n.IsDefined() || n.IsNull()) return;
    const std::string s = n.IsScalar() ? n.Scalar() : "";
    if (s == "true" || s == "yes" || s == "on") {
      *out = true;
    } else if (s == "false" || s == "no" || s == "off") {
      *out = false;
    } else {
      fail(n, join(parent, key), "expected true or false, got '" + s + "'");
    }
  }

  void vector3(const YAML::Node& map, const std::string& parent, const char* key, Eigen::Vector3d* out) {
    if (failed()) return;
    YAML::Node n = map[key];
    if (!n.IsDefined() || n.IsNull()) return;
    const std::string field = join(parent, key);
    if (!n.IsSequence() || n.size() != 3) return fail(n, field, "expected a list of 3 numbers");
    for (int i = 0; i < 3; ++i) {
      auto v = n[i].IsScalar() ? parseDouble(trim(n[i].Scalar())) : std::nullopt;
      if (!v || !std::isfinite(*v)) return fail(n[i], field + "[" + std::to_string(i) + "]", "expected a number");
      (*out)[i] = *v;
    }
  }

  void oneOf(const YAML::Node& map, const std::string& parent, const char* key, const std::string& value,
             std::initializer_list<const char*> allowed) {
    if (failed()) return;
    for (const char* a : allowed) {
      if (value == a) return;
    }
    std::string list;
    for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
    fail(map[key], join(parent, key), "'" + value + "' is not one of: " + list);
  }

  static std::string join(const std::string& parent, const std::string& key) {
    return parent.empty() ? key : parent + "." + key;
  }

 private:
  std::string source_;
  std::string error_;
};

std::string resolve(const std::string& base_dir, const std::string& path) {
  if (path.empty() || path[0] == '/') return path;
  return base_dir + "/" + path;
}

void serialDevice(Reader& rd, const YAML::Node& n, const std::string& field, SerialDeviceConfig* d,
                  std::initializer_list<const char*> protocols) {
  if (!rd.section(n, field, {"port", "protocol", "baud"})) {
    if (!rd.failed()) rd.fail(n, field, "missing (source: devices needs port, protocol and baud)");
    return;
  }
  rd.text(n, field, "port", &d->port);
  rd.text(n, field, "protocol", &d->protocol);
  rd.integer(n, field, "baud", &d->baud, 300, 921600);
  if (rd.failed()) return;
  if (d->port.empty()) return rd.fail(n, field + ".port", "missing");
  if (d->protocol.empty()) return rd.fail(n, field + ".protocol", "missing");
  if (d->baud == 0) return rd.fail(n, field + ".baud", "missing");
  rd.oneOf(n, field, "protocol", d->protocol, protocols);
}

}  // namespace

namespace {

Result<DaemonConfig> daemonConfigFromYaml(const YAML::Node& root, const std::string& source,
                                          const std::string& base_dir) {
  Reader rd(source);
  DaemonConfig c;
  c.path = source;
  if (!root.IsMap()) return makeError(source + ": expected a YAML map (a tsattituded configuration)");
  rd.section(root, "", {"calibration", "source", "devices", "synthetic", "noise", "alignment", "station", "machine",
                        "server", "gpsd", "http"});
  rd.text(root, "", "calibration", &c.calibration);
  if (!rd.failed() && c.calibration.empty()) rd.fail(root, "calibration", "missing (the calibration file's path)");
  c.calibration = resolve(base_dir, c.calibration);
  rd.text(root, "", "source", &c.source);
  rd.oneOf(root, "", "source", c.source, {"devices", "synthetic"});

  const YAML::Node devices = root["devices"];
  if (c.source == "devices") {
    if (!rd.failed() && (!devices.IsDefined() || devices.IsNull())) {
      rd.fail(root, "devices", "missing (source: devices needs total_station, inclinometer and camera)");
    }
  }
  if (rd.section(devices, "devices", {"total_station", "inclinometer", "camera"}) && c.source == "devices") {
    serialDevice(rd, devices["total_station"], "devices.total_station", &c.total_station, {"geocom"});
    serialDevice(rd, devices["inclinometer"], "devices.inclinometer", &c.inclinometer,
                 {"jewell-ascii", "bcd68", "nivel"});
    const YAML::Node cam = devices["camera"];
    if (!rd.section(cam, "devices.camera", {"source"})) {
      if (!rd.failed()) rd.fail(devices, "devices.camera", "missing");
    }
    rd.text(cam, "devices.camera", "source", &c.camera.source);
    if (!rd.failed()) {
      const std::string& s = c.camera.source;
      const auto colon = s.find(':');
      const std::string kind = colon == std::string::npos ? s : s.substr(0, colon);
      if (colon == std::string::npos || colon + 1 == s.size()) {
        rd.fail(cam["source"], "devices.camera.source",
                "'" + s + "': expected aravis:NAME, v4l2:/dev/videoN or replay:DIR");
      } else {
        rd.oneOf(cam, "devices.camera", "source", kind, {"aravis", "v4l2", "replay"});
      }
    }
  }

  const YAML::Node syn = root["synthetic"];
  if (rd.section(syn, "synthetic",
                 {"frame_rate_hz", "inclinometer_rate_hz", "total_station_rate_hz", "frame_latency_ms", "seed",
                  "prism_nenh_m", "attitude_offset_deg", "motion_amplitude_deg", "motion_amplitude_m",
                  "motion_period_s"})) {
    SyntheticConfig& s = c.synthetic;
    rd.number(syn, "synthetic", "frame_rate_hz", &s.frame_rate_hz, 0.1, 1000);
    rd.number(syn, "synthetic", "inclinometer_rate_hz", &s.inclinometer_rate_hz, 0.1, 1000);
    rd.number(syn, "synthetic", "total_station_rate_hz", &s.total_station_rate_hz, 0.1, 1000);
    rd.number(syn, "synthetic", "frame_latency_ms", &s.frame_latency_ms, 0, 1000);
    int seed = static_cast<int>(s.seed);
    rd.integer(syn, "synthetic", "seed", &seed, 0, 2147483647);
    s.seed = static_cast<std::uint64_t>(seed);
    rd.vector3(syn, "synthetic", "prism_nenh_m", &s.prism_nenh_m);
    rd.vector3(syn, "synthetic", "attitude_offset_deg", &s.attitude_offset_deg);
    rd.number(syn, "synthetic", "motion_amplitude_deg", &s.motion_amplitude_deg, 0, 10);
    rd.number(syn, "synthetic", "motion_amplitude_m", &s.motion_amplitude_m, 0, 10);
    rd.number(syn, "synthetic", "motion_period_s", &s.motion_period_s, 0.1, 1e6);
  }

  const YAML::Node noise = root["noise"];
  if (rd.section(noise, "noise",
                 {"spot_sigma_px", "inclinometer_sigma_deg", "inclinometer_range_deg", "station_angle_sigma_arcsec",
                  "distance_sigma_mm", "distance_sigma_ppm"})) {
    NoiseConfig& n = c.noise;
    rd.number(noise, "noise", "spot_sigma_px", &n.spot_sigma_px, 1e-6, 100);
    rd.number(noise, "noise", "inclinometer_sigma_deg", &n.inclinometer_sigma_deg, 1e-9, 10);
    rd.number(noise, "noise", "inclinometer_range_deg", &n.inclinometer_range_deg, 0.01, 60);
    rd.number(noise, "noise", "station_angle_sigma_arcsec", &n.station_angle_sigma_arcsec, 1e-6, 3600);
    rd.number(noise, "noise", "distance_sigma_mm", &n.distance_sigma_mm, 1e-6, 1000);
    rd.number(noise, "noise", "distance_sigma_ppm", &n.distance_sigma_ppm, 0, 1000);
  }

  const YAML::Node al = root["alignment"];
  if (rd.section(al, "alignment", {"max_sample_age_ms", "frame_queue"})) {
    rd.number(al, "alignment", "max_sample_age_ms", &c.max_sample_age_ms, 0.1, 60000);
    rd.integer(al, "alignment", "frame_queue", &c.frame_queue, 1, 1024);
  }

  const YAML::Node st = root["station"];
  if (rd.section(st, "station", {"north_m", "east_m", "height_m", "instrument_height_m", "hz_zero_azimuth_deg"})) {
    rd.number(st, "station", "north_m", &c.station.north_m);
    rd.number(st, "station", "east_m", &c.station.east_m);
    rd.number(st, "station", "height_m", &c.station.height_m);
    rd.number(st, "station", "instrument_height_m", &c.station.instrument_height_m, -10, 10);
    rd.number(st, "station", "hz_zero_azimuth_deg", &c.station.hz_zero_azimuth_deg, -360, 360);
  }

  const YAML::Node ma = root["machine"];
  if (rd.section(ma, "machine", {"mounting_ypr_deg", "lever_arm_in_body_m"})) {
    MachineConfig m;
    rd.vector3(ma, "machine", "mounting_ypr_deg", &m.mounting_ypr_deg);
    rd.vector3(ma, "machine", "lever_arm_in_body_m", &m.lever_arm_in_body_m);
    if (!rd.failed() && std::abs(m.mounting_ypr_deg[1]) >= 90) {
      rd.fail(ma["mounting_ypr_deg"], "machine.mounting_ypr_deg[1]", "pitch must be within (-90, 90)");
    }
    c.machine = m;
  }

  const YAML::Node sv = root["server"];
  if (rd.section(sv, "server", {"bind", "port", "max_clients", "history", "client_buffer_kib"})) {
    rd.text(sv, "server", "bind", &c.server.bind);
    rd.integer(sv, "server", "port", &c.server.port, 0, 65535);
    rd.integer(sv, "server", "max_clients", &c.server.max_clients, 1, 4096);
    rd.integer(sv, "server", "history", &c.server.history, 1, 100000);
    rd.integer(sv, "server", "client_buffer_kib", &c.server.client_buffer_kib, 16, 1 << 20);
  }

  const YAML::Node gp = root["gpsd"];
  if (rd.section(gp, "gpsd", {"enabled", "bind", "port", "max_clients", "rate_hz"})) {
    rd.boolean(gp, "gpsd", "enabled", &c.gpsd.enabled);
    rd.text(gp, "gpsd", "bind", &c.gpsd.bind);
    rd.integer(gp, "gpsd", "port", &c.gpsd.port, 0, 65535);
    rd.integer(gp, "gpsd", "max_clients", &c.gpsd.max_clients, 1, 4096);
    rd.number(gp, "gpsd", "rate_hz", &c.gpsd.rate_hz, 0.01, 1000);
  }
  if (!rd.failed() && c.gpsd.enabled && c.gpsd.port != 0 && c.gpsd.port == c.server.port &&
      c.gpsd.bind == c.server.bind) {
    rd.fail(gp["port"], "gpsd.port", "the same as server.port (" + std::to_string(c.server.port) + ")");
  }
  const YAML::Node ht = root["http"];
  if (rd.section(ht, "http", {"enabled", "bind", "port"})) {
    rd.boolean(ht, "http", "enabled", &c.http.enabled);
    rd.text(ht, "http", "bind", &c.http.bind);
    rd.integer(ht, "http", "port", &c.http.port, 0, 65535);
    in_addr a{};
    if (!rd.failed() && ::inet_pton(AF_INET, c.http.bind.c_str(), &a) != 1) {
      rd.fail(ht["bind"], "http.bind", "'" + c.http.bind + "' is not an IPv4 address (e.g. 127.0.0.1)");
    }
  }
  if (!rd.failed() && c.http.enabled && c.http.port != 0) {
    if (c.http.port == c.server.port && c.http.bind == c.server.bind) {
      rd.fail(ht["port"], "http.port", "the same as server.port (" + std::to_string(c.server.port) + ")");
    } else if (c.gpsd.enabled && c.http.port == c.gpsd.port && c.http.bind == c.gpsd.bind) {
      rd.fail(ht["port"], "http.port", "the same as gpsd.port (" + std::to_string(c.gpsd.port) + ")");
    }
  }
  if (rd.failed()) return makeError(rd.error());
  return c;
}

}  // namespace

Result<DaemonConfig> parseDaemonConfig(const std::string& text, const std::string& source,
                                       const std::string& base_dir) {
  auto loaded = loadYaml(text, source);
  if (!loaded) return loaded.error();
  try {
    return daemonConfigFromYaml(*loaded, source, base_dir);
  } catch (const std::exception& e) {  // a yaml-cpp accessor's exception: a bug here, but never a crash
    return makeError(source + ": cannot read: " + e.what());
  }
}

Result<DaemonConfig> readDaemonConfig(const std::string& path) {
  auto text = readFile(path);
  if (!text) return makeError(text.message());
  const auto slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  return parseDaemonConfig(*text, path, dir);
}

}  // namespace tsattitude::formats
