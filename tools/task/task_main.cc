// vsgrasp-task: ask the controller for a task from the command line, on the
// real robot or in simulation (the same protocol), and follow it to its end.
//
//   vsgrasp-task fetch NAME+SERIAL [--deliver X,Y,YAW] [--timeout S]
//   vsgrasp-task cancel [--wait S]
//
// The logic is tools/task/task_follower.h and task_cancel.h; this file wires
// flags to them. Exit codes: fetch 0 success, 1 failure, 2 bad arguments,
// 3 internal error (e.g. LCM could not start), 4 timeout, 130 cancelled
// (Ctrl-C); cancel 0 cancelled or nothing to cancel, 1 not confirmed or no
// controller.

#include <cstdio>
#include <cstdlib>
#include <string>

#include "common/io/cli.h"
#include "common/runtime/runtime.h"
#include "tools/task/task_cancel.h"
#include "tools/task/task_follower.h"

namespace {

using vsgrasp::cli::CliError;

constexpr const char* kTool = "vsgrasp-task";

constexpr char kUsage[] = R"(usage:
  vsgrasp-task fetch NAME+SERIAL [--deliver X,Y,YAW] [--timeout S]
      Sends TASK_REQUEST FETCH for the object (payload name + serial, e.g. Cu1),
      to be delivered at X,Y,YAW in the base's odometry frame (m, m, rad;
      default 0,0,0: where the base driver started), follows SERVO_STATUS until
      the task ends and prints one JSON line:
        {"outcome": "success"|"failure"|"timeout"|"cancelled", "object": "Cu",
         "serial": "1", "failure_reason": TEXT or null, "elapsed_s": S,
         "final_phase": NAME or null, "task_id": N, "acknowledged": BOOL}
      --timeout S  wall seconds before giving up (default 600); the task is
                   then cancelled. Ctrl-C cancels it too.
      Exit: 0 success, 1 failure, 4 timeout, 130 cancelled.
  vsgrasp-task cancel [--wait S]
      Cancels the task the controller is running (learns its id from
      SERVO_STATUS within S seconds, default 1) and waits for IDLE; prints
        {"outcome": "cancelled"|"unconfirmed"|"nothing_to_cancel"|"no_controller",
         "task_id": N, "final_phase": NAME or null}
      Exit: 0 cancelled or nothing to cancel, 1 otherwise.
  vsgrasp-task --help

LCM: $LCM_DEFAULT_URL, else the project's default URL. Bad arguments exit 2.
)";

double ParsePositiveSeconds(const std::string& text, const std::string& what) {
  const double s = vsgrasp::cli::ParseFiniteDouble(text, what);
  if (s <= 0) throw CliError(what + " must be > 0 s");
  return s;
}

int Fetch(int argc, char** argv) {
  vsgrasp::task::FetchRequest request;
  bool have_object = false;
  for (vsgrasp::cli::ArgReader args(argc - 1, argv + 1); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--deliver") {
      vsgrasp::task::ParseDeliverPose(args.Value(), &request);
    } else if (a == "--timeout") {
      request.timeout_s = ParsePositiveSeconds(args.Value(), "--timeout");
    } else if (!a.empty() && a[0] == '-') {
      throw CliError("unknown option '" + a + "' for fetch (see --help)");
    } else if (have_object) {
      throw CliError("fetch takes one object, got '" + a + "' too (see --help)");
    } else {
      vsgrasp::task::ParseObjectId(a, &request);
      have_object = true;
    }
  }
  if (!have_object) throw CliError("fetch needs an object NAME+SERIAL, e.g. Cu1 (see --help)");
  vsgrasp::runtime::InstallStopHandlers();
  auto lcm = vsgrasp::runtime::OpenLcm();
  vsgrasp::task::TaskFollower follower(lcm.get(), request, vsgrasp::task::NewTaskId());
  const vsgrasp::task::TaskOutcome outcome = follower.Run(vsgrasp::runtime::StopRequested);
  std::printf("%s\n", outcome.Json().c_str());
  return outcome.ExitCode();
}

int Cancel(int argc, char** argv) {
  double wait_s = 1.0;
  for (vsgrasp::cli::ArgReader args(argc - 1, argv + 1); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--wait") {
      wait_s = ParsePositiveSeconds(args.Value(), "--wait");
    } else {
      throw CliError("unknown argument '" + a + "' for cancel (see --help)");
    }
  }
  auto lcm = vsgrasp::runtime::OpenLcm();
  vsgrasp::task::TaskCanceller canceller(lcm.get());
  const vsgrasp::task::CancelOutcome outcome = canceller.Run(wait_s);
  std::printf("%s\n", outcome.Json().c_str());
  return outcome.ExitCode();
}

int Main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
  }
  if (argc < 2) throw CliError("missing subcommand (fetch or cancel); see --help");
  const std::string command = argv[1];
  if (command == "fetch") return Fetch(argc, argv);
  if (command == "cancel") return Cancel(argc, argv);
  throw CliError("unknown subcommand '" + command + "' (expected fetch or cancel)");
}

}  // namespace

int main(int argc, char** argv) { return vsgrasp::cli::RunCli(kTool, Main, argc, argv); }
