// vsgrasp-launch: starts the whole system from one launch file.
// See tools/launch/launch_file.h for the format and config/README.md for the
// shipped launch files.

#include <limits.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/io/install_layout.h"
#include "common/runtime/runtime.h"
#include "tools/launch/launch_file.h"
#include "tools/launch/launcher.h"

namespace {

constexpr char kUsage[] =
    "usage: vsgrasp-launch [--check] [--run-dir DIR] FILE\n"
    "  Starts the processes FILE names, in dependency order, waiting for each\n"
    "  one's heartbeat; records every channel into a per-run folder; stops all\n"
    "  within 2 s on SIGINT/SIGTERM. SIGUSR1 prints a status line.\n"
    "  --check        validate FILE, print the start order, start nothing\n"
    "  --run-dir DIR  parent of the per-run folder (default: the file's run_dir)\n";

bool MakeDirs(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  return !ec;
}

// A new folder <parent>/YYYYmmdd-HHMMSS[-N].
std::string NewRunFolderName(const std::string& parent) {
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
  std::string name = parent + "/" + stamp;
  for (int i = 1; access(name.c_str(), F_OK) == 0; ++i) {
    name = parent + "/" + stamp + "-" + std::to_string(i);
  }
  return name;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace vsgrasp::launch;
  bool check_only = false;
  std::string file, run_parent;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (arg == "--check") {
      check_only = true;
    } else if (arg == "--run-dir" && i + 1 < argc) {
      run_parent = argv[++i];
    } else if (!arg.empty() && arg[0] == '-') {
      std::fprintf(stderr, "vsgrasp-launch: error: unknown option '%s'\n%s", arg.c_str(), kUsage);
      return 2;
    } else if (file.empty()) {
      file = arg;
    } else {
      std::fprintf(stderr, "vsgrasp-launch: error: more than one launch file\n");
      return 2;
    }
  }
  if (file.empty()) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  std::ifstream in(file);
  if (!in) {
    std::fprintf(stderr, "vsgrasp-launch: error: cannot read %s: %s\n", file.c_str(),
                 std::strerror(errno));
    return 2;
  }
  std::stringstream text;
  text << in.rdbuf();

  const std::string bin = vsgrasp::io::ExecutableDir();
  // ${LAUNCH_DIR}: the launch file's folder, so that a launch file names the
  // files beside it (a robot's camera.yaml) wherever it is copied to.
  std::error_code ec;
  const std::string launch_dir =
      std::filesystem::absolute(std::filesystem::path(file), ec).parent_path().string();
  auto resolve = [&](const std::string& program) { return ResolveProgram(program, {bin}); };
  LaunchSpec spec;
  std::string run_folder;
  try {
    // Pass 1 finds run_dir (and every error); pass 2 substitutes the real ${RUN_DIR}.
    spec = ParseLaunchFile(text.str(), file,
                           {{"BIN", bin}, {"LAUNCH_DIR", launch_dir}, {"RUN_DIR", "RUN_DIR"}},
                           resolve);
    run_folder = NewRunFolderName(run_parent.empty() ? spec.run_dir : run_parent);
    spec = ParseLaunchFile(text.str(), file,
                           {{"BIN", bin}, {"LAUNCH_DIR", launch_dir}, {"RUN_DIR", run_folder}},
                           resolve);
  } catch (const LaunchFileError& e) {
    std::fprintf(stderr, "vsgrasp-launch: error: %s\n", e.what());
    return 2;
  }

  if (check_only) {
    std::printf("%s: ok; start order:", file.c_str());
    for (const auto& p : spec.processes) std::printf(" %s", p.name.c_str());
    std::printf("\n");
    return 0;
  }

  LauncherOptions options;
  options.run_dir = run_folder;
  options.lcm_url = vsgrasp::runtime::LcmUrl();
  if (spec.record) {
    const auto logger = ResolveProgram("lcm-logger", {bin});
    if (!logger) {
      std::fprintf(stderr,
                   "vsgrasp-launch: error: record = true but lcm-logger is not "
                   "installed (Debian package liblcm-bin)\n");
      return 2;
    }
    options.logger_program = *logger;
    options.record_exclude = spec.record_exclude;
  }
  if (!MakeDirs(run_folder)) {
    std::fprintf(stderr, "vsgrasp-launch: error: cannot create %s: %s\n", run_folder.c_str(),
                 std::strerror(errno));
    return 2;
  }
  setenv("VSGRASP_RUN_DIR", run_folder.c_str(), 1);
  std::printf("[launch] run folder: %s\n", run_folder.c_str());
  std::fflush(stdout);

  std::unique_ptr<lcm::LCM> lcm;
  try {
    lcm = vsgrasp::runtime::OpenLcm();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vsgrasp-launch: error: %s\n", e.what());
    return 1;
  }
  vsgrasp::runtime::InstallStopHandlers();
  return RunLaunch(spec, options, lcm.get());
}
