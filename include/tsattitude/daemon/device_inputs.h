// DeviceInputs: the real instruments behind `source: devices` (docs/daemon.md "The devices"). Each device runs on
// its own thread, because the drivers block (a GeoCOM RPC waits up to its timeout, FineAdjust up to 8 s, a camera
// frame up to its timeout); the event loop never calls a driver. The threads hand their samples over without
// blocking the loop: spot samples through the FrameQueue, instrument samples through a small mailbox (a fixed
// ring per instrument behind a mutex held for a copy, and an eventfd the loop watches), health as a snapshot.
//
//  * Total station (GeoCOM): set up for tracking as docs/devices.md B §1.8 says (LOCK on, which switches ATR on;
//    AUT_FineAdjust onto the prism; AUT_LockIn; EDM continuous tracking mode; TMC_DoMeasure TMC_DEF_DIST), then
//    TMC_GetSimpleMea in a loop. A reply without a distance (1285: the lock is lost) becomes an unlocked sample
//    (poses flagged total_station_not_locked) and the lock is re-acquired; MOT_ReadLockStatus is checked every
//    second as well. After a hang-up the driver reopens the port with backoff and the set-up is done again.
//  * Reference check (optional `reference_check:`, docs/daemon.md): every every_s, or when requested, the station
//    thread stops tracking, turns the station to each reference point (AUT_MakePositioning to the direction the
//    set-up predicts, AUT_FineAdjust, both faces by default), measures it, compares it with the prediction
//    (model/reference_check.h), turns back to the sensor's prism's last direction and sets up tracking again.
//    While it runs no station samples are handed on and checking() is true; a failed check sets moved() until
//    setStation() loads a new set-up. A check waits until the sensor's prism has been tracked once (its direction
//    is where the station turns back to); reference prisms must lie beyond AUT_FineAdjust's tracking range
//    (0.08 rad) from the sensor's prism, or the re-lock could take one of them.
//  * Inclinometer: one poll per reading, as fast as the sensor answers.
//  * Camera: FrameSource (reconnects by itself after the camera vanishes) → SpotFinder → FrameQueue.
//
// Timestamps (host CLOCK_MONOTONIC): a polled instrument's sample is stamped at the midpoint of request and
// reply (error at most half the round trip, ≈ 10 ms for the station); a frame at its host completion time minus
// half the exposure (the transfer time after the exposure is not known and not subtracted).
// Plausibility: a reading outside what the instrument can measure (Hz outside [0, 2π), V outside [0, π], a
// slope distance outside [kMinSlopeDistanceM, kMaxSlopeDistanceM]; the inclinometer's rated range, checked by its driver) is
// never handed on: the device's health becomes out_of_range with the value, and poses go stale.
// Lifetime: start() … stop() (or destruction). stop(budget) asks every thread to end and waits at most the budget:
// a driver blocked in a device that no longer answers (Aravis retries each GigE Vision control command 5 × 500 ms,
// and stopping a camera takes several; a GeoCOM RPC waits its timeout) must not hold up a service's exit. Threads
// still inside a driver then are left to finish on their own, without handing anything more over, and stop()
// returns false: the object must then live as long as the process (Daemon keeps it), since those threads use it.
// Without a budget (the destructor) stop() joins every thread, however long their drivers take.
// Threading: drain() and the report accessors on the loop thread; everything else internal.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "tsattitude/base/unique_fd.h"
#include "tsattitude/daemon/frame_queue.h"
#include "tsattitude/daemon/inputs.h"
#include "tsattitude/daemon/live_image.h"
#include "tsattitude/formats/daemon_config.h"
#include "tsattitude/model/reference_check.h"

namespace tsattitude::devices {
class GeoComTotalStation;
}

namespace tsattitude::daemon {

// 10 km: beyond any total station's range on a prism (a TS15 measures to 3.5 km on one); a reading beyond is a
// corrupt frame.
inline constexpr double kMaxSlopeDistanceM = 10000.0;
// 0.5 m: below every total station's shortest EDM distance on a prism (1.5 m for a TS15); a shorter one is a
// zero or corrupt reading.
inline constexpr double kMinSlopeDistanceM = 0.5;

// One reference check's outcome. A point whose prism is not found at its predicted direction fails (the station
// moved more than the search range). `error`: the instrument failed during the check; such a check is not
// passed, but it does not judge the set-up (moved() stays as it was).
struct ReferenceCheckReport {
  std::int64_t utc_ns = 0;
  double duration_s = 0;
  bool passed = false;
  std::string error;
  model::ReferenceCheckResult result;
};

struct DeviceReport {
  DeviceHealth health;
  std::string source;
  std::uint32_t errors = 0;
  std::string detail;  // the camera's describe()
  // The camera's counters (FrameSource stats): frames lost between camera and consumer, incomplete frames,
  // GigE packets never received and received after a resend request, reconnections.
  std::uint64_t frames_dropped = 0, frames_incomplete = 0, missing_packets = 0, resent_packets = 0, reconnects = 0;
};

class DeviceInputs {
 public:
  // image: when not null, every frame is offered to it (the live view's camera image; it copies at a bounded rate).
  DeviceInputs(const formats::DaemonConfig& config, FrameQueue& frames, LiveImage* image = nullptr);
  ~DeviceInputs();
  DeviceInputs(const DeviceInputs&) = delete;
  DeviceInputs& operator=(const DeviceInputs&) = delete;

