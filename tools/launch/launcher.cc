#include "tools/launch/launcher.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>
#include <vector>

#include "common/runtime/runtime.h"
#include "vsgrasp_lcm/heartbeat_t.hpp"

namespace vsgrasp::launch {

namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::atomic<bool> g_status_requested{false};
void OnStatusSignal(int) { g_status_requested.store(true); }

const char* StateName(int8_t state) {
  switch (state) {
    case vsgrasp_lcm::heartbeat_t::STATE_STARTING:
      return "STARTING";
    case vsgrasp_lcm::heartbeat_t::STATE_RUNNING:
      return "RUNNING";
    case vsgrasp_lcm::heartbeat_t::STATE_DEGRADED:
      return "DEGRADED";
    case vsgrasp_lcm::heartbeat_t::STATE_ERROR:
      return "ERROR";
    case vsgrasp_lcm::heartbeat_t::STATE_STOPPING:
      return "STOPPING";
    default:
      return "?";
  }
}

// One line-buffered output stream of a child, printed with its name in front.
struct OutputPipe {
  int fd = -1;
  FILE* sink = stdout;
  std::string pending;
};

struct Child {
  const ProcessSpec* spec = nullptr;
  enum State { kWaiting, kStarting, kRunning, kRestartPending, kEnded } state = kWaiting;
  pid_t pid = -1;
  int restarts = 0;
  Clock::time_point started;
  Clock::time_point restart_at;
  OutputPipe out, err;
  // From its heartbeats.
  bool has_heartbeat = false;
  Clock::time_point last_heartbeat;
  vsgrasp_lcm::heartbeat_t heartbeat{};
  int heartbeats_in_window = 0;
  Clock::time_point window_start = Clock::now();
  double heartbeat_rate_hz = 0;
};

void PrintLines(const std::string& name, OutputPipe& pipe, bool flush_all) {
  size_t start = 0;
  for (;;) {
    const size_t nl = pipe.pending.find('\n', start);
    if (nl == std::string::npos) break;
    std::fprintf(pipe.sink, "[%s] %s\n", name.c_str(),
                 pipe.pending.substr(start, nl - start).c_str());
    start = nl + 1;
  }
  pipe.pending.erase(0, start);
  if (flush_all && !pipe.pending.empty()) {
    std::fprintf(pipe.sink, "[%s] %s\n", name.c_str(), pipe.pending.c_str());
    pipe.pending.clear();
  }
  std::fflush(pipe.sink);
}

// Reads what is available; returns false at end of file.
bool ReadPipe(const std::string& name, OutputPipe& pipe) {
  char buf[4096];
  const ssize_t n = read(pipe.fd, buf, sizeof buf);
  if (n > 0) {
    pipe.pending.append(buf, static_cast<size_t>(n));
    PrintLines(name, pipe, false);
    return true;
  }
  if (n < 0 && (errno == EAGAIN || errno == EINTR)) return true;
  PrintLines(name, pipe, true);
  close(pipe.fd);
  pipe.fd = -1;
  return false;
}

// fork + exec with stdout/stderr on pipes and the child in its own process
// group, so a terminal's Ctrl-C reaches only the launcher, which then stops
// the children in order.
pid_t Spawn(const std::vector<std::string>& argv, OutputPipe* out, OutputPipe* err) {
  int out_fds[2], err_fds[2];
  if (pipe(out_fds) != 0) return -1;
  if (pipe(err_fds) != 0) {
    close(out_fds[0]);
    close(out_fds[1]);
    return -1;
  }
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    dup2(out_fds[1], STDOUT_FILENO);
    dup2(err_fds[1], STDERR_FILENO);
    close(out_fds[0]);
    close(out_fds[1]);
    close(err_fds[0]);
    close(err_fds[1]);
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    std::fprintf(stderr, "exec %s failed: %s\n", args[0], std::strerror(errno));
    _exit(127);
  }
  close(out_fds[1]);
  close(err_fds[1]);
  if (pid < 0) {
    close(out_fds[0]);
    close(err_fds[0]);
    return -1;
  }
  setpgid(pid, pid);  // also from the parent: no race with the first kill()
  out->fd = out_fds[0];
  err->fd = err_fds[0];
  fcntl(out->fd, F_SETFL, O_NONBLOCK);
  fcntl(err->fd, F_SETFL, O_NONBLOCK);
  return pid;
}

