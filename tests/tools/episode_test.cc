// vsgrasp-episode end to end: a closed-loop episode (simulator --fast, synced
// with perception, controller and the judge) is reproducible from its seed,
// bit for bit, whatever the machine's load.
//
// Two runs of one seed must print the same verdict and the same final-state
// digest of the simulator (its physics state and last image, hashed). A short
// timeout keeps the test to 22 s of simulated time; the bottle's episode has
// by then made its survey turn (about 16 s, measuring the track slip on every
// frame) and approached, so the controller has closed the loop on hundreds of
// detections.
//
// The simulator publishes SIM_CLOCK only on the ticks a process acts on
// (simulator/README.md, "Sparse SIM_CLOCK"); a third run with every 1 ms tick
// (--every-tick, the full protocol) must be the same run, verdict and digest.

#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <string>

#include "tests/tools/run_command.h"

namespace vsgrasp {
namespace {

using nlohmann::json;

json RunEpisode(const std::string& args) {
  const test::CommandResult r = test::RunTool("vsgrasp-episode", args);
  // Exit 1 is "the episode failed", as a timeout does; 3 means the system did not run.
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.exit_code << "\n" << r.out << r.err;
  return json::parse(test::LastLine(r.out), nullptr, false);
}

TEST(EpisodeTest, SameSeedGivesTheSameClosedLoopRunBitForBit) {
  const std::string args =
      "--object Wb1 --seed 3 --timeout 22 --run-dir /tmp/vsgrasp_episode_test_" +
      std::to_string(getpid());
  const json a = RunEpisode(args);
  const json b = RunEpisode(args);
  ASSERT_TRUE(a.is_object() && b.is_object()) << a.dump() << "\n" << b.dump();
  ASSERT_TRUE(a.contains("sim_digest") && a["sim_digest"].is_string()) << a.dump();
  // The loop was closed: the controller got past SEARCH on detections.
  EXPECT_NE(a["phase_reached"], "IDLE") << a.dump();
  EXPECT_NE(a["phase_reached"], "SEARCH") << a.dump();
  EXPECT_EQ(a["sim_digest"], b["sim_digest"]) << a.dump() << "\n" << b.dump();
  EXPECT_EQ(a["phase_reached"], b["phase_reached"]);
  EXPECT_EQ(a["time_s"], b["time_s"]);
  EXPECT_EQ(a["reason"], b["reason"]);

  json full = RunEpisode(args + " --every-tick");
  ASSERT_TRUE(full.is_object()) << full.dump();
  json sparse = a;
  sparse.erase("run_folder");
  full.erase("run_folder");
  EXPECT_EQ(sparse, full) << sparse.dump() << "\n" << full.dump();
}

}  // namespace
}  // namespace vsgrasp
