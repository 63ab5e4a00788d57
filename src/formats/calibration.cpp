#include "tsattitude/formats/calibration.h"

#include <Eigen/LU>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <sstream>

#include "tsattitude/base/file.h"
#include "tsattitude/base/parse.h"
#include "yaml_load.h"
#include "tsattitude/model/rotation.h"

namespace tsattitude::formats {

namespace {

constexpr double kRadToDeg = 57.29577951308232;

// Reads fields out of a YAML tree, remembering the first error with the file, line, column and field path.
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

  // A required (or, with `required` false, optional) member of a map.
  YAML::Node member(const YAML::Node& map, const std::string& parent, const char* key, bool required = true) {
    if (failed()) return {};
    if (!map.IsMap()) {
      fail(map, parent, "expected a map");
      return {};
    }
    YAML::Node n = map[key];
    if (!n.IsDefined() && required) fail(map, join(parent, key), "missing");
    return n;
  }

  double number(const YAML::Node& n, const std::string& field) {
    if (failed()) return 0;
    if (!n.IsScalar()) {
      fail(n, field, "expected a number");
      return 0;
    }
    auto v = parseDouble(trim(n.Scalar()));
    if (!v) {
      fail(n, field, "expected a number, got '" + n.Scalar() + "'");
      return 0;
    }
    if (!std::isfinite(*v)) {
      fail(n, field, "must be finite, got '" + n.Scalar() + "'");
      return 0;
    }
    return *v;
  }

  double number(const YAML::Node& map, const std::string& parent, const char* key) {
    YAML::Node n = member(map, parent, key);
    return failed() ? 0 : number(n, join(parent, key));
  }

  // A number that must be >= `min` (a count, a σ, an rms).
  double atLeast(const YAML::Node& map, const std::string& parent, const char* key, double min) {
    const double v = number(map, parent, key);
    if (!failed() && v < min) fail(map[key], join(parent, key), "must be at least " + formatDouble(min) + ", got " +
                                                                    formatDouble(v));
    return v;
  }

  // A whole number within [min, max] (a count, a row).
  int integer(const YAML::Node& map, const std::string& parent, const char* key, int min, int max) {
    const double v = number(map, parent, key);
    if (failed()) return 0;
    if (v != std::floor(v) || v < min || v > max) {
      fail(map[key], join(parent, key),
           "expected a whole number within [" + std::to_string(min) + ", " + std::to_string(max) + "], got " +
               formatDouble(v));
      return 0;
    }
    return static_cast<int>(v);
  }

  // An rms residual: 0 (none) or at least 1e-12 (so that the weight 1/σ² stays finite).
  double rms(const YAML::Node& map, const std::string& parent, const char* key) {
    const double v = atLeast(map, parent, key, 0);
    if (!failed() && v > 0 && v < 1e-12) fail(map[key], join(parent, key), "must be 0 or at least 1e-12");
    return v;
  }

  std::string text(const YAML::Node& map, const std::string& parent, const char* key) {
    YAML::Node n = member(map, parent, key, false);
    if (failed() || !n.IsDefined() || n.IsNull()) return {};
    if (!n.IsScalar()) {
      fail(n, join(parent, key), "expected text");
      return {};
    }
    return n.Scalar();
  }

  std::vector<double> numbers(const YAML::Node& map, const std::string& parent, const char* key, size_t count) {
    YAML::Node n = member(map, parent, key);
    std::vector<double> out;
    if (failed()) return out;
    const std::string field = join(parent, key);
    if (!n.IsSequence()) {
      fail(n, field, "expected a list of " + std::to_string(count) + " numbers");
      return out;
    }
    if (n.size() != count) {
      fail(n, field, "expected " + std::to_string(count) + " numbers, got " + std::to_string(n.size()));
      return out;
    }
    for (size_t i = 0; i < count; ++i) out.push_back(number(n[i], field + "[" + std::to_string(i) + "]"));
    return out;
  }