std::string DescribeStatus(int status) {
  if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("killed by signal ") + strsignal(WTERMSIG(status));
  return "ended";
}

class Supervisor {
 public:
  Supervisor(const LaunchSpec& spec, const LauncherOptions& options, lcm::LCM* lcm)
      : spec_(spec), options_(options), lcm_(lcm) {
    for (const auto& proc : spec_.processes) {
      Child c;
      c.spec = &proc;
      children_.push_back(c);
    }
    lcm_->subscribe("HEARTBEAT_.*", &Supervisor::OnHeartbeat, this);
  }

  int Run() {
    if (!options_.logger_program.empty()) StartLogger();
    auto last_status = Clock::now();
    while (!runtime::StopRequested() && !finished_) {
      StartWhatIsReady();
      Poll(50);
      ReapChildren();
      CheckStartupTimeouts();
      if (g_status_requested.exchange(false) ||
          (spec_.status_interval_s > 0 && SecondsSince(last_status) >= spec_.status_interval_s)) {
        PrintStatus();
        last_status = Clock::now();
      }
    }
    if (runtime::StopRequested()) Note("stop requested: stopping every process");
    StopAll();
    return exit_code_;
  }

 private:
  void Note(const std::string& text) {
    std::fprintf(stdout, "[launch] %s\n", text.c_str());
    std::fflush(stdout);
  }

  void StartLogger() {
    const std::string log_path = options_.run_dir + "/lcm.log";
    logger_argv_ = {options_.logger_program, "--quiet", "--force", "--lcm-url=" + options_.lcm_url};
    if (!options_.record_exclude.empty()) {
      // lcm-logger's -v inverts -c: log every channel that does not match.
      logger_argv_.push_back("--invert-channels");
      logger_argv_.push_back("--channel=" + options_.record_exclude);
    }
    logger_argv_.push_back(log_path);
    logger_.pid = Spawn(logger_argv_, &logger_.out, &logger_.err);
    if (logger_.pid < 0) {
      Note("cannot start lcm-logger: " + std::string(std::strerror(errno)));
    } else {
      Note("recording " +
           (options_.record_exclude.empty() ? std::string("every channel")
                                            : "every channel but " + options_.record_exclude) +
           " to " + log_path);
    }
  }

  bool DependenciesRunning(const Child& c) const {
    for (const auto& dep : c.spec->after) {
      for (const auto& other : children_) {
        if (other.spec->name == dep && other.state != Child::kRunning) return false;
      }
    }
    return true;
  }

  void StartChild(Child& c) {
    c.pid = Spawn(c.spec->argv, &c.out, &c.err);
    c.err.sink = stderr;
    if (c.pid < 0) {
      Note("cannot start " + c.spec->name + ": " + std::strerror(errno));
      Finish(1);
      return;
    }
    c.started = Clock::now();
    c.has_heartbeat = false;
    Note("started " + c.spec->name + " (pid " + std::to_string(c.pid) + ")" +
         (c.spec->heartbeat.empty() ? "" : ", waiting for HEARTBEAT_" + c.spec->heartbeat));
    c.state = c.spec->heartbeat.empty() ? Child::kRunning : Child::kStarting;
  }

  void StartWhatIsReady() {
    for (auto& c : children_) {
      if (finished_) return;
      if (c.state == Child::kWaiting && DependenciesRunning(c)) StartChild(c);
      if (c.state == Child::kRestartPending && Clock::now() >= c.restart_at) StartChild(c);
    }
  }

