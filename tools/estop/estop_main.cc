// vsgrasp-estop: engage (or release) the emergency stop from the command line.
//
//   vsgrasp-estop [--release] [--reason TEXT]
//
// Publishes ESTOP five times over 100 ms (tools/estop/estop_sender.h) and
// prints what it sent as one JSON line. Exit codes: 0 sent, 2 bad arguments,
// 3 LCM could not start.

#include <cstdio>
#include <string>

#include "common/io/cli.h"
#include "common/runtime/runtime.h"
#include "tools/estop/estop_sender.h"

namespace {

using vsgrasp::cli::CliError;

constexpr char kUsage[] = R"(usage: vsgrasp-estop [--release] [--reason TEXT]
  Publishes ESTOP (estop_t) engaged, or released with --release, with source
  "vsgrasp-estop" and the reason, five copies over 100 ms so one lost datagram
  does not lose it, and prints {"channel": "ESTOP", "engaged": BOOL, "source":
  "vsgrasp-estop", "reason": TEXT, "utime": N, "copies": 5, "spread_s": 0.1}.
  While engaged the controller commands zero motion and the drivers latch a
  stop; releasing does not restart a task (ENABLE the base, send a new task).
  LCM: $LCM_DEFAULT_URL, else the project's default URL.
)";

int Main(int argc, char** argv) {
  vsgrasp::estop::EstopRequest request;
  for (vsgrasp::cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--release") {
      request.engaged = false;
    } else if (a == "--reason") {
      request.reason = args.Value();
      if (request.reason.empty()) throw CliError("--reason needs a non-empty text");
    } else {
      throw CliError("unknown argument '" + a + "' (see --help)");
    }
  }
  auto lcm = vsgrasp::runtime::OpenLcm();
  const vsgrasp_lcm::estop_t sent = vsgrasp::estop::SendEstop(lcm.get(), request);
  std::printf("%s\n", vsgrasp::estop::EstopJson(sent, request).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return vsgrasp::cli::RunCli("vsgrasp-estop", Main, argc, argv); }
