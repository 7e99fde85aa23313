#pragma once

// The launch file of vsgrasp-launch: which processes to start, in what order,
// and what to do when one ends. A small INI-like format, documented in
// config/README.md:
//
//   # a comment
//   [launch]
//   run_dir = runs             # per-run folders are made inside (default "runs")
//   record = true              # lcm-logger records every channel (default true)
//   record_exclude = CAMERA_IMAGE  # channels (a regex) not to record; default none
//   status_interval_s = 5      # status line period; 0 turns it off
//
//   [process sim]
//   command = vsgrasp-sim --realtime --seed 1
//   heartbeat = SIM            # waits for HEARTBEAT_SIM; "none": does not wait
//   after = perception         # started once these are running
//   respawn = on-failure       # never | on-failure | always
//   max_restarts = 3
//   startup_timeout_s = 20     # first RUNNING heartbeat within this time
//   exit_with = false          # when it ends, stop everything and exit with its code
//
// Parsing checks everything that can be checked before anything starts:
// unknown sections and keys, bad values, missing programs, unknown or cyclic
// dependencies. Each error names the file, the line and the reason.

#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace vsgrasp::launch {

enum class Respawn { kNever, kOnFailure, kAlways };

struct ProcessSpec {
  std::string name;
  int line = 0;                   // line of its [process NAME] header
  std::vector<std::string> argv;  // command split into words; argv[0] resolved
  std::string heartbeat;          // HEARTBEAT_<heartbeat>; empty: don't wait
  std::vector<std::string> after;
  Respawn respawn = Respawn::kNever;
  int max_restarts = 3;
  double startup_timeout_s = 20.0;
  bool exit_with = false;
};

struct LaunchSpec {
  std::string run_dir = "runs";
  bool record = true;
  /// A regex of channels lcm-logger leaves out (e.g. CAMERA_IMAGE: 27 MB per
  /// second at 30 Hz); empty records everything.
  std::string record_exclude;
  double status_interval_s = 5.0;
  /// In start order: every process comes after all its `after` entries.
  std::vector<ProcessSpec> processes;
};

/// A launch file error: "FILE:LINE: reason".
class LaunchFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Finds a program: a path with '/' must be an executable file; a bare name is
/// looked up in `search_dirs` (the launcher's own bin/ first), then in $PATH.
/// Returns the resolved path, or nullopt.
std::optional<std::string> ResolveProgram(const std::string& program,
                                          const std::vector<std::string>& search_dirs);

/// Parses launch-file text. `variables` are substituted as ${NAME} in commands
/// (the launcher passes BIN, LAUNCH_DIR and RUN_DIR). `resolve` maps a program name to its
/// path or nullopt (ResolveProgram in the launcher; a fake in tests). Throws
/// LaunchFileError for the first problem found.
LaunchSpec ParseLaunchFile(
    const std::string& text, const std::string& filename,
    const std::map<std::string, std::string>& variables,
    const std::function<std::optional<std::string>(const std::string&)>& resolve);

/// Splits a command line into words: whitespace separates, single and double
/// quotes group, backslash escapes one character. Throws std::invalid_argument
/// for an unterminated quote.
std::vector<std::string> SplitCommand(const std::string& command);

}  // namespace vsgrasp::launch