  Eigen::Matrix3d rotation(const YAML::Node& map, const char* key) {
    auto v = numbers(map, "", key, 9);
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
    if (failed()) return r;
    r << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
    const double orth = (r.transpose() * r - Eigen::Matrix3d::Identity()).norm();
    if (orth > 1e-6) {
      std::ostringstream s;
      s << "not a rotation: ‖RᵀR − I‖ = " << orth << " > 1e-6";
      fail(map[key], key, s.str());
    } else if (r.determinant() < 0) {
      fail(map[key], key, "not a rotation: det = " + formatDouble(r.determinant()) + " (a reflection)");
    }
    return r;
  }

  static std::string join(const std::string& parent, const char* key) {
    return parent.empty() ? std::string(key) : parent + "." + key;
  }

 private:
  std::string source_;
  std::string error_;
};

Eigen::Vector3d vector3(Reader& rd, const YAML::Node& map, const std::string& parent, const char* key) {
  auto v = rd.numbers(map, parent, key, 3);
  return rd.failed() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(v[0], v[1], v[2]);
}

// Three σ: none negative.
Eigen::Vector3d sigma3(Reader& rd, const YAML::Node& map, const std::string& parent, const char* key) {
  const Eigen::Vector3d v = vector3(rd, map, parent, key);
  if (!rd.failed() && (v.array() < 0).any()) rd.fail(map[key], Reader::join(parent, key), "a σ cannot be negative");
  return v;
}

}  // namespace

namespace {

Result<Calibration> calibrationFromYaml(const YAML::Node& root, const std::string& source) {
  Reader rd(source);
  Calibration c;
  if (!root.IsMap()) return makeError(source + ": expected a YAML map (a tsattitude calibration file)");
  YAML::Node format = rd.member(root, "", "format");
  if (rd.failed()) return makeError(rd.error());
  if (!format.IsScalar() || format.Scalar() != kCalibrationFormat) {
    rd.fail(format, "format", "unknown format version '" + (format.IsScalar() ? format.Scalar() : std::string("?")) +
                                  "' (this program reads " + kCalibrationFormat + ")");
    return makeError(rd.error());
  }
  c.created = rd.text(root, "", "created");
  YAML::Node sensor = rd.member(root, "", "sensor", false);
  if (sensor.IsDefined() && !sensor.IsNull()) {
    c.sensor_serial = rd.text(sensor, "sensor", "serial");
    c.sensor_camera = rd.text(sensor, "sensor", "camera");
  }
  YAML::Node camera = rd.member(root, "", "camera");
  c.camera.ax = rd.number(camera, "camera", "ax");
  c.camera.ay = rd.number(camera, "camera", "ay");
  c.camera.u0 = rd.number(camera, "camera", "u0");
  c.camera.v0 = rd.number(camera, "camera", "v0");
  c.camera.k1 = rd.number(camera, "camera", "k1");
  c.camera.k2 = rd.number(camera, "camera", "k2");
  if (!rd.failed() && (c.camera.ax <= 0 || c.camera.ay <= 0)) {
    rd.fail(camera, "camera", "ax and ay must be positive focal lengths in pixels");
  }
  c.beam_yaw_rad = rd.number(root, "", "beam_yaw_rad");
  if (!rd.failed() && root["beam_pitch_rad"].IsDefined()) c.beam_pitch_rad = rd.number(root, "", "beam_pitch_rad");
  c.camera_from_table = rd.rotation(root, "camera_from_table");
  c.inclinometer_from_table = rd.rotation(root, "inclinometer_from_table");
  c.camera_from_inclinometer = rd.rotation(root, "camera_from_inclinometer");

  YAML::Node sigma = rd.member(root, "", "sigma", false);
  if (!rd.failed() && sigma.IsDefined() && !sigma.IsNull()) {
    CalibrationSigma s;
    YAML::Node sc = rd.member(sigma, "sigma", "camera");
    s.ax = rd.atLeast(sc, "sigma.camera", "ax", 0);
    s.ay = rd.atLeast(sc, "sigma.camera", "ay", 0);
    s.u0 = rd.atLeast(sc, "sigma.camera", "u0", 0);
    s.v0 = rd.atLeast(sc, "sigma.camera", "v0", 0);
    s.k1 = rd.atLeast(sc, "sigma.camera", "k1", 0);
    s.k2 = rd.atLeast(sc, "sigma.camera", "k2", 0);
    s.beam_yaw_rad = rd.atLeast(sigma, "sigma", "beam_yaw_rad", 0);
    s.camera_from_table_rad = sigma3(rd, sigma, "sigma", "camera_from_table_rad");
    s.inclinometer_from_table_rad = sigma3(rd, sigma, "sigma", "inclinometer_from_table_rad");
    c.sigma = s;
  }
  YAML::Node residuals = rd.member(root, "", "residuals", false);
  if (!rd.failed() && residuals.IsDefined() && !residuals.IsNull()) {
    YAML::Node im = rd.member(residuals, "residuals", "imaging", false);
    if (!rd.failed() && im.IsDefined()) {
      ImagingResiduals r;
      r.count = rd.integer(im, "residuals.imaging", "count", 0, 2147483647);
      r.rms_px = rd.rms(im, "residuals.imaging", "rms_px");
      r.rms_deg = rd.rms(im, "residuals.imaging", "rms_deg");
      YAML::Node rejected = rd.member(im, "residuals.imaging", "rejected", false);
      if (!rd.failed() && rejected.IsDefined() && !rejected.IsNull()) {
        if (!rejected.IsSequence()) rd.fail(rejected, "residuals.imaging.rejected", "expected a list");
        for (size_t i = 0; !rd.failed() && i < rejected.size(); ++i) {
          const std::string f = "residuals.imaging.rejected[" + std::to_string(i) + "]";
          RejectedRow row;
          row.row = rd.integer(rejected[i], f, "row", 1, 2147483647);
          row.reason = rd.text(rejected[i], f, "reason");
          r.rejected.push_back(row);
        }
      }
      c.imaging = r;
    }
    YAML::Node inc = rd.member(residuals, "residuals", "inclinometer", false);
    if (!rd.failed() && inc.IsDefined()) {
      InclinometerResiduals r;
      r.count = rd.integer(inc, "residuals.inclinometer", "count", 0, 2147483647);
      r.rms_deg = rd.rms(inc, "residuals.inclinometer", "rms_deg");
      c.inclinometer = r;
    }
  }
  if (!rd.failed() && root["predicted_attitude_sigma_deg"].IsDefined()) {
    c.predicted_attitude_sigma_deg = sigma3(rd, root, "", "predicted_attitude_sigma_deg");
  }
  if (rd.failed()) return makeError(rd.error());
  return c;
}

}  // namespace

