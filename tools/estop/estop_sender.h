#pragma once

// vsgrasp-estop's logic: publish ESTOP (estop_t, engaged or released) several
// times over a short spell, so that one lost datagram does not lose the stop.
// Every copy is the same message (same utime), so a receiver can tell a repeat
// from a new command; the controller and the drivers treat each copy alike
// (engaging twice is engaging once).
//
// Ownership: borrows the lcm::LCM for the call.

#include <lcm/lcm-cpp.hpp>
#include <string>

#include "vsgrasp_lcm/estop_t.hpp"

namespace vsgrasp::estop {

inline constexpr char kSource[] = "vsgrasp-estop";

struct EstopRequest {
  bool engaged = true;
  std::string reason;     // "" : a default that says engaged or released from the command line
  int copies = 5;         // >= 1
  double spread_s = 0.1;  // the copies go out evenly over this long
};

/// The message the request sends (source kSource, `utime` as given).
vsgrasp_lcm::estop_t MakeEstop(const EstopRequest& request, std::int64_t utime);

/// Publishes `request.copies` copies of MakeEstop(request, now) on ESTOP over
/// `request.spread_s`, and returns the message sent.
vsgrasp_lcm::estop_t SendEstop(lcm::LCM* lcm, const EstopRequest& request);

/// The JSON line vsgrasp-estop prints: {"channel": "ESTOP", "engaged": bool,
/// "source": TEXT, "reason": TEXT, "utime": N, "copies": N, "spread_s": S}.
std::string EstopJson(const vsgrasp_lcm::estop_t& sent, const EstopRequest& request);

}  // namespace vsgrasp::estop
