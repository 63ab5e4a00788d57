#include "tsattitude/serial/transport.h"

#include <algorithm>

namespace tsattitude::serial {

bool ByteTransport::ensureOpen(const Clock& clock) {
  if (isOpen()) return true;
  MonoNs now = clock.nowNs();
  if (now < next_attempt_ns_) return false;
  Status opened = open();
  if (opened.ok()) {
    current_delay_ms_ = 0;
    last_open_error_.clear();
    return true;
  }
  last_open_error_ = opened.message();
  current_delay_ms_ = current_delay_ms_ == 0 ? backoff_.initial_ms : std::min(current_delay_ms_ * 2, backoff_.max_ms);
  next_attempt_ns_ = now + static_cast<MonoNs>(current_delay_ms_) * 1'000'000;
  return false;
}

}  // namespace tsattitude::serial
