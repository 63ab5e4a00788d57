#include "tsattitude/calib/sensor.h"

#include <yaml-cpp/yaml.h>

#include <cmath>

#include "tsattitude/base/file.h"
#include "tsattitude/model/rotation.h"

namespace tsattitude::calib {

namespace {

constexpr double kRadPerDeg = 0.017453292519943295;
constexpr double kRadPerArcsec = kRadPerDeg / 3600;

Eigen::Matrix3d paperMounting() {
  Eigen::Matrix3d m;
  m << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  return m;
}

std::string where(const std::string& source, const YAML::Node& node, const std::string& field) {
  const YAML::Mark mark = node.Mark();
  std::string s = source;
  if (!mark.is_null()) s += ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
  return s + ": " + field;
}

Result<double> positive(const std::string& source, const YAML::Node& parent, const char* key, const std::string& path,
                        bool required, double fallback) {
  const YAML::Node n = parent[key];
  if (!n) {
    if (required) return makeError(where(source, parent, path + key) + " is missing");
    return fallback;
  }
  double v = 0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    return makeError(where(source, n, path + key) + ": expected a number");
  }
  if (!std::isfinite(v) || v <= 0) return makeError(where(source, n, path + key) + ": expected a positive number");
  return v;
}

Result<Eigen::Matrix3d> rotation(const std::string& source, const YAML::Node& parent, const char* key,
                                 const std::string& path, const Eigen::Matrix3d& fallback) {
  const YAML::Node n = parent[key];
  if (!n) return fallback;
  if (!n.IsSequence() || n.size() != 9) {
    return makeError(where(source, n, path + key) + ": expected 9 numbers (row-major rotation)");
  }
  Eigen::Matrix3d m;
  for (int i = 0; i < 9; ++i) {
    try {
      m(i / 3, i % 3) = n[i].as<double>();
    } catch (const YAML::Exception&) {
      return makeError(where(source, n[i], path + key) + ": expected a number");
    }
  }
  if (!model::isRotation(m, 1e-6)) {
    return makeError(where(source, n, path + key) + ": not a proper rotation (orthonormal, det +1, to 1e-6)");
  }
  return m;
}

}  // namespace

model::CameraIntrinsics SensorDescription::idealCamera() const {
  const double f = focal_length_m / pixel_size_m;
  return {f, f, 0.5 * width_px, 0.5 * height_px, 0, 0};
}

SensorDescription SensorDescription::paper() {
  SensorDescription s;
  s.name = "TS-attitude sensor (Gao et al. 2017): 1280x1024, 5.3 um, 12 mm";
  s.camera_from_table = paperMounting();
  s.camera_from_inclinometer = paperMounting();
  return s;
}

Result<SensorDescription> parseSensorDescription(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    return makeError(source + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
                     ": not YAML: " + e.msg);
  }
  if (!root.IsMap()) return makeError(source + ": expected a YAML mapping");
  if (!root["format"] || root["format"].as<std::string>("") != kSensorFormat) {
    return makeError(source + ": format: expected '" + std::string(kSensorFormat) + "'");
  }
  static const char* const kKnown[] = {"format", "name", "camera", "mounting", "noise"};
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>("");
    if (std::find(std::begin(kKnown), std::end(kKnown), key) == std::end(kKnown)) {
      return makeError(where(source, kv.first, key) + ": unknown key");
    }
  }
  SensorDescription s = SensorDescription::paper();
  s.name = root["name"].as<std::string>("");
  const YAML::Node camera = root["camera"];
  if (!camera || !camera.IsMap()) return makeError(source + ": camera: missing (pixel_size_um, focal_length_mm, image_size_px)");
  auto pixel = positive(source, camera, "pixel_size_um", "camera.", true, 0);
  if (!pixel) return pixel.error();
  auto focal = positive(source, camera, "focal_length_mm", "camera.", true, 0);
  if (!focal) return focal.error();
  s.pixel_size_m = *pixel * 1e-6;
  s.focal_length_m = *focal * 1e-3;
  const YAML::Node size = camera["image_size_px"];
  if (!size || !size.IsSequence() || size.size() != 2) {
    return makeError(where(source, size ? size : camera, "camera.image_size_px") + ": expected [width, height]");
  }
  try {
    s.width_px = size[0].as<int>();
    s.height_px = size[1].as<int>();
  } catch (const YAML::Exception&) {
    return makeError(where(source, size, "camera.image_size_px") + ": expected two integers");
  }
  if (s.width_px <= 0 || s.height_px <= 0) {
    return makeError(where(source, size, "camera.image_size_px") + ": expected positive sizes");
  }
  if (const YAML::Node mounting = root["mounting"]) {
    auto ct = rotation(source, mounting, "camera_from_table", "mounting.", s.camera_from_table);
    if (!ct) return ct.error();
    auto ci = rotation(source, mounting, "camera_from_inclinometer", "mounting.", s.camera_from_inclinometer);
    if (!ci) return ci.error();
    s.camera_from_table = *ct;
    s.camera_from_inclinometer = *ci;
    if (const YAML::Node yaw = mounting["beam_yaw_deg"]) {
      try {
        s.beam_yaw_rad = yaw.as<double>() * kRadPerDeg;
      } catch (const YAML::Exception&) {
        return makeError(where(source, yaw, "mounting.beam_yaw_deg") + ": expected a number");
      }
    }
  }
  if (const YAML::Node noise = root["noise"]) {
    auto spot = positive(source, noise, "spot_px", "noise.", false, s.noise.spot_sigma_px);
    if (!spot) return spot.error();
    auto incl = positive(source, noise, "inclinometer_deg", "noise.", false, s.noise.inclinometer_sigma_rad / kRadPerDeg);
    if (!incl) return incl.error();
    auto station = positive(source, noise, "total_station_arcsec", "noise.", false,
                            s.noise.station_sigma_rad / kRadPerArcsec);
    if (!station) return station.error();
    auto table = positive(source, noise, "table_arcsec", "noise.", false, s.noise.table_sigma_rad / kRadPerArcsec);
    if (!table) return table.error();
    auto range = positive(source, noise, "inclinometer_range_deg", "noise.", false,
                          s.inclinometer_range_rad / kRadPerDeg);
    if (!range) return range.error();
    s.noise.spot_sigma_px = *spot;
    s.noise.inclinometer_sigma_rad = *incl * kRadPerDeg;
    s.noise.station_sigma_rad = *station * kRadPerArcsec;
    s.noise.table_sigma_rad = *table * kRadPerArcsec;
    s.inclinometer_range_rad = *range * kRadPerDeg;
  }
  return s;
}

Result<SensorDescription> readSensorDescription(const std::string& path) {
  auto text = readFile(path);
  if (!text) return text.error();
  return parseSensorDescription(*text, path);
}

}  // namespace tsattitude::calib