Result<Calibration> parseCalibration(const std::string& text, const std::string& source) {
  auto loaded = loadYaml(text, source);
  if (!loaded) return loaded.error();
  try {
    return calibrationFromYaml(*loaded, source);
  } catch (const std::exception& e) {  // a yaml-cpp accessor's exception: a bug here, but never a crash
    return makeError(source + ": cannot read: " + e.what());
  }
}

Result<Calibration> readCalibration(const std::string& path) {
  auto text = readFile(path);
  if (!text) return text.error();
  return parseCalibration(*text, path);
}

namespace {
// A YAML double-quoted scalar that reads back as exactly `s`: '"', '\\' and control bytes escaped.
std::string quoted(const std::string& s) {
  static const char* kHex = "0123456789abcdef";
  std::string out = "\"";
  for (char ch : s) {
    const unsigned char u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (ch == '\n') {
      out += "\\n";
    } else if (ch == '\t') {
      out += "\\t";
    } else if (u < 0x20 || u == 0x7f) {
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 15];
    } else {
      out += ch;
    }
  }
  return out + "\"";
}
std::string list(const double* v, int n) {
  std::string s = "[";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + formatDouble(v[i]);
  return s + "]";
}
std::string rowMajor(const Eigen::Matrix3d& m) {
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> r = m;
  return list(r.data(), 9);
}
}  // namespace

