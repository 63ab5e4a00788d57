// Inclinometer wire formats (docs/devices.md B §2.2), pure: bytes in, readings out, no I/O.
//
// Jewell-style ASCII, polled with `*<tt><ss>XY<CR><LF>` (target 99, source 00 by default):
//   SIM  `$-00.920,-00.210,030.045,N1212`  X, Y in degrees, temperature °C, serial number;
//   XDR  `$YXXDR,A,<Y>,D,N,A,<X>,D,E,C,<T>,C,T-<sn>*hh` with an NMEA checksum; unit D (degrees) or M (µrad).
//   B gives the XDR order as Y first (transducer N) then X (transducer E), but its example lists the same two numbers
//   in the order of the SIM example (X first). Which reading a sensor uses is configurable (XdrOrder); both are
//   tested. Error replies look like `ERR XY-SO BAD PARAMETER`.
// Binary 0x68 (Jewell DMH, many ±15° sensors): `68 LEN ADDR CMD DATA… CHK`, LEN counts LEN…CHK, CHK = low byte of
//   the sum LEN…last data byte; read = 0x04, reply 0x84 with X, Y, T as 3-byte BCD `SXX.XXX` (sign nibble ≠ 0 is
//   negative), degrees and °C.
// Threading: pure functions. Units: radians out (degrees on the wire).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "tsattitude/base/result.h"

namespace tsattitude::devices {

struct InclinometerReading {
  double x_rad = 0;
  double y_rad = 0;
  double temperature_c = 0;
  bool has_temperature = false;
  std::string serial;  // from SIM/XDR lines
};

enum class XdrOrder { kYFirst, kXFirst };

enum class JewellLineKind { kReading, kDeviceError, kNotForUs, kMalformed, kBadChecksum };
struct JewellParse {
  JewellLineKind kind = JewellLineKind::kNotForUs;
  InclinometerReading reading;
  std::string error;  // the device's own text for kDeviceError, what was wrong otherwise
};

std::string jewellPollCommand(std::string_view target = "99", std::string_view source = "00");
JewellParse parseJewellLine(std::string_view line, XdrOrder order = XdrOrder::kYFirst);
// For the simulator: the reply lines.
std::string formatJewellSim(double x_deg, double y_deg, double t_c, std::string_view serial);
std::string formatJewellXdr(double x_deg, double y_deg, double t_c, std::string_view serial,
                            XdrOrder order = XdrOrder::kYFirst);
// XOR of the bytes between '$' and '*', as two upper-case hex digits.
std::string nmeaChecksum(std::string_view body);

constexpr std::uint8_t kBcd68Sync = 0x68;
constexpr std::uint8_t kBcd68Read = 0x04;
constexpr std::size_t kBcd68ReplySize = 14;

std::string bcd68ReadRequest(std::uint8_t address = 0x00);
std::string bcd68Frame(std::uint8_t address, std::uint8_t command, std::string_view data);
enum class Bcd68Status { kOk, kBadChecksum, kMalformed, kOtherCommand };
struct Bcd68Parse {
  Bcd68Status status = Bcd68Status::kMalformed;
  std::uint8_t address = 0;
  std::uint8_t command = 0;
  InclinometerReading reading;
  std::string error;
};
// One whole frame (as FrameSplitter cuts it: 0x68 first, size = LEN + 1).
Bcd68Parse parseBcd68Frame(const std::uint8_t* frame, std::size_t size);
// 3-byte BCD SXX.XXX; nullopt-like error when a digit is not 0-9.
Result<double> decodeBcd3(const std::uint8_t* bytes);
Result<std::string> encodeBcd3(double value);  // |value| < 100, 3 decimals

}  // namespace tsattitude::devices
