// GeoComSimulator: a Leica robotic total station speaking GeoCOM ASCII (docs/devices.md B §1.10 checklist) over a
// pseudo-terminal. It keeps ATR/LOCK state, EDM mode, DoMeasure state, lock status and the SYSTIME clock; takes its
// true Hz, V and distance from the InstrumentWorld at the table's current angles; adds Gaussian angle and distance
// noise; answers after a measurement latency. Requests are parsed with the driver's own codec (parseGeoComLine),
// so a CRC on a request is checked (RC_COM 3101 on mismatch) and returned in the reply.
// Choices where B is silent ([inference], documented in docs/simulator.md): an unparseable line gets
// %R1P,3080,0:0 (GRC_COM_CANT_DECODE_REQ); an unknown RPC gets RC_COM 3081; AUT_LockIn without LOCK mode or
// without a successful FineAdjust gets GRC_AUT_NOT_ENABLED (8714); with the lock lost, GetSimpleMea answers 1285
// (angles only, distance 0).
// Faults (any thread): silence, garble, hang-up (SimulatorBase); injectReturnCode; loseLock.
#pragma once

#include <atomic>
#include <map>
#include <mutex>
#include <random>
#include <string>

#include "tsattitude/serial/splitters.h"
#include "tsattitude/sim/devices/keyed_noise.h"
#include "tsattitude/sim/devices/simulator.h"
#include "tsattitude/sim/devices/world.h"

namespace tsattitude::sim {

struct GeoComSimConfig {
  std::string instrument_name = "TS15 R400 (tsattitude-sim)";
  long serial_number = 1234567;
  double angle_noise_rad = 4.85e-6;  // 1″, the paper's station
  double distance_noise_m = 0.0006;  // 0.6 mm
  int measurement_latency_ms = 20;
  int fine_adjust_latency_ms = 300;
  std::uint32_t seed = 1;
  // true: the noise is a function of (seed, the table's demanded angles, the draw's index since the last demand)
  // (sim/devices/keyed_noise.h), so the same pose read the same way gives the same numbers (the virtual bench).
  bool pose_keyed_noise = false;
};

class GeoComSimulator final : public SimulatorBase {
 public:
  GeoComSimulator(GeoComSimConfig config, const InstrumentWorld& world, TableMotion& table);
  // Stops the thread before this class's members go (the base destructor would be too late).
  ~GeoComSimulator() override { stop(); }

  // The next `count` replies to `rpc` (-1: any RPC) carry RC = rc (or RC_COM = rc when as_com).
  void injectReturnCode(int rpc, int rc, int count = 1, bool as_com = false);
  void loseLock();
  // The lock is lost once the station has answered `measurements` more distance measurements (TMC_GetSimpleMea,
  // TMC_QuickDist): a lock lost in the middle of a client's readings, between its lock check and its last sample.
  void loseLockAfter(int measurements) { lose_lock_after_ = measurements; }
  int lockStatus() const { return lock_status_; }
  bool lockMode() const { return lock_on_; }
  int edmMode() const { return edm_mode_; }

 protected:
  void onBytes(const std::uint8_t* data, std::size_t n, MonoNs now) override;
  void onNewConnection() override { splitter_.reset(); }

 private:
  void handleLine(std::string_view line, MonoNs now);

  GeoComSimConfig config_;
  const InstrumentWorld& world_;
  TableMotion& table_;
  serial::LineSplitter splitter_{1024};
  MonoNs boot_ns_;

  std::atomic<bool> atr_on_{false}, lock_on_{false};
  std::atomic<int> edm_mode_{2}, lock_status_{0};
  std::atomic<int> lose_lock_after_{-1};
  bool fine_adjusted_ = false;
  bool distance_valid_ = false;

  std::mutex inject_mutex_;
  struct Injection {
    int rc;
    int count;
    bool as_com;
  };
  std::map<int, Injection> injections_;
  PoseKeyedNoise keyed_;
  double noise(MonoNs now) {
    return config_.pose_keyed_noise ? keyed_.next(table_, now) : std::normal_distribution<double>(0.0, 1.0)(rng());
  }
};

}  // namespace tsattitude::sim