  void Poll(int timeout_ms) {
    std::vector<pollfd> fds;
    std::vector<std::pair<Child*, OutputPipe*>> owners;
    fds.push_back({lcm_->getFileno(), POLLIN, 0});
    owners.push_back({nullptr, nullptr});
    auto add = [&](Child* c, OutputPipe* p) {
      if (p->fd >= 0) {
        fds.push_back({p->fd, POLLIN, 0});
        owners.push_back({c, p});
      }
    };
    for (auto& c : children_) {
      add(&c, &c.out);
      add(&c, &c.err);
    }
    add(&logger_, &logger_.out);
    add(&logger_, &logger_.err);
    const int n = poll(fds.data(), fds.size(), timeout_ms);
    if (n <= 0) return;
    if (fds[0].revents & POLLIN) runtime::DrainLcm(*lcm_);
    for (size_t i = 1; i < fds.size(); ++i) {
      if (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) {
        Child* c = owners[i].first;
        ReadPipe(c == &logger_ ? "logger" : c->spec->name, *owners[i].second);
      }
    }
  }

  void DrainPipes(Child& c) {
    while (c.out.fd >= 0 && ReadPipe(c.spec->name, c.out) && HasData(c.out.fd)) {
    }
    while (c.err.fd >= 0 && ReadPipe(c.spec->name, c.err) && HasData(c.err.fd)) {
    }
  }

  static bool HasData(int fd) {
    pollfd p{fd, POLLIN, 0};
    return poll(&p, 1, 0) > 0;
  }

  void ReapChildren() {
    int status = 0;
    for (;;) {
      const pid_t pid = waitpid(-1, &status, WNOHANG);
      if (pid <= 0) return;
      if (pid == logger_.pid) {
        logger_.pid = -1;
        Note("lcm-logger " + DescribeStatus(status));
        continue;
      }
      for (auto& c : children_) {
        if (c.pid != pid) continue;
        c.pid = -1;
        DrainPipes(c);
        OnChildEnded(c, status);
      }
    }
  }

