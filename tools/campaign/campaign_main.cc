// vsgrasp-campaign: N randomized simulated episodes, a table and a JSON summary.
//
//   vsgrasp-campaign --trials N --seed S [--config default|paper|both] [--scenario FILE]
//                    [--timeout S] [--wall-timeout S] [--depth-scale LO,HI]
//                    [--out DIR] [--resume] [--jobs N] [--no-plots]
//   vsgrasp-campaign --summarize DIR [--no-plots]
//
// Trial i runs vsgrasp-episode with the seed TrialSeed(S, i) and what
// DrawTrial(S, i) drew (object, depth guess scale; tools/campaign/campaign.h),
// on a scenario whose randomize.target is that object (the simulator draws the
// start pose, lighting and slip from the seed). --jobs N runs N episodes at
// once, each on its own LCM port. Each finished trial is appended to
// DIR/trials.jsonl as soon as the trials before it are (trial order), so an
// interrupted campaign keeps its trials
// (--resume continues it, --summarize summarizes it). At the end: the table
// (stdout), DIR/summary.json, PNG plots in DIR (vsgrasp-campaign-plot) and, as
// the last stdout line, the summary JSON.
//
// Exit status: 0 the campaign ran (whatever its success rate), 2 bad
// arguments, 3 an internal error, 130 interrupted (the summary of the trials
// done is still printed).

#include <fcntl.h>
#include <limits.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "common/io/cli.h"
#include "common/io/install_layout.h"
#include "common/runtime/udp_ports.h"
#include "tools/campaign/campaign.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using vsgrasp::cli::CliError;
namespace campaign = vsgrasp::campaign;

constexpr char kUsage[] =
    "usage: vsgrasp-campaign --trials N --seed S [options]\n"
    "       vsgrasp-campaign --summarize DIR\n"
    "  --config NAME      default | paper | both (both: each trial under both, same seed)\n"
    "  --mode M[,M]       how each episode runs: plain (lockstep, as fast as it goes; the\n"
    "                     default) | realtime (the wall clock) | hil (the wall clock with the\n"
    "                     arm and base drivers in the loop); two modes: each trial in both,\n"
    "                     same seed, paired in the summary (e.g. plain,hil)\n"
    "  --scenario FILE    base scenario (default simulator/scenarios/randomized.json); its\n"
    "                     randomize.target lists the objects to draw from\n"
    "  --timeout S        simulated seconds per episode before it fails (default 240)\n"
    "  --wall-timeout S   wall seconds per episode before it is stopped (default 120 + 5 x "
    "timeout)\n"
    "  --depth-scale LO,HI  range of the depth guess scale (default 0.7,1.3)\n"
    "  --out DIR          where trials.jsonl, summary.json, plots and trial folders go\n"
    "                     (default runs/campaigns/campaign-<time>-seed<S>)\n"
    "  --resume           continue the campaign in --out (same seed), skipping finished trials\n"
    "  --jobs N           run N episodes at once, each on its own LCM port (default 1); the\n"
    "                     results are the same as one at a time, recorded in trial order\n"
    "                     (README, \"Several episodes at once\", has what 2 gains on 2 cores)\n"
    "  --no-plots         do not write the PNG plots\n";

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

struct Options {
  int trials = -1;
  long long seed = -1;
  std::vector<std::string> configs = {"default"};
  std::vector<std::string> modes = {"plain"};
  std::string scenario = vsgrasp::io::DataPath("simulator/scenarios/randomized.json");
  double timeout_s = 240;
  double wall_timeout_s = -1;
  double depth_lo = 0.7, depth_hi = 1.3;
  std::string out, summarize;
  bool resume = false, plots = true;
  int jobs = 1;
};

