#pragma once

// The supervisor behind vsgrasp-launch: starts the processes of a LaunchSpec in
// order, waits for each one's first RUNNING heartbeat before starting what
// depends on it, prefixes their output with their names, restarts them by
// their respawn policy, records every channel with lcm-logger, prints a status
// line, and stops everything cleanly on SIGINT/SIGTERM: SIGTERM to all, then
// SIGKILL to whatever is left after 2 s.
//
// A process that ends and is not restarted stops the whole launch (a robot
// missing one of its processes is not safe to leave running); with exit_with
// set, its exit code becomes the launcher's.

#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <string>

#include "tools/launch/launch_file.h"

namespace vsgrasp::launch {

struct LauncherOptions {
  std::string run_dir;         // this run's folder (made by the caller)
  std::string logger_program;  // lcm-logger's path; empty: no recording
  std::string record_exclude;  // channels regex lcm-logger leaves out; empty: none
  std::string lcm_url;
  double stop_grace_s = 2.0;  // SIGTERM, then SIGKILL after this long
};

/// Runs the launch to its end. Returns the process exit code: 0 after a stop
/// by signal or when an exit_with process ended with 0; that process's code
/// otherwise; 1 when a process failed to start or ended without respawn.
/// Borrows `lcm`.
int RunLaunch(const LaunchSpec& spec, const LauncherOptions& options, lcm::LCM* lcm);

}  // namespace vsgrasp::launch