  void OnChildEnded(Child& c, int status) {
    if (stopping_) {
      c.state = Child::kEnded;
      Note(c.spec->name + " stopped (" + DescribeStatus(status) + ")");
      return;
    }
    const bool failed = !(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    const std::string how = DescribeStatus(status);
    if (c.spec->exit_with) {
      Note(c.spec->name + " " + how + "; stopping the launch with its result");
      c.state = Child::kEnded;
      Finish(WIFEXITED(status) ? WEXITSTATUS(status) : 1);
      return;
    }
    const bool policy =
        c.spec->respawn == Respawn::kAlways || (c.spec->respawn == Respawn::kOnFailure && failed);
    if (policy && c.restarts < c.spec->max_restarts) {
      ++c.restarts;
      c.state = Child::kRestartPending;
      c.restart_at = Clock::now() + std::chrono::seconds(1);
      Note(c.spec->name + " " + how + "; restarting in 1 s (restart " + std::to_string(c.restarts) +
           " of " + std::to_string(c.spec->max_restarts) + ")");
      return;
    }
    c.state = Child::kEnded;
    Note(c.spec->name + " " + how +
         (policy ? "; no restarts left" : "; respawn policy: no restart") +
         "; stopping the launch");
    Finish(1);
  }

  void CheckStartupTimeouts() {
    for (auto& c : children_) {
      if (c.state == Child::kStarting && SecondsSince(c.started) > c.spec->startup_timeout_s) {
        Note(c.spec->name + " sent no RUNNING heartbeat on HEARTBEAT_" + c.spec->heartbeat +
             " within " + std::to_string(c.spec->startup_timeout_s) + " s; stopping the launch");
        Finish(1);
        return;
      }
    }
  }

  void OnHeartbeat(const lcm::ReceiveBuffer*, const std::string&,
                   const vsgrasp_lcm::heartbeat_t* msg) {
    for (auto& c : children_) {
      if (c.spec->heartbeat != msg->process || c.pid < 0) continue;
      c.has_heartbeat = true;
      c.heartbeat = *msg;
      c.last_heartbeat = Clock::now();
      ++c.heartbeats_in_window;
      const double window = SecondsSince(c.window_start);
      if (window >= 2.0) {
        c.heartbeat_rate_hz = c.heartbeats_in_window / window;
        c.heartbeats_in_window = 0;
        c.window_start = Clock::now();
      }
      if (c.state == Child::kStarting && msg->state == vsgrasp_lcm::heartbeat_t::STATE_RUNNING) {
        c.state = Child::kRunning;
        char text[160];
        std::snprintf(text, sizeof text, "%s is running (first heartbeat after %.2f s)",
                      c.spec->name.c_str(), SecondsSince(c.started));
        Note(text);
      }
    }
  }

  void PrintStatus() {
    std::string line = "status:";
    for (const auto& c : children_) {
      char part[256];
      const char* state = c.state == Child::kWaiting          ? "waiting"
                          : c.state == Child::kRestartPending ? "restarting"
                          : c.state == Child::kEnded          ? "ended"
                                                              : nullptr;
      if (state != nullptr) {
        std::snprintf(part, sizeof part, " | %s %s", c.spec->name.c_str(), state);
      } else if (!c.has_heartbeat) {
        std::snprintf(part, sizeof part, " | %s pid %d, no heartbeat yet", c.spec->name.c_str(),
                      c.pid);
      } else {
        std::snprintf(part, sizeof part,
                      " | %s %s, loop %.1f Hz, overruns %lld, errors %lld, heartbeat %.1f s ago "
                      "(%.1f Hz), restarts %d",
                      c.spec->name.c_str(), StateName(c.heartbeat.state), c.heartbeat.loop_rate_hz,
                      static_cast<long long>(c.heartbeat.overruns),
                      static_cast<long long>(c.heartbeat.errors), SecondsSince(c.last_heartbeat),
                      c.heartbeat_rate_hz, c.restarts);
      }
      line += part;
    }
    Note(line);
  }

  void Finish(int code) {
    if (!finished_) exit_code_ = code;
    finished_ = true;
  }

  // SIGTERM to every child, SIGKILL to what is left after the grace period;
  // lcm-logger last, so it records the others' final messages.
  void StopAll() {
    stopping_ = true;
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(options_.stop_grace_s));
    for (auto it = children_.rbegin(); it != children_.rend(); ++it) {
      if (it->pid > 0) kill(-it->pid, SIGTERM);
    }
    auto any_alive = [&] {
      for (const auto& c : children_) {
        if (c.pid > 0) return true;
      }
      return false;
    };
    // Keep 10% of the grace for the logger.
    const auto children_deadline = deadline - (deadline - Clock::now()) / 10;
    while (any_alive() && Clock::now() < children_deadline) {
      Poll(20);
      ReapChildren();
    }
    for (auto& c : children_) {
      if (c.pid > 0) {
        Note(c.spec->name + " did not stop within the grace period: killing it");
        kill(-c.pid, SIGKILL);
      }
    }
    if (logger_.pid > 0) kill(logger_.pid, SIGINT);
    while ((any_alive() || logger_.pid > 0) && Clock::now() < deadline) {
      Poll(10);
      ReapChildren();
    }
    if (logger_.pid > 0) kill(logger_.pid, SIGKILL);
    // Collect whatever was killed.
    while (any_alive() || logger_.pid > 0) {
      Poll(10);
      ReapChildren();
    }
    Note("all processes stopped; run folder: " + options_.run_dir);
  }

  const LaunchSpec& spec_;
  const LauncherOptions& options_;
  lcm::LCM* lcm_;
  std::vector<Child> children_;
  Child logger_;
  std::vector<std::string> logger_argv_;
  bool finished_ = false;
  bool stopping_ = false;
  int exit_code_ = 0;
};

}  // namespace

int RunLaunch(const LaunchSpec& spec, const LauncherOptions& options, lcm::LCM* lcm) {
  struct sigaction sa {};
  sa.sa_handler = OnStatusSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGUSR1, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
  Supervisor supervisor(spec, options, lcm);
  return supervisor.Run();
}

}  // namespace vsgrasp::launch