std::string formatCalibration(const Calibration& c) {
  std::ostringstream s;
  s << "format: " << kCalibrationFormat << "\n";
  if (!c.created.empty()) s << "created: " << quoted(c.created) << "\n";
  s << "sensor: {serial: " << quoted(c.sensor_serial) << ", camera: " << quoted(c.sensor_camera) << "}\n";
  s << "camera: {ax: " << formatDouble(c.camera.ax) << ", ay: " << formatDouble(c.camera.ay)
    << ", u0: " << formatDouble(c.camera.u0) << ", v0: " << formatDouble(c.camera.v0)
    << ", k1: " << formatDouble(c.camera.k1) << ", k2: " << formatDouble(c.camera.k2) << "}\n";
  s << "beam_yaw_rad: " << formatDouble(c.beam_yaw_rad) << "\n";
  s << "beam_pitch_rad: " << formatDouble(c.beam_pitch_rad) << "\n";
  s << "camera_from_table: " << rowMajor(c.camera_from_table) << "\n";
  s << "inclinometer_from_table: " << rowMajor(c.inclinometer_from_table) << "\n";
  s << "camera_from_inclinometer: " << rowMajor(c.camera_from_inclinometer) << "\n";
  if (c.sigma) {
    const auto& g = *c.sigma;
    s << "sigma:\n";
    s << "  camera: {ax: " << formatDouble(g.ax) << ", ay: " << formatDouble(g.ay) << ", u0: " << formatDouble(g.u0)
      << ", v0: " << formatDouble(g.v0) << ", k1: " << formatDouble(g.k1) << ", k2: " << formatDouble(g.k2) << "}\n";
    s << "  beam_yaw_rad: " << formatDouble(g.beam_yaw_rad) << "\n";
    s << "  camera_from_table_rad: " << list(g.camera_from_table_rad.data(), 3) << "\n";
    s << "  inclinometer_from_table_rad: " << list(g.inclinometer_from_table_rad.data(), 3) << "\n";
  }
  if (c.imaging || c.inclinometer) {
    s << "residuals:\n";
    if (c.imaging) {
      const auto& r = *c.imaging;
      s << "  imaging: {count: " << r.count << ", rms_px: " << formatDouble(r.rms_px)
        << ", rms_deg: " << formatDouble(r.rms_deg) << ", rejected: [";
      for (size_t i = 0; i < r.rejected.size(); ++i) {
        s << (i ? ", " : "") << "{row: " << r.rejected[i].row << ", reason: " << quoted(r.rejected[i].reason) << "}";
      }
      s << "]}\n";
    }
    if (c.inclinometer) {
      s << "  inclinometer: {count: " << c.inclinometer->count
        << ", rms_deg: " << formatDouble(c.inclinometer->rms_deg) << "}\n";
    }
  }
  if (c.predicted_attitude_sigma_deg) {
    s << "predicted_attitude_sigma_deg: " << list(c.predicted_attitude_sigma_deg->data(), 3)
      << "  # yaw, pitch, roll 1σ this calibration adds to a measurement\n";
  }
  return s.str();
}

Status writeCalibration(const std::string& path, const Calibration& calibration) {
  return writeFileAtomically(path, formatCalibration(calibration));
}

model::SensorModel sensorModel(const Calibration& c, const InstrumentNoise& noise) {
  model::SensorModel m;
  m.camera = c.camera;
  m.camera_from_table = c.camera_from_table;
  m.camera_from_inclinometer = c.camera_from_inclinometer;
  // The imaging rms is a residual distance: per axis it is rms / √2.
  const double spot_sigma_px = (c.imaging && c.imaging->rms_px > 0) ? c.imaging->rms_px / std::sqrt(2.0)
                                                                      : noise.spot_sigma_px;
  m.sigma_beam_rad = model::beamSigmaRad(c.camera, spot_sigma_px, noise.station_sigma_rad);
  m.sigma_up_rad = (c.inclinometer && c.inclinometer->rms_deg > 0) ? c.inclinometer->rms_deg / kRadToDeg
                                                                  : noise.inclinometer_sigma_rad;
  m.inclinometer_range_rad = noise.inclinometer_range_rad;
  // Weights follow the calibration's own residuals. A file without them (a truth or hand-made file) says nothing
  // about how the two directions compare, so eq 7 is solved unweighted, as with the paper's reference solutions;
  // the covariance still propagates the instruments' σ through that estimator.
  if (c.imaging && c.inclinometer && c.imaging->rms_px > 0 && c.inclinometer->rms_deg > 0) {
    m.weight_beam = 1 / (m.sigma_beam_rad * m.sigma_beam_rad);
    m.weight_up = 1 / (m.sigma_up_rad * m.sigma_up_rad);
  } else {
    m.weight_beam = 1;
    m.weight_up = 1;
  }
  return m;
}

}  // namespace tsattitude::formats