long long WholeNumber(const std::string& text, const std::string& what, double lo, double hi) {
  const double v = vsgrasp::cli::ParseFiniteDouble(text, what);
  if (v != static_cast<double>(static_cast<long long>(v)) || v < lo || v > hi) {
    throw CliError(what + ": expected a whole number in [" +
                   std::to_string(static_cast<long long>(lo)) + ", " +
                   std::to_string(static_cast<long long>(hi)) + "]");
  }
  return static_cast<long long>(v);
}

Options Parse(int argc, char** argv) {
  Options o;
  for (vsgrasp::cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (a == "--trials") {
      o.trials = static_cast<int>(WholeNumber(args.Value(), "--trials", 1, 100000));
    } else if (a == "--seed") {
      o.seed = WholeNumber(args.Value(), "--seed", 0, 9.0e15);
    } else if (a == "--config") {
      const std::string c = args.Value();
      if (c == "both")
        o.configs = {"default", "paper"};
      else if (c == "default" || c == "paper")
        o.configs = {c};
      else
        throw CliError("--config: default, paper or both");
    } else if (a == "--mode") {
      o.modes.clear();
      std::stringstream list(args.Value());
      for (std::string m; std::getline(list, m, ',');) {
        const auto& known = campaign::EpisodeModes();
        if (std::find(known.begin(), known.end(), m) == known.end())
          throw CliError("--mode: '" + m + "' is not plain, realtime or hil");
        if (std::find(o.modes.begin(), o.modes.end(), m) != o.modes.end())
          throw CliError("--mode: '" + m + "' twice");
        o.modes.push_back(m);
      }
      if (o.modes.empty()) throw CliError("--mode: expected plain, realtime or hil");
    } else if (a == "--scenario") {
      o.scenario = args.Value();
    } else if (a == "--timeout") {
      o.timeout_s = vsgrasp::cli::ParseFiniteDouble(args.Value(), "--timeout");
      if (o.timeout_s <= 0) throw CliError("--timeout must be > 0");
    } else if (a == "--wall-timeout") {
      o.wall_timeout_s = vsgrasp::cli::ParseFiniteDouble(args.Value(), "--wall-timeout");
      if (o.wall_timeout_s <= 0) throw CliError("--wall-timeout must be > 0");
    } else if (a == "--depth-scale") {
      const std::string v = args.Value();
      const size_t comma = v.find(',');
      if (comma == std::string::npos) throw CliError("--depth-scale: expected LO,HI");
      o.depth_lo = vsgrasp::cli::ParseFiniteDouble(v.substr(0, comma), "--depth-scale");
      o.depth_hi = vsgrasp::cli::ParseFiniteDouble(v.substr(comma + 1), "--depth-scale");
      if (!(o.depth_lo >= 0.5 && o.depth_hi <= 2.0 && o.depth_lo <= o.depth_hi)) {
        throw CliError("--depth-scale: need 0.5 <= LO <= HI <= 2 (the controller's range)");
      }
    } else if (a == "--out") {
      o.out = args.Value();
    } else if (a == "--jobs") {
      o.jobs = static_cast<int>(WholeNumber(args.Value(), "--jobs", 1, 16));
    } else if (a == "--resume") {
      o.resume = true;
    } else if (a == "--no-plots") {
      o.plots = false;
    } else if (a == "--summarize") {
      o.summarize = args.Value();
    } else {
      throw CliError("unknown argument '" + a + "' (see --help)");
    }
  }
  if (!o.summarize.empty()) return o;
  if (o.trials < 0) throw CliError("--trials N is required");
  if (o.seed < 0) throw CliError("--seed S is required");
  if (o.wall_timeout_s < 0) o.wall_timeout_s = 120 + 5 * o.timeout_s;
  if (o.configs.size() * o.modes.size() > 2) {
    throw CliError("--config both runs one --mode (a summary pairs two variants at most)");
  }
  return o;
}

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// One episode process: argv[0] run with stdout captured (a non-blocking pipe)
// and stderr to a file, in its own process group, so it can be stopped as a
// whole (SIGTERM to the group, SIGKILL 15 s later) at its wall deadline or when
// the campaign is interrupted. Several run at once under --jobs; the campaign
// polls them all. Never throws.
class EpisodeProcess {
 public:
  EpisodeProcess(const std::vector<std::string>& args, const std::string& stderr_path,
                 double wall_timeout_s)
      : stderr_path_(stderr_path), start_(Now()) {
    out_.wall_timeout_s = wall_timeout_s;
    int pipe_fd[2];
    if (pipe(pipe_fd) != 0) {
      Fail(std::string("pipe: ") + std::strerror(errno));
      return;
    }
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    pid_ = fork();
    if (pid_ < 0) {
      Fail(std::string("fork: ") + std::strerror(errno));
      close(pipe_fd[0]);
      close(pipe_fd[1]);
      return;
    }
    if (pid_ == 0) {
      setpgid(0, 0);
      signal(SIGINT, SIG_DFL);
      signal(SIGTERM, SIG_DFL);
      dup2(pipe_fd[1], STDOUT_FILENO);
      close(pipe_fd[0]);
      close(pipe_fd[1]);
      const int err = open(stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (err >= 0) dup2(err, STDERR_FILENO);
      const int in = open("/dev/null", O_RDONLY);
      if (in >= 0) dup2(in, STDIN_FILENO);
      execv(argv[0], argv.data());
      std::fprintf(stderr, "vsgrasp-campaign: cannot run %s: %s\n", argv[0], std::strerror(errno));
      _exit(127);
    }
    setpgid(pid_, pid_);  // also here: no race with an early kill
    close(pipe_fd[1]);
    fd_ = pipe_fd[0];
    fcntl(fd_, F_SETFL, fcntl(fd_, F_GETFL) | O_NONBLOCK);
    fcntl(fd_, F_SETFD, FD_CLOEXEC);  // the next episode must not hold this one's pipe
  }
  ~EpisodeProcess() {
    if (fd_ >= 0) close(fd_);
  }
  EpisodeProcess(const EpisodeProcess&) = delete;
  EpisodeProcess& operator=(const EpisodeProcess&) = delete;

  /// The pipe to poll (-1 once it is closed).
  int fd() const { return fd_; }
  bool done() const { return done_; }
  bool stopped_by_campaign() const { return interrupted_; }
  double wall_s() const { return Now() - start_; }

  /// Reads what is in the pipe, reaps the process, enforces the wall deadline;
  /// `stop`: the campaign is interrupted (the episode is stopped, not recorded).
  void Service(bool stop) {
    if (done_) return;
    if (kill_at_ < 0 && (Now() - start_ > out_.wall_timeout_s || stop)) {
      if (stop)
        interrupted_ = true;
      else
        out_.wall_timeout = true;
      kill(-pid_, SIGTERM);  // the episode and its vsgrasp-launch, which stops its children
      kill_at_ = Now() + 15;
    }
    if (kill_at_ >= 0 && Now() > kill_at_) {
      kill(-pid_, SIGKILL);
      kill_at_ = Now() + 1e9;
    }
    ReadPipe();
    if (!exited_ && waitpid(pid_, &status_, WNOHANG) == pid_) {
      exited_ = true;
      stopping_since_ = Now();
    }
    if (!exited_) return;
    // A stopped episode's vsgrasp-launch may still be stopping its children:
    // wait (bounded) until the group is gone, so no process of it outlives it.
    if (kill_at_ >= 0 && kill(-pid_, 0) == 0 && Now() - stopping_since_ < 20) return;
    if (kill_at_ >= 0) kill(-pid_, SIGKILL);
    ReadPipe();
    if (fd_ >= 0) {
      close(fd_);
      fd_ = -1;
    }
    if (WIFEXITED(status_)) {
      out_.exit_code = WEXITSTATUS(status_);
      if (out_.exit_code == 127 && out_.stdout_text.empty()) {
        out_.spawn_failed = true;
        out_.spawn_error = "exit code 127 (see " + stderr_path_ + ")";
      }
    } else if (WIFSIGNALED(status_)) {
      out_.term_signal = WTERMSIG(status_);
    }
    done_ = true;
  }

  const campaign::ProcessOutcome& outcome() const { return out_; }

 private:
  void Fail(const std::string& why) {
    out_.spawn_failed = true;
    out_.spawn_error = why;
    done_ = true;
  }
  void ReadPipe() {
    char buf[4096];
    while (fd_ >= 0) {
      const ssize_t n = read(fd_, buf, sizeof buf);
      if (n > 0) {
        if (out_.stdout_text.size() < (1u << 20)) out_.stdout_text.append(buf, n);
        continue;
      }
      if (n == 0) {
        close(fd_);
        fd_ = -1;
      }
      break;
    }
  }

  std::string stderr_path_;
  double start_;
  campaign::ProcessOutcome out_;
  pid_t pid_ = -1;
  int fd_ = -1;
  int status_ = 0;
  bool exited_ = false, done_ = false, interrupted_ = false;
  double kill_at_ = -1, stopping_since_ = 0;
};

// The 1, 5 and 15 minute load averages (the machine is shared: figures are
// quoted beside the load), or null when /proc/loadavg is unreadable.
json LoadAverage() {
  std::ifstream in("/proc/loadavg");
  double l1, l5, l15;
  if (!(in >> l1 >> l5 >> l15)) return nullptr;
  return {l1, l5, l15};
}

std::string Stamp() {
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
  return stamp;
}

std::vector<std::string> ConfigsOf(const std::vector<campaign::TrialRecord>& records) {
  std::vector<std::string> configs;
  for (const char* c : {"default", "paper"}) {
    for (const auto& r : records) {
      if (r.config == c) {
        configs.push_back(c);
        break;
      }
    }
  }
  for (const auto& r : records) {
    if (std::find(configs.begin(), configs.end(), r.config) == configs.end())
      configs.push_back(r.config);
  }
  return configs;
}

// Table on stdout, summary.json and plots in `out`, the summary as the last line.
int Finish(const fs::path& out, uint64_t seed, int trials_requested,
           const std::vector<std::string>& configs,
           const std::vector<campaign::TrialRecord>& records, bool plots, int bad_lines,
           bool interrupted) {
  std::fputs(campaign::FormatTable(records, configs).c_str(), stdout);
  json summary = campaign::SummaryJson(seed, trials_requested, configs, records);
  summary["trials_recorded"] = records.size();
  summary["unreadable_lines"] = bad_lines;
  summary["interrupted"] = interrupted;
  summary["out"] = out.string();
  summary["load_average_at_end"] = LoadAverage();
  summary["plots"] = json::array();
  if (plots && !records.empty()) {
    const std::string cmd = "'" + vsgrasp::io::ExecutableDir() + "/vsgrasp-campaign-plot' '" +
                            out.string() + "' 2>'" + (out / "plot.stderr").string() + "'";
    std::string text;
    if (FILE* p = popen(cmd.c_str(), "r")) {
      char buf[4096];
      size_t n;
      while ((n = fread(buf, 1, sizeof buf, p)) > 0) text.append(buf, n);
      const int status = pclose(p);
      const json j = json::parse(text, nullptr, false);
      if (status == 0 && j.is_object() && j.contains("plots")) {
        summary["plots"] = j["plots"];
      } else {
        summary["plots_error"] =
            "vsgrasp-campaign-plot failed; see " + (out / "plot.stderr").string();
      }
    } else {
      summary["plots_error"] = "cannot run vsgrasp-campaign-plot";
    }
  }
  std::ofstream(out / "summary.json") << summary.dump(2) << "\n";
  std::printf("%s\n", summary.dump().c_str());
  std::fflush(stdout);
  return interrupted ? 130 : 0;
}

int Summarize(const Options& o) {
  const fs::path out = o.summarize;
  const fs::path jsonl = out / "trials.jsonl";
  if (!fs::exists(jsonl)) throw CliError("--summarize: no " + jsonl.string());
  int bad = 0;
  const auto records = campaign::ReadTrialsJsonl(jsonl.string(), &bad);
  uint64_t seed = records.empty() ? 0 : records.front().campaign_seed;
  int trials = 0;
  for (const auto& r : records) trials = std::max(trials, r.trial + 1);
  if (fs::exists(out / "campaign.json")) {
    std::ifstream in(out / "campaign.json");
    const json c = json::parse(in, nullptr, false);
    if (c.is_object()) {
      seed = c.value("seed", seed);
      trials = c.value("trials", trials);
    }
  }
  return Finish(out, seed, trials, ConfigsOf(records), records, o.plots, bad, false);
}

int Main(int argc, char** argv) {
  const Options o = Parse(argc, argv);
  if (!o.summarize.empty()) return Summarize(o);

  // The base scenario and the objects it lets us draw.
  json base;
  {
    std::ifstream in(o.scenario);
    if (!in) throw CliError("--scenario: cannot read " + o.scenario);
    base = json::parse(in, nullptr, false);
    if (base.is_discarded()) throw CliError("--scenario: " + o.scenario + " is not valid JSON");
  }
  campaign::DrawSpec spec;
  try {
    spec.objects = campaign::ObjectsOfScenario(base);
  } catch (const std::invalid_argument& e) {
    throw CliError("--scenario " + o.scenario + ": " + e.what());
  }
  spec.depth_guess_scale_min = o.depth_lo;
  spec.depth_guess_scale_max = o.depth_hi;

  // What each trial runs: every configuration in every mode, by label
  // ("default", "default+hil").
  std::vector<std::string> variants;
  for (const std::string& config : o.configs) {
    for (const std::string& mode : o.modes)
      variants.push_back(campaign::Variant{config, mode}.Label());
  }
  const uint64_t seed = static_cast<uint64_t>(o.seed);
  const fs::path out = fs::absolute(o.out.empty() ? "runs/campaigns/campaign-" + Stamp() + "-seed" +
                                                        std::to_string(seed)
                                                  : o.out);
  const fs::path jsonl = out / "trials.jsonl";
  std::vector<campaign::TrialRecord> records;
  int bad = 0;
  if (fs::exists(jsonl)) {
    if (!o.resume)
      throw CliError("--out " + out.string() +
                     " already holds a campaign (use --resume or another --out)");
    records = campaign::ReadTrialsJsonl(jsonl.string(), &bad);
    for (const auto& r : records) {
      if (r.campaign_seed != seed) {
        throw CliError("--resume: " + jsonl.string() + " is campaign seed " +
                       std::to_string(r.campaign_seed) + ", not " + std::to_string(seed));
      }
    }
  }
  std::error_code ec;
  fs::create_directories(out / "trials", ec);
  if (ec) throw CliError("cannot create " + out.string() + ": " + ec.message());
  {
    json c = {{"seed", seed},
              {"trials", o.trials},
              {"configs", variants},
              {"scenario", fs::absolute(o.scenario).string()},
              {"objects", json::array()},
              {"depth_guess_scale", {o.depth_lo, o.depth_hi}},
              {"timeout_s", o.timeout_s},
              {"wall_timeout_s", o.wall_timeout_s},
              {"jobs", o.jobs},
              {"load_average_at_start", LoadAverage()}};
    for (const auto& obj : spec.objects) c["objects"].push_back(obj.id);
    std::ofstream(out / "campaign.json") << c.dump(2) << "\n";
  }
  std::set<std::pair<int, std::string>> done;
  for (const auto& r : records) done.insert({r.trial, r.config});

  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  // The (trial, config) pairs to run, in trial order; --jobs N runs up to N at
  // once, each on its own LCM port, and records them in this order whatever
  // order they finish in (a finished trial waits for the ones before it).
  struct Work {
    int trial = 0;
    std::string config;
    campaign::TrialDraw draw;
    fs::path dir;
    std::string scale;
    std::unique_ptr<EpisodeProcess> process;
    int port = 0;
    bool handled = false;   // its end is taken into account
    bool finished = false;  // it ran to a record
    campaign::TrialRecord record;
  };
  std::vector<Work> work;
  for (int i = 0; i < o.trials; ++i) {
    const campaign::TrialDraw draw = campaign::DrawTrial(seed, i, spec);
    for (const std::string& config : variants) {
      if (done.count({i, config})) continue;
      Work w;
      w.trial = i;
      w.config = config;
      w.draw = draw;
      work.push_back(std::move(w));
    }
  }

  const std::string episode = vsgrasp::io::ExecutableDir() + "/vsgrasp-episode";
  // Several simulators at once: one llvmpipe rasterizer thread each rather
  // than one per core (README, "Several episodes at once": faster on 2 cores,
  // the same images), unless the caller chose.
  if (o.jobs > 1 && std::getenv("LP_NUM_THREADS") == nullptr) setenv("LP_NUM_THREADS", "1", 1);
  bool interrupted = false;
  if (o.jobs > 1 && o.modes != std::vector<std::string>{"plain"}) {
    std::fprintf(stderr,
                 "vsgrasp-campaign: warning: --jobs %d with episodes on the wall clock: they share "
                 "the cores and may run late (--jobs 1 is the comparable run)\n",
                 o.jobs);
  }
  std::fprintf(stderr,
               "vsgrasp-campaign: %d trials x %zu variant(s), seed %llu, %d at a time, into %s\n",
               o.trials, variants.size(), static_cast<unsigned long long>(seed), o.jobs,
               out.string().c_str());
  // Ports for the jobs' buses: from a range apart from vsgrasp-episode's own
  // choice (7700-8699), starting at a place of this campaign's, never one
  // that is bound (another bus) or given to a running job.
  const int port_base = 8700, port_count = 1000;
  int port_next = static_cast<int>(getpid() % port_count);
  auto choose_port = [&](const std::set<int>& in_use) {
    const std::set<int> bound = vsgrasp::runtime::BoundUdpPorts();
    for (int k = 0; k < port_count; ++k) {
      const int port = port_base + (port_next + k) % port_count;
      if (!bound.count(port) && !in_use.count(port)) {
        port_next = (port - port_base + 1) % port_count;
        return port;
      }
    }
    return 0;  // none free: the episode chooses its own
  };
  size_t next_start = 0, next_record = 0;
  int running = 0;
  while (next_record < work.size()) {
    const bool stop = g_stop != 0;
    // Start what the slots allow.
    while (!stop && running < o.jobs && next_start < work.size()) {
      Work& w = work[next_start++];
      char name[64];
      std::snprintf(name, sizeof name, "%04d-%s", w.trial, w.config.c_str());
      w.dir = out / "trials" / name;
      fs::create_directories(w.dir, ec);
      const fs::path scenario = w.dir / "scenario.json";
      std::ofstream(scenario) << campaign::TrialScenario(base, w.draw.object).dump(2) << "\n";
      char scale[32], timeout[32];
      std::snprintf(scale, sizeof scale, "%.6f", w.draw.depth_guess_scale);
      std::snprintf(timeout, sizeof timeout, "%.17g", o.timeout_s);
      w.scale = scale;
      std::set<int> in_use;
      for (const Work& other : work) {
        if (other.process && !other.handled) in_use.insert(other.port);
      }
      w.port = choose_port(in_use);
      std::vector<std::string> args = {episode,
                                       "--scenario",
                                       scenario.string(),
                                       "--seed",
                                       std::to_string(w.draw.episode_seed),
                                       "--object",
                                       w.draw.object.id,
                                       "--depth-guess-scale",
                                       scale,
                                       "--config",
                                       campaign::VariantOfLabel(w.config).config,
                                       "--timeout",
                                       timeout,
                                       "--run-dir",
                                       w.dir.string()};
      for (const std::string& flag : campaign::VariantOfLabel(w.config).EpisodeFlags())
        args.push_back(flag);
      if (w.port > 0) {
        args.push_back("--lcm-port");
        args.push_back(std::to_string(w.port));
      }
      std::fprintf(stderr, "vsgrasp-campaign: trial %d %s: seed %llu, %s, depth guess x%s ...\n",
                   w.trial, w.config.c_str(), static_cast<unsigned long long>(w.draw.episode_seed),
                   w.draw.object.id.c_str(), scale);
      w.process = std::make_unique<EpisodeProcess>(args, (w.dir / "episode.stderr").string(),
                                                   o.wall_timeout_s);
      ++running;
    }
    if (running == 0) break;  // stopped: nothing runs, nothing more starts
    // Wait for output from any running episode (or 200 ms), then service them all.
    std::vector<pollfd> fds;
    for (size_t k = next_record; k < next_start; ++k) {
      const Work& w = work[k];
      if (w.process && !w.handled && w.process->fd() >= 0)
        fds.push_back({w.process->fd(), POLLIN, 0});
    }
    if (fds.empty()) {
      usleep(100000);
    } else {
      poll(fds.data(), fds.size(), 200);
    }
    for (size_t k = next_record; k < next_start; ++k) {
      Work& w = work[k];
      if (!w.process || w.handled) continue;
      w.process->Service(stop);
      if (!w.process->done()) continue;
      w.handled = true;
      --running;
      if (w.process->stopped_by_campaign()) {
        interrupted = true;  // not recorded: --resume reruns it
        continue;
      }
      campaign::TrialRecord& r = w.record;
      r.trial = w.trial;
      r.config = w.config;
      r.campaign_seed = seed;
      r.draw = w.draw;
      // Draw rounded as passed on the command line, so the record says what ran.
      r.draw.depth_guess_scale = std::strtod(w.scale.c_str(), nullptr);
      const campaign::EpisodeVerdict v = campaign::ReadEpisodeOutput(w.process->outcome());
      r.episode = v.episode;
      r.process_failure = v.process_failure;
      r.wall_s = w.process->wall_s();
      r.trial_dir = w.dir.string();
      w.finished = true;
      std::fprintf(stderr, "vsgrasp-campaign: trial %d %s: %s in %.0f s wall%s%s\n", w.trial,
                   w.config.c_str(), r.Success() ? "success" : "FAILED", r.wall_s,
                   r.Success() ? "" : ": ", r.Success() ? "" : r.Reason().value_or("").c_str());
    }
    // Record, in trial order, every finished trial whose predecessors are recorded.
    while (next_record < next_start && work[next_record].finished) {
      const Work& w = work[next_record++];
      std::ofstream(jsonl, std::ios::app) << campaign::TrialToJson(w.record).dump() << "\n";
      records.push_back(w.record);
    }
    if (stop && running == 0) break;
  }
  if (next_record < work.size()) {
    int lost = 0;
    for (size_t k = next_record; k < work.size(); ++k) lost += work[k].finished ? 1 : 0;
    if (lost > 0) {
      std::fprintf(stderr,
                   "vsgrasp-campaign: interrupted: %d finished trial(s) after the first unfinished "
                   "one are not "
                   "recorded (trials.jsonl stays in trial order); --resume reruns them\n",
                   lost);
    }
    interrupted = true;
  }
  if (g_stop) interrupted = true;
  return Finish(out, seed, o.trials, variants, records, o.plots, bad, interrupted);
}

}  // namespace

int main(int argc, char** argv) {
  return vsgrasp::cli::RunCli("vsgrasp-campaign", Main, argc, argv);
}
