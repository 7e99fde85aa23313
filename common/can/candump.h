#pragma once

// CanFrame as text in the form of can-utils' `candump -L` (its log format), for the
// tests' golden frames and for logs that can-utils' `canplayer` and `log2asc` read:
//
//   frame    0E3#0B040000803F      3 hex digits of id (8 for an extended id), '#',
//                                  two uppercase hex digits a data byte
//            0E3#                  a data frame with dlc 0
//            0E3#R  0E3#R2         a remote frame (with the dlc asked for when not 0)
//   line     (1703210000.123456) can0 0E3#0B040000803F
//
// The parser is exact about the frame (id width 3 or 8, whole bytes, at most 8, hex
// in either case, '.' between bytes allowed as can-utils allows it) and returns an
// error message instead of throwing, since it reads log files. The text functions
// allocate (std::string): they are for logs and tests, not the per-cycle path.
// can-utils ships these as programs, not as a C++ library, hence this file.

#include <string>
#include <string_view>

#include "common/can/can_frame.h"

namespace vsgrasp {

/// "0E3#0B040000803F". Demands a valid frame.
std::string FormatCandumpFrame(const CanFrame& frame);

/// "(0.000000) can0 0E3#0B040000803F": `time_s` seconds with 6 decimals.
std::string FormatCandumpLine(double time_s, std::string_view interface, const CanFrame& frame);

struct CandumpParse {
  bool ok = false;
  CanFrame frame;         // when ok
  double time_s = 0;      // ParseCandumpLine only
  std::string interface;  // ParseCandumpLine only
  std::string error;      // when !ok: one line, quoting the input
};

/// Parses "ID#DATA" / "ID#R[n]".
CandumpParse ParseCandumpFrame(std::string_view text);

/// Parses "(TIME) IFACE ID#DATA" (trailing spaces and a trailing '\n' allowed).
CandumpParse ParseCandumpLine(std::string_view line);

}  // namespace vsgrasp
