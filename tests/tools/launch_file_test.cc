// The launch-file parser: every error names the line and the reason, and the
// start order respects `after`.

#include "tools/launch/launch_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>

namespace vsgrasp::launch {
namespace {

std::optional<std::string> FakeResolve(const std::string& program) {
  if (program == "missing-program") return std::nullopt;
  return "/opt/bin/" + program;
}

LaunchSpec Parse(const std::string& text) {
  return ParseLaunchFile(text, "test.launch", {{"BIN", "/opt/bin"}, {"RUN_DIR", "/runs/1"}},
                         FakeResolve);
}

// The error message of parsing `text`, or "" if it parsed.
std::string ErrorOf(const std::string& text) {
  try {
    Parse(text);
  } catch (const LaunchFileError& e) {
    return e.what();
  }
  return "";
}

TEST(LaunchFileTest, ParsesProcessesInDependencyOrder) {
  const LaunchSpec spec = Parse(R"(
# the whole system
[launch]
run_dir = logs
record = false
record_exclude = CAMERA_IMAGE|SIM_.*
status_interval_s = 2.5

[process controller]
command = vsgrasp-controller --rate 100   # trailing comment
after = perception, sim
respawn = on-failure
max_restarts = 2

[process perception]
command = vsgrasp-perception
after = sim

[process sim]
command = vsgrasp-sim --out "${RUN_DIR}/a b.mp4" 'x # y'
heartbeat = SIM
startup_timeout_s = 30
exit_with = true
)");
  EXPECT_EQ(spec.run_dir, "logs");
  EXPECT_FALSE(spec.record);
  EXPECT_EQ(spec.record_exclude, "CAMERA_IMAGE|SIM_.*");
  EXPECT_DOUBLE_EQ(spec.status_interval_s, 2.5);
  ASSERT_EQ(spec.processes.size(), 3u);
  EXPECT_EQ(spec.processes[0].name, "sim");
  EXPECT_EQ(spec.processes[1].name, "perception");
  EXPECT_EQ(spec.processes[2].name, "controller");
  const ProcessSpec& sim = spec.processes[0];
  ASSERT_EQ(sim.argv.size(), 4u);
  EXPECT_EQ(sim.argv[0], "/opt/bin/vsgrasp-sim");
  EXPECT_EQ(sim.argv[2], "/runs/1/a b.mp4");
  EXPECT_EQ(sim.argv[3], "x # y");
  EXPECT_TRUE(sim.exit_with);
  EXPECT_DOUBLE_EQ(sim.startup_timeout_s, 30);
  const ProcessSpec& ctrl = spec.processes[2];
  EXPECT_EQ(ctrl.heartbeat, "CONTROLLER");  // default: the name, upper case
  EXPECT_EQ(ctrl.respawn, Respawn::kOnFailure);
  EXPECT_EQ(ctrl.max_restarts, 2);
  EXPECT_EQ(ctrl.line, 9);
}

TEST(LaunchFileTest, HeartbeatNoneMeansDoNotWait) {
  const LaunchSpec spec = Parse("[process x]\ncommand = tool\nheartbeat = none\n");
  EXPECT_TRUE(spec.processes[0].heartbeat.empty());
}

TEST(LaunchFileTest, RejectsUnknownKeyWithItsLine) {
  EXPECT_EQ(ErrorOf("[process a]\ncommand = x\n\ncolour = blue\n"),
            "test.launch:4: unknown key 'colour' in [process a] (known: command, heartbeat, "
            "after, respawn, max_restarts, startup_timeout_s, exit_with)");
  EXPECT_NE(ErrorOf("[launch]\nspeed = 3\n[process a]\ncommand = x\n")
                .find("test.launch:2: unknown key 'speed'"),
            std::string::npos);
}

TEST(LaunchFileTest, RejectsMissingProgramWithItsLine) {
  EXPECT_EQ(ErrorOf("[process a]\ncommand = missing-program --flag\n"),
            "test.launch:2: command: program 'missing-program' not found (looked in the "
            "launcher's bin/ and $PATH)");
}

TEST(LaunchFileTest, RejectsDependencyCycleNamingIt) {
  const std::string error = ErrorOf(
      "[process a]\ncommand = x\nafter = c\n"
      "[process b]\ncommand = x\nafter = a\n"
      "[process c]\ncommand = x\nafter = b\n");
  EXPECT_NE(error.find("dependency cycle: a -> c -> b -> a"), std::string::npos) << error;
  EXPECT_EQ(error.rfind("test.launch:3:", 0), 0u) << error;
}

TEST(LaunchFileTest, RejectsEveryOtherMistake) {
  struct Case {
    const char* text;
    const char* expected;
  };
  const Case cases[] = {
      {"[process a]\ncommand = x\nafter = nobody\n",
       "test.launch:3: after: unknown process 'nobody'"},
      {"[process a]\ncommand = x\nafter = a\n", "test.launch:3: process 'a' is after itself"},
      {"[process a]\n", "test.launch:1: process 'a' has no command"},
      {"[process a]\ncommand = x\n[process a]\ncommand = y\n",
       "test.launch:3: process 'a' is defined twice"},
      {"[process a b]\ncommand = x\n", "test.launch:1: [process NAME]: NAME must be"},
      {"[robot]\n", "test.launch:1: unknown section [robot]"},
      {"command = x\n", "test.launch:1: 'command' outside any section"},
      {"[process a]\ncommand = x\nrespawn = sometimes\n", "test.launch:3: respawn: expected never"},
      {"[process a]\ncommand = x\nmax_restarts = -1\n",
       "test.launch:3: max_restarts: expected a number"},
      {"[process a]\ncommand = x\nmax_restarts = 1.5\n",
       "test.launch:3: max_restarts: expected a whole"},
      {"[process a]\ncommand = x\nstartup_timeout_s = 0\n",
       "test.launch:3: startup_timeout_s: must be > 0"},
      {"[process a]\ncommand = x\nexit_with = maybe\n",
       "test.launch:3: exit_with: expected true or false"},
      {"[process a]\ncommand = x \"unclosed\n", "test.launch:2: command: unterminated quote"},
      {"[process a]\ncommand = x ${NOPE}\n", "test.launch:2: unknown variable ${NOPE}"},
      {"[process a]\ncommand = x\ncommand = y\n", "test.launch:3: key 'command' given twice"},
      {"[process a]\njust words\n", "test.launch:2: expected 'key = value'"},
      {"[process a\n", "test.launch:1: a section header must end with ']'"},
      {"# nothing\n", "test.launch:1: no [process NAME] section"},
      {"[launch]\n[launch]\n", "test.launch:2: a second [launch] section"},
  };
  for (const auto& c : cases) {
    const std::string error = ErrorOf(c.text);
    EXPECT_EQ(error.rfind(c.expected, 0), 0u) << "input:\n" << c.text << "error: " << error;
  }
}

TEST(LaunchFileTest, SplitCommandHonoursQuotesAndEscapes) {
  const auto words = SplitCommand(R"(a  "b c" 'd "e"' f\ g "h\"i")");
  ASSERT_EQ(words.size(), 5u);
  EXPECT_EQ(words[1], "b c");
  EXPECT_EQ(words[2], "d \"e\"");
  EXPECT_EQ(words[3], "f g");
  EXPECT_EQ(words[4], "h\"i");
  EXPECT_EQ(SplitCommand("x \"\"").size(), 2u);  // an empty quoted word counts
}

TEST(LaunchFileTest, ResolveProgramSearchesGivenDirsThenPath) {
  const std::string sh = ResolveProgram("sh", {"/nonexistent"}).value_or("");
  EXPECT_EQ(sh.substr(sh.size() - 3), "/sh") << sh;
  EXPECT_EQ(ResolveProgram("/bin/sh", {}).value_or(""), "/bin/sh");
  char data[] = "/tmp/vsgrasp_resolve_XXXXXX";  // a plain 0600 data file
  const int fd = mkstemp(data);
  ASSERT_GE(fd, 0);
  close(fd);
  EXPECT_FALSE(ResolveProgram(data, {}).has_value());
  unlink(data);
  EXPECT_FALSE(ResolveProgram("no-such-program-vsgrasp", {}).has_value());
}

}  // namespace
}  // namespace vsgrasp::launch
