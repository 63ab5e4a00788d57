// What every device driver shares: the health state, decided once here (as ArduPilot's backends do) rather than
// in each driver, and the metadata every sample carries (monotonic timestamp, source, error count, as PX4's
// messages do).
//
// Health, in order of precedence: kNotConnected (the transport is closed or cannot be opened), kDeviceError (the
// device's last answer was an error code; the code and its name are kept), kOutOfRange (the last reading was
// outside the instrument's rated range), kNoData (connected but no good sample within stale_after), kGood.
// Lifetime: a DeviceBase lives as long as its driver. Threading: one thread at a time (the driver's).
#pragma once

#include <cstdint>
#include <string>

#include "tsattitude/base/clock.h"

namespace tsattitude::devices {

enum class HealthState { kNotConnected, kNoData, kOutOfRange, kDeviceError, kGood };
const char* toString(HealthState state);

struct Health {
  HealthState state = HealthState::kNotConnected;
  int error_code = 0;   // the device's own code when kDeviceError
  std::string detail;   // the code's name, or why not connected / out of range
};

struct SampleMeta {
  MonoNs t_ns = 0;               // CLOCK_MONOTONIC when the reply's last byte arrived
  std::string source;            // the device path or address
  std::uint64_t error_count = 0; // errors (timeouts, bad frames, error codes) so far on this device
};

class DeviceBase {
 public:
  // stale_after_ns: a connected device with no good sample for this long is kNoData.
  DeviceBase(std::string source, const Clock& clock, MonoNs stale_after_ns);
  virtual ~DeviceBase() = default;

  Health health() const;
  std::uint64_t errorCount() const { return error_count_; }
  const std::string& source() const { return source_; }
  const Clock& clock() const { return clock_; }

 protected:
  void onConnected();
  void onDisconnected(std::string why);
  void onGoodSample(MonoNs t_ns);                  // clears device error and out of range
  void onOutOfRange(MonoNs t_ns, std::string what);
  void onDeviceError(int code, std::string name);  // counts an error
  void onProtocolError();                          // a timeout or a bad frame: counts, health follows staleness
  SampleMeta meta(MonoNs t_ns) const { return SampleMeta{t_ns, source_, error_count_}; }

 private:
  std::string source_;
  const Clock& clock_;
  MonoNs stale_after_ns_;
  bool connected_ = false;
  std::string disconnect_reason_ = "never opened";
  bool device_error_ = false;
  int error_code_ = 0;
  std::string error_name_;
  bool out_of_range_ = false;
  std::string range_detail_;
  MonoNs last_good_ns_ = 0;
  bool any_good_ = false;
  std::uint64_t error_count_ = 0;
};

}  // namespace tsattitude::devices
