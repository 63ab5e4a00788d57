#include "tsattitude/sim/devices/instruments.h"

#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <set>

namespace tsattitude::sim {

namespace {

// Reads `key` of `node` into `out` if present; records an error naming section.key on a bad value.
template <typename T>
void get(const YAML::Node& node, const std::string& section, const char* key, T* out, std::string* error) {
  if (!error->empty() || !node[key]) return;
  try {
    *out = node[key].as<T>();
  } catch (const YAML::Exception&) {
    *error = section + "." + key + ": bad value";
  }
}

void checkKeys(const YAML::Node& node, const std::string& section, const std::set<std::string>& allowed,
               std::string* error) {
  if (!error->empty() || !node) return;
  if (!node.IsMap()) {
    *error = section + ": expected a mapping";
    return;
  }
  for (const auto& kv : node) {
    std::string k = kv.first.as<std::string>();
    if (!allowed.count(k)) {
      *error = (section.empty() ? "" : section + ".") + k + ": unknown key";
      return;
    }
  }
}

}  // namespace

Result<DeviceSimConfig> loadDeviceSimConfig(const std::string& path) {
  DeviceSimConfig c;
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    return makeError(path + ": " + e.what());
  }
  std::string error;
  if (!root.IsMap()) return makeError(path + ": expected a mapping at the top");
  checkKeys(root, "", {"link_dir", "world", "total_station", "inclinometer", "table", "station_setup"}, &error);
  get(root, "", "link_dir", &c.link_dir, &error);
  const YAML::Node w = root["world"];
  checkKeys(w, "world", {"prism_distance_m", "hz_rad", "v_rad", "temperature_c"}, &error);
  if (w) {
    get(w, "world", "prism_distance_m", &c.world.prism_distance_m, &error);
    get(w, "world", "hz_rad", &c.world.hz_rad, &error);
    get(w, "world", "v_rad", &c.world.v_rad, &error);
    get(w, "world", "temperature_c", &c.world.temperature_c, &error);
  }
  const YAML::Node ts = root["total_station"];
  checkKeys(ts, "total_station",
            {"instrument_name", "serial_number", "angle_noise_rad", "distance_noise_m", "measurement_latency_ms",
             "fine_adjust_latency_ms", "positioning_latency_ms", "seed"},
            &error);
  if (ts) {
    get(ts, "total_station", "instrument_name", &c.total_station.instrument_name, &error);
    get(ts, "total_station", "serial_number", &c.total_station.serial_number, &error);
    get(ts, "total_station", "angle_noise_rad", &c.total_station.angle_noise_rad, &error);
    get(ts, "total_station", "distance_noise_m", &c.total_station.distance_noise_m, &error);
    get(ts, "total_station", "measurement_latency_ms", &c.total_station.measurement_latency_ms, &error);
    get(ts, "total_station", "fine_adjust_latency_ms", &c.total_station.fine_adjust_latency_ms, &error);
    get(ts, "total_station", "positioning_latency_ms", &c.total_station.positioning_latency_ms, &error);
    get(ts, "total_station", "seed", &c.total_station.seed, &error);
  }
  // The instrument's true set-up among reference prisms (docs/simulator.md).
  const YAML::Node su = root["station_setup"];
  checkKeys(su, "station_setup",
            {"north_m", "east_m", "height_m", "instrument_height_m", "hz_zero_azimuth_deg", "collimation_arcsec",
             "index_arcsec", "prisms"},
            &error);
  if (su && error.empty()) {
    SimStationSetup& st = c.total_station.setup;
    get(su, "station_setup", "north_m", &st.north_m, &error);
    get(su, "station_setup", "east_m", &st.east_m, &error);
    get(su, "station_setup", "height_m", &st.height_m, &error);
    get(su, "station_setup", "instrument_height_m", &st.instrument_height_m, &error);
    get(su, "station_setup", "hz_zero_azimuth_deg", &st.hz_zero_azimuth_deg, &error);
    get(su, "station_setup", "collimation_arcsec", &st.collimation_arcsec, &error);
    get(su, "station_setup", "index_arcsec", &st.index_arcsec, &error);
    const YAML::Node prisms = su["prisms"];
    if (error.empty() && prisms && !prisms.IsSequence()) error = "station_setup.prisms: expected a list";
    for (std::size_t k = 0; error.empty() && prisms && k < prisms.size(); ++k) {
      const std::string section = "station_setup.prisms[" + std::to_string(k) + "]";
      checkKeys(prisms[k], section, {"name", "north_m", "east_m", "height_m"}, &error);
      SimReferencePrism p;
      get(prisms[k], section, "name", &p.name, &error);
      get(prisms[k], section, "north_m", &p.north_m, &error);
      get(prisms[k], section, "east_m", &p.east_m, &error);
      get(prisms[k], section, "height_m", &p.height_m, &error);
      if (error.empty() && p.name.empty()) error = section + ".name: missing";
      if (error.empty() && std::hypot(p.north_m - st.north_m, p.east_m - st.east_m) < 0.1) {
        error = section + ": less than 0.1 m from the station";
      }
      st.prisms.push_back(p);
    }
  }
  const YAML::Node inc = root["inclinometer"];
  checkKeys(inc, "inclinometer",
            {"protocol", "format", "xdr_order", "noise_deg", "range_deg", "serial", "address", "latency_ms", "seed"},
            &error);
  if (inc) {
    std::string protocol = "jewell-ascii", format = "sim", order = "y-first";
    int address = c.inclinometer.address;
    get(inc, "inclinometer", "protocol", &protocol, &error);
    get(inc, "inclinometer", "format", &format, &error);
    get(inc, "inclinometer", "xdr_order", &order, &error);
    get(inc, "inclinometer", "noise_deg", &c.inclinometer.noise_deg, &error);
    get(inc, "inclinometer", "range_deg", &c.inclinometer.range_deg, &error);
    get(inc, "inclinometer", "serial", &c.inclinometer.serial, &error);
    get(inc, "inclinometer", "address", &address, &error);
    get(inc, "inclinometer", "latency_ms", &c.inclinometer.latency_ms, &error);
    get(inc, "inclinometer", "seed", &c.inclinometer.seed, &error);
    if (error.empty() && protocol != "jewell-ascii" && protocol != "bcd68" && protocol != "nivel") {
      error = "inclinometer.protocol: '" + protocol + "' is not jewell-ascii, bcd68 or nivel";
    }
    // A NIVEL210 measures ±3.00 mrad at most (variant C): its default range, unless given.
    if (protocol == "nivel" && !inc["range_deg"]) c.inclinometer.range_deg = 3.0e-3 * 180.0 / 3.14159265358979323846;
    if (error.empty() && format != "sim" && format != "xdr") error = "inclinometer.format: sim or xdr";
    if (error.empty() && order != "y-first" && order != "x-first") error = "inclinometer.xdr_order: y-first or x-first";
    if (error.empty() && (address < 0 || address > 255)) error = "inclinometer.address: 0-255";
    c.inclinometer.protocol = protocol == "bcd68"   ? InclinometerSimProtocol::kBcd68
                              : protocol == "nivel" ? InclinometerSimProtocol::kNivel
                                                    : InclinometerSimProtocol::kJewellAscii;
    c.inclinometer.xdr = format == "xdr";
    c.inclinometer.xdr_order = order == "x-first" ? devices::XdrOrder::kXFirst : devices::XdrOrder::kYFirst;
    c.inclinometer.address = static_cast<std::uint8_t>(address);
  }
  const YAML::Node tb = root["table"];
  checkKeys(tb, "table", {"port", "framing", "mode_answer", "identity", "max_rate_deg_s", "max_accel_deg_s2"}, &error);
  if (tb) {
    std::string mode_answer = "letters";
    double rate = c.table_limits[0].max_rate_deg_s, accel = c.table_limits[0].max_accel_deg_s2;
    get(tb, "table", "port", &c.table_port, &error);
    get(tb, "table", "framing", &c.table.framing, &error);
    get(tb, "table", "mode_answer", &mode_answer, &error);
    get(tb, "table", "identity", &c.table.identity, &error);
    get(tb, "table", "max_rate_deg_s", &rate, &error);
    get(tb, "table", "max_accel_deg_s2", &accel, &error);
    if (error.empty() && c.table.framing != "line" && c.table.framing != "prefixed") {
      error = "table.framing: line or prefixed";
    }
    if (error.empty() && mode_answer != "letters" && mode_answer != "words") error = "table.mode_answer: letters or words";
    if (error.empty() && (c.table_port < 0 || c.table_port > 65535)) error = "table.port: 0-65535";
    if (error.empty() && (rate <= 0 || accel <= 0)) error = "table.max_rate_deg_s / max_accel_deg_s2 must be > 0";
    c.table.mode_as_words = mode_answer == "words";
    for (auto& l : c.table_limits) {
      l.max_rate_deg_s = rate;
      l.max_accel_deg_s2 = accel;
    }
  }
  if (!error.empty()) return makeError(path + ": " + error);
  return c;
}

