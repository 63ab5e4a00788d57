// The configuration of tsattituded (docs/daemon.md, example config/tsattituded.yaml): calibration path, devices
// or the synthetic source, instrument noise, alignment, the station's set-up, an optional machine frame, the TCP
// protocol and gpsd-compatible ports, the live view's HTTP port. Read with full validation; every error names the file, line, column and
// field. Value type; relative paths are resolved against the configuration file's folder. Units in the names.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>

#include "tsattitude/base/result.h"

namespace tsattitude::formats {

struct SerialDeviceConfig {
  std::string port;      // e.g. /dev/ttyUSB0
  std::string protocol;  // total station: geocom; inclinometer: jewell-ascii | bcd68 | nivel
  int baud = 0;
};

struct CameraConfig {
  std::string source;  // "aravis:NAME" | "v4l2:/dev/video0" | "replay:DIR"
};

// The virtual sensor built into the daemon for self-tests and benchmarks: a known true pose moving slowly,
// turned into spot, inclinometer and total-station samples with the model's own equations and Gaussian noise.
struct SyntheticConfig {
  double frame_rate_hz = 100;
  double inclinometer_rate_hz = 50;
  double total_station_rate_hz = 50;
  double frame_latency_ms = 25;  // exposure to delivery, as a real camera's transfer
  std::uint64_t seed = 1;
  Eigen::Vector3d prism_nenh_m{100.0, 50.0, 1.5};  // the prism's mean position, station (N, E, H) system
  Eigen::Vector3d attitude_offset_deg{1.0, -0.5, 2.0};  // yaw, pitch, roll relative to facing along the beam
  double motion_amplitude_deg = 0.05;  // slow sinusoidal motion of each angle
  double motion_amplitude_m = 0.002;   // and of each coordinate
  double motion_period_s = 60;
};

struct NoiseConfig {
  double spot_sigma_px = 0.163;               // per axis
  double inclinometer_sigma_deg = 0.0025;     // per axis
  double inclinometer_range_deg = 15;         // rated |η|, |μ|
  double station_angle_sigma_arcsec = 1;      // Hz and V
  double distance_sigma_mm = 1;               // slope distance: mm + ppm
  double distance_sigma_ppm = 1.5;
};

struct StationConfig {
  double north_m = 0, east_m = 0, height_m = 0;  // the station point's coordinates
  double instrument_height_m = 0;                // trunnion axis above the station point
  double hz_zero_azimuth_deg = 0;                // grid azimuth of the instrument's Hz = 0 direction
};

struct MachineConfig {
  Eigen::Vector3d mounting_ypr_deg = Eigen::Vector3d::Zero();  // machine_from_body as eq-10 angles
  Eigen::Vector3d lever_arm_in_body_m = Eigen::Vector3d::Zero();  // prism centre → machine point
};

struct ServerConfig {
  std::string bind = "127.0.0.1";
  int port = 7400;  // 0: any free port (tests)
  int max_clients = 16;
  int history = 1000;             // poses kept for `history`
  int client_buffer_kib = 1024;   // a client whose unsent output exceeds this is dropped
};

struct GpsdConfig {
  bool enabled = false;
  std::string bind = "127.0.0.1";
  int port = 7401;
  int max_clients = 8;
  double rate_hz = 10;  // ATT reports at most this often per client
};

// The live view in the browser (docs/daemon.md "The live view"): HTTP with server-sent events, read-only.
struct HttpConfig {
  bool enabled = false;
  std::string bind = "127.0.0.1";  // an IPv4 address; loopback unless the page is to be seen from elsewhere
  int port = 7402;                 // 0: any free port (tests)
};

struct DaemonConfig {
  std::string path;  // the file it was read from
  std::string calibration;
  std::string source = "devices";  // "devices" | "synthetic"
  SerialDeviceConfig total_station;
  SerialDeviceConfig inclinometer;
  CameraConfig camera;
  SyntheticConfig synthetic;
  NoiseConfig noise;
  double max_sample_age_ms = 100;  // beyond it a pose is stale and invalid
  int frame_queue = 8;             // frames waiting between the camera thread and the event loop
  StationConfig station;
  std::optional<MachineConfig> machine;
  ServerConfig server;
  GpsdConfig gpsd;
  HttpConfig http;
};

Result<DaemonConfig> parseDaemonConfig(const std::string& text, const std::string& source_name,
                                       const std::string& base_dir = ".");
Result<DaemonConfig> readDaemonConfig(const std::string& path);

}  // namespace tsattitude::formats
