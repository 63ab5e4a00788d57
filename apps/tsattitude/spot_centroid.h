// A stand-in spot centroid for `probe camera` until the spot module's SpotFinder is on main: the brightest pixel,
// then the background-subtracted centre of mass in a 13×13 window around it (background: the window's border
// mean). Good enough to show a spot is there and roughly where; the daemon uses the spot module.
#pragma once

#include "tsattitude/camera/frame.h"

#include <algorithm>
#include <cstdint>

namespace tsattitude::cli {

struct SpotCentroid {
  bool valid = false;
  double u_px = 0.0;
  double v_px = 0.0;
  std::uint32_t peak = 0;
};

inline SpotCentroid findSpotCentroid(const camera::Frame& frame) {
  SpotCentroid result;
  int best_u = 0, best_v = 0;
  for (int v = 0; v < frame.height; ++v) {
    for (int u = 0; u < frame.width; ++u) {
      const std::uint32_t p = frame.pixel(u, v);
      if (p > result.peak) {
        result.peak = p;
        best_u = u;
        best_v = v;
      }
    }
  }
  constexpr int kHalf = 6;
  const int u0 = std::max(0, best_u - kHalf), u1 = std::min(frame.width - 1, best_u + kHalf);
  const int v0 = std::max(0, best_v - kHalf), v1 = std::min(frame.height - 1, best_v + kHalf);
  double border = 0.0;
  int border_n = 0;
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      if (u == u0 || u == u1 || v == v0 || v == v1) {
        border += frame.pixel(u, v);
        ++border_n;
      }
    }
  }
  const double background = border_n > 0 ? border / border_n : 0.0;
  double sum = 0.0, su = 0.0, sv = 0.0;
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      const double w = frame.pixel(u, v) - background;
      sum += w;
      su += w * u;
      sv += w * v;
    }
  }
  // A spot: a peak well above the local background carrying most of the window's excess.
  if (sum > 0.0 && result.peak > background + 10.0) {
    result.valid = true;
    result.u_px = su / sum;
    result.v_px = sv / sum;
  }
  return result;
}

}  // namespace tsattitude::cli
