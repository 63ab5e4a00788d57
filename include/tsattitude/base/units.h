// The angle units, once for the whole tree: π and the factors between radians, degrees and arc seconds. Internally
// every angle is in radians (docs/math.md); degrees and arc seconds appear only where a person or an instrument
// speaks them (files, the protocol, the table controller, reports), converted with these.
#pragma once

namespace tsattitude {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2 * kPi;
inline constexpr double kRadPerDeg = kPi / 180;
inline constexpr double kDegPerRad = 180 / kPi;
inline constexpr double kArcsecPerRad = kDegPerRad * 3600;
inline constexpr double kRadPerArcsec = kRadPerDeg / 3600;

constexpr double degToRad(double deg) { return deg * kRadPerDeg; }
constexpr double radToDeg(double rad) { return rad * kDegPerRad; }

}  // namespace tsattitude