  Status start();
  // True when every thread has ended (joined); false when some were still inside a driver call after budget_ms
  // (they are named in the log and detached; see Lifetime). budget_ms < 0: wait for all, however long.
  bool stop(int budget_ms = -1);

  // Readable while instrument samples wait; drain() hands each to its callback (oldest first) and re-arms it.
  int fd() const { return event_.get(); }
  void drain(const std::function<void(const InclinometerSample&)>& on_inclinometer,
             const std::function<void(const StationSample&)>& on_station);

  DeviceReport camera() const;
  DeviceReport inclinometer() const;
  DeviceReport station() const;
  std::uint64_t droppedSamples() const { return dropped_.load(); }

  // The reference check (any thread).
  void requestReferenceCheck() { check_requested_ = true; }
  bool checking() const { return checking_.load(); }
  bool moved() const { return moved_.load(); }
  // A new set-up: the checks predict from it, and moved() is cleared.
  void setStation(const formats::StationConfig& station);
  struct CheckCounts {
    std::uint64_t checks = 0, failed = 0;
  };
  CheckCounts checkCounts() const;
  std::optional<ReferenceCheckReport> lastCheck() const;

 private:
  // A bounded FIFO of samples (capacity items.size()), under mutex_: a push when full drops the oldest.
  template <typename T>
  struct Ring {
    std::vector<T> items;
    size_t head = 0, size = 0;
    // True when the oldest sample was dropped to make room.
    bool push(const T& s) {
      const bool full = size == items.size();
      if (full) {
        head = (head + 1) % items.size();
        --size;
      }
      items[(head + size) % items.size()] = s;
      ++size;
      return full;
    }
    bool pop(T* out) {
      if (size == 0) return false;
      *out = items[head];
      head = (head + 1) % items.size();
      --size;
      return true;
    }
  };
  struct Slot {
    DeviceReport report;
    bool logged_good = false;
  };

  void stationThread();
  // Measures the reference points and turns back to (back_hz, back_v) when have_back; returns whether tracking
  // was set up again.
  bool runReferenceCheck(devices::GeoComTotalStation& ts, bool have_back, double back_hz_rad, double back_v_rad);
  void inclinometerThread();
  void cameraThread();
  // Runs body on a new thread that marks itself ended (ended_[index]) when body returns.
  void spawn(const char* name, void (DeviceInputs::*body)());
  void setHealth(Slot& slot, DeviceHealth health, std::uint32_t errors, const char* who);
  void signal();
  // Sleeps up to ms, returning early (false) when stopping.
  bool pause(int ms);

  formats::DaemonConfig config_;
  FrameQueue& frames_;
  LiveImage* image_;
  std::string station_source_, inclinometer_source_, camera_source_;
  UniqueFd event_;
  mutable std::mutex mutex_;  // rings, slots
  Ring<InclinometerSample> inclinometer_ring_;
  Ring<StationSample> station_ring_;
  Slot station_, inclinometer_, camera_;
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<bool> stop_{false};
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  std::vector<std::thread> threads_;
  std::vector<const char*> thread_names_;
  std::vector<bool> ended_;  // under stop_mutex_
  // Set (under handover_mutex_) when stop() left threads behind: from then on they hand nothing to frames_ (which
  // belongs to the caller and may be gone) and report no health.
  std::mutex handover_mutex_;
  std::atomic<bool> abandoned_{false};

  std::atomic<bool> check_requested_{false}, checking_{false}, moved_{false};
  mutable std::mutex check_mutex_;  // station_set_up_, set_up_generation_, last_check_, counts_
  formats::StationConfig station_set_up_;
  std::uint64_t set_up_generation_ = 0;
  std::optional<ReferenceCheckReport> last_check_;
  CheckCounts counts_;
};

}  // namespace tsattitude::daemon
