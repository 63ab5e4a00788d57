// What the daemon's pipeline consumes, one type per source: a spot per camera frame, an inclinometer sample, a
// total-station sample; each device's health is the device layer's (devices::Health), named on the wire by
// protocolName(). The real drivers (devices/, camera/ + spot/) and the
// synthetic source feed these through thin adapters. Every sample carries its host monotonic timestamp
// (CLOCK_MONOTONIC ns: for a frame, the exposure; for a serial reading, its arrival), its source and its error
// count. Value types, trivially copyable (no allocation when a frame crosses the queue). Radians, pixels, metres.
#pragma once

#include <cstdint>
#include <string>

#include "tsattitude/base/clock.h"
#include "tsattitude/devices/device.h"

namespace tsattitude::daemon {

struct SpotSample {
  std::uint64_t frame_seq = 0;
  MonoNs t_ns = 0;          // exposure time, host monotonic
  MonoNs delivered_ns = 0;  // when the camera thread handed it over (for frame-to-pose latency)
  double u_px = 0, v_px = 0;
  double sigma_u_px = 0, sigma_v_px = 0;
  bool valid = false;
  const char* reason = "";  // why not valid; a string with static lifetime
  double sigma_t_ns = 0;    // t_ns's 1σ (sample_timing.h)
};

struct InclinometerSample {
  MonoNs t_ns = 0;         // when the reading was measured (sample_timing.h)
  double eta_rad = 0, mu_rad = 0;
  const char* source = "";  // e.g. "jewell-ascii:/dev/ttyUSB1", "synthetic"; static lifetime
  std::uint32_t error_count = 0;  // the driver's parse/transport errors so far
  double sigma_t_ns = 0;          // t_ns's 1σ (sample_timing.h)
};

struct StationSample {
  MonoNs t_ns = 0;         // when the reading was measured (sample_timing.h)
  double hz_rad = 0, v_rad = 0, slope_distance_m = 0;
  bool locked = false;  // ATR lock on the prism; an unlocked sample is not used
  const char* source = "";
  std::uint32_t error_count = 0;
  double sigma_t_ns = 0;  // t_ns's 1σ (sample_timing.h)
};

// The state as the protocol writes it (docs/protocol.md): "not_connected", "no_data", "out_of_range",
// "device_error", "good".
const char* protocolName(devices::HealthState state);

}  // namespace tsattitude::daemon