SimulatedInstruments::SimulatedInstruments(DeviceSimConfig config, const InstrumentWorld* world)
    : config_(std::move(config)),
      default_world_(config_.world),
      world_(world ? *world : default_world_),
      motion_(config_.table_limits) {
  total_station_ = std::make_unique<GeoComSimulator>(config_.total_station, world_, motion_);
  inclinometer_ = std::make_unique<InclinometerSimulator>(config_.inclinometer, world_, motion_);
  table_ = std::make_unique<AclTableSimulator>(config_.table, motion_);
}

SimulatedInstruments::~SimulatedInstruments() { stop(); }

Status SimulatedInstruments::start() {
  link_dir_ = config_.link_dir;
  if (link_dir_.empty()) {
    char tmpl[] = "/tmp/tsattitude-sim-devices-XXXXXX";
    if (!mkdtemp(tmpl)) return makeError(std::string("mkdtemp: ") + std::strerror(errno));
    link_dir_ = tmpl;
    own_dir_ = true;
  } else if (::mkdir(link_dir_.c_str(), 0755) != 0 && errno != EEXIST) {
    return makeError(link_dir_ + ": mkdir: " + std::strerror(errno));
  }
  if (auto s = total_station_->start(Endpoint{Endpoint::kPty, link_dir_ + "/total_station", 0}); !s) return s;
  if (auto s = inclinometer_->start(Endpoint{Endpoint::kPty, link_dir_ + "/inclinometer", 0}); !s) return s;
  if (auto s = table_->start(Endpoint{Endpoint::kTcp, "", config_.table_port}); !s) return s;
  return {};
}

void SimulatedInstruments::stop() {
  total_station_->stop();
  inclinometer_->stop();
  table_->stop();
  if (own_dir_) {
    ::rmdir(link_dir_.c_str());
    own_dir_ = false;
  }
}

std::string SimulatedInstruments::describeJson() const {
  nlohmann::json j;
  j["total_station"] = total_station_->address();
  j["inclinometer"] = inclinometer_->address();
  j["inclinometer_protocol"] = config_.inclinometer.protocol == InclinometerSimProtocol::kBcd68   ? "bcd68"
                               : config_.inclinometer.protocol == InclinometerSimProtocol::kNivel ? "nivel"
                                                                                                   : "jewell-ascii";
  j["table"] = table_->address();
  if (!config_.total_station.setup.prisms.empty()) {
    nlohmann::json prisms = nlohmann::json::array();
    for (const auto& p : config_.total_station.setup.prisms) prisms.push_back(p.name);
    j["reference_prisms"] = prisms;
  }
  return j.dump();
}

}  // namespace tsattitude::sim
