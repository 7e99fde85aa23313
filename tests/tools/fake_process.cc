// A stand-in process for the launcher's tests: publishes heartbeats like a real
// vsgrasp process, prints, and ends the way a test asks.
//
//   fake_process --name NAME [--running-after S] [--exit-after S] [--exit-code N]
//                [--ignore-sigterm] [--count-file FILE]

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "common/runtime/runtime.h"

int main(int argc, char** argv) {
  std::string name = "FAKE", count_file;
  double running_after_s = 0, exit_after_s = -1;
  int exit_code = 0;
  bool ignore_sigterm = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--name")
      name = next();
    else if (a == "--running-after")
      running_after_s = std::atof(next().c_str());
    else if (a == "--exit-after")
      exit_after_s = std::atof(next().c_str());
    else if (a == "--exit-code")
      exit_code = std::atoi(next().c_str());
    else if (a == "--ignore-sigterm")
      ignore_sigterm = true;
    else if (a == "--count-file")
      count_file = next();
  }
  if (!count_file.empty()) {  // one line per start, so a test can count restarts
    if (FILE* f = std::fopen(count_file.c_str(), "a")) {
      std::fprintf(f, "start\n");
      std::fclose(f);
    }
  }
  vsgrasp::runtime::InstallStopHandlers();
  if (ignore_sigterm) signal(SIGTERM, SIG_IGN);
  auto lcm = vsgrasp::runtime::OpenLcm();
  vsgrasp::runtime::HeartbeatPublisher hb(lcm.get(), name, 20.0);
  std::printf("fake %s up\n", name.c_str());
  std::fflush(stdout);
  std::fprintf(stderr, "fake %s stderr line\n", name.c_str());
  const auto start = std::chrono::steady_clock::now();
  while (!vsgrasp::runtime::StopRequested()) {
    const double t =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (exit_after_s >= 0 && t >= exit_after_s) return exit_code;
    hb.SetState(t >= running_after_s ? vsgrasp_lcm::heartbeat_t::STATE_RUNNING
                                     : vsgrasp_lcm::heartbeat_t::STATE_STARTING);
    hb.Tick(vsgrasp::runtime::WallUtime());
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::printf("fake %s stopping\n", name.c_str());
  return 0;
}
