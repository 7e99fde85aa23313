// Scenario files (simulator/scenario.h): validation with clear errors, the seeded
// randomization (ranges honoured, deterministic, collision-free, the mark in view),
// and the example scenarios of simulator/scenarios/ stay valid.

#include "simulator/scenario.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>
#include <string>

#include "common/io/cli.h"

namespace vsgrasp::sim {
namespace {

using nlohmann::json;

class ScenarioTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { world_ = new World(World::DefaultSceneFile()); }
  static void TearDownTestSuite() {
    delete world_;
    world_ = nullptr;
  }
  // A fresh world per randomization (SetUpWorld moves things); the shared one is for
  // parsing only.
  static World* world_;
};
World* ScenarioTest::world_ = nullptr;

std::string ErrorOf(const std::string& text, const World& world) {
  try {
    ParseScenario(json::parse(text), world);
  } catch (const cli::CliError& e) {
    return e.what();
  }
  return "";
}

TEST_F(ScenarioTest, EveryKeyIsValidatedWithAClearError) {
  struct Case {
    const char* json;
    const char* message;
  };
  const Case cases[] = {
      {R"({"robot_start": {"x_m": 0.5, "yawrad": 1}})", "robot_start: unknown key 'yawrad'"},
      {R"({"robots": {}})", "scenario: unknown key 'robots'"},
      {R"({"objects": {"teapot": {"p_m": [1, 0, 0.5]}}})", "no movable object 'teapot'"},
      {R"({"objects": {"cup": {"p_m": [1, 0]}}})", "objects.cup.p_m must be [x, y, z]"},
      {R"({"objects": {"cup": {"yaw_rad": 1}}})", "objects.cup needs p_m"},
      {R"({"arm_start": [0, 3.0, 0, 0]})", "arm_start[1]"},
      {R"({"modules_homed": 1})", "modules_homed must be true or false"},
      {R"({"lighting": {"scale": "bright"}})", "lighting.scale"},
      {R"({"track_slip": {"longitudinal": 0.95}})",
       "track_slip.longitudinal = 0.95 is outside [0, 0.9]"},
      {R"({"faults": {"module_error": {"module_id": 9, "time_s": 1}}})",
       "faults.module_error.module_id = 9"},
      {R"({"faults": {"module_error": {"module_id": 2}}})", "needs module_id (1..4) and time_s"},
      {R"({"faults": {"module_error": {"module_id": 2.5, "time_s": 1}}})", "whole number 1..4"},
      {R"({"faults": {"drop_every_nth_frame": 1}})", "1 would drop every frame"},
      {R"({"faults": {"drop_frame_fraction": 1.0}})",
       "faults.drop_frame_fraction = 1 is outside [0, 0.99]"},
      {R"({"faults": {"dropped": 0.1}})", "faults: unknown key 'dropped'"},
      {R"({"randomize": {"target": "teapot"}})", "no object with a mark named 'teapot'"},
      {R"({"randomize": {"target": "blue_ball"}})", "no object with a mark named 'blue_ball'"},
      {R"({"randomize": {"target": ["cup", "cup"]}})", "names 'cup' twice"},
      {R"({"randomize": {"target": []}})", "non-empty list"},
      {R"({"randomize": {"target": [3]}})", "randomize.target must be"},
      {R"({"randomize": {"distance_m": [1, 2]}})", "give randomize.target"},
      {R"({"randomize": {"target": "cup", "distance_m": [3, 1]}})",
       "randomize.distance_m = [3, 1] has lo > hi"},
      {R"({"randomize": {"target": "cup", "distance_m": 2}})",
       "randomize.distance_m must be a range [lo, hi]"},
      {R"({"randomize": {"target": "cup", "bearing_deg": [-200, 0]}})",
       "randomize.bearing_deg[0] = -200"},
      {R"({"randomize": {"target": "cup", "heading_deg": [0, "x"]}})", "randomize.heading_deg[1]"},
      {R"({"randomize": {"lighting_scale": [0.5, 9]}})", "randomize.lighting_scale[1] = 9"},
      {R"({"randomize": {"track_slip": {"lateral": [0, 1]}}})",
       "randomize.track_slip: unknown key 'lateral'"},
      {R"({"randomize": {"track_slip": {"yaw": [0, 0.95]}}})",
       "randomize.track_slip.yaw[1] = 0.95"},
      {R"({"randomize": {"seed": 3}})", "randomize: unknown key 'seed'"},
      {R"({"camera": {"antialias_samples": 2.5}})",
       "camera.antialias_samples must be a whole number"},
      {R"({"camera": {"antialias_samples": 32}})",
       "camera.antialias_samples = 32 is outside [0, 16]"},
      {R"({"camera": {"fps": 10}})", "camera: unknown key 'fps'"},
      {R"({"hil_faults": {"drop_request_fraction": 1}})",
       "hil_faults.drop_request_fraction = 1 is outside [0, 0.99]"},
      {R"({"hil_faults": {"silent_modules": {"module_id": 2}}})",
       "hil_faults.silent_modules must be a list"},
      {R"({"hil_faults": {"silent_modules": [{"module_id": 2}]}})",
       "hil_faults.silent_modules[0] needs module_id"},
      {R"({"hil_faults": {"silent_modules": [{"module_id": 40, "time_s": 1}]}})",
       "hil_faults.silent_modules[0].module_id = 40"},
      {R"({"hil_faults": {"arcos_garbage": {"period_s": 1}}})",
       "hil_faults.arcos_garbage needs period_s and bytes"},
      {R"({"hil_faults": {"arcos_garbage": {"period_s": 1, "bytes": 2.5}}})",
       "hil_faults.arcos_garbage.bytes must be a whole number"},
      {R"({"hil_faults": {"drop_fraction": 0.1}})", "hil_faults: unknown key 'drop_fraction'"},
      {R"({"robot_start": {"x_m": 1}, "randomize": {"target": "cup"}})",
       "robot_start and randomize.target"},
      {R"({"lighting": {"scale": 1}, "randomize": {"lighting_scale": [0.5, 1]}})",
       "lighting.scale and randomize"},
      {R"({"track_slip": {"yaw": 0.1}, "randomize": {"track_slip": {"yaw": [0, 0.1]}}})",
       "track_slip and randomize"},
  };
  for (const Case& c : cases) {
    const std::string error = ErrorOf(c.json, *world_);
    EXPECT_NE(error.find(c.message), std::string::npos) << c.json << "\n gave: '" << error << "'";
  }
  // The unknown-key message lists what is allowed.
  EXPECT_NE(ErrorOf(R"({"faults": {"dropped": 0.1}})", *world_).find("drop_frame_fraction"),
            std::string::npos);
}

TEST_F(ScenarioTest, ValidScenarioParses) {
  const Scenario s = ParseScenario(json::parse(R"({
    "robot_start": {"x_m": 0.2, "y_m": 0.1, "yaw_rad": 0.3}, "arm_start": [0, 0.3, 0, -1.5],
    "modules_homed": false, "lighting": {"scale": 0.6}, "track_slip": {"longitudinal": 0.05, "yaw": 0.1},
    "objects": {"cup": {"p_m": [1.2, -0.1, 0.41], "yaw_rad": 0.5}},
    "faults": {"image_noise_std": 3, "drop_every_nth_frame": 10, "drop_frame_fraction": 0.25,
               "added_latency_s": 0.02, "module_error": {"module_id": 3, "time_s": 0.2}}})"),
                                   *world_);
  EXPECT_TRUE(s.robot_start_given);
  EXPECT_DOUBLE_EQ(s.robot_start.yaw_rad, 0.3);
  EXPECT_FALSE(s.modules_homed);
  EXPECT_DOUBLE_EQ(s.light_scale, 0.6);
  EXPECT_DOUBLE_EQ(s.slip_yaw, 0.1);
  EXPECT_EQ(s.faults.drop_every_nth_frame, 10);
  EXPECT_DOUBLE_EQ(s.faults.drop_frame_fraction, 0.25);
  EXPECT_EQ(s.faults.error_module_id, 3);
  EXPECT_DOUBLE_EQ(s.faults.error_time_s, 0.2);
  EXPECT_FALSE(s.randomize.any());
  // A target alone brings the default ranges.
  const Scenario r = ParseScenario(json::parse(R"({"randomize": {"target": "cup"}})"), *world_);
  ASSERT_EQ(r.randomize.targets.size(), 1u);
  EXPECT_DOUBLE_EQ(r.randomize.distance_m.lo, 1.0);
  EXPECT_DOUBLE_EQ(r.randomize.distance_m.hi, 3.0);
  EXPECT_DOUBLE_EQ(r.randomize.bearing_deg.hi, 30.0);
  EXPECT_DOUBLE_EQ(r.randomize.heading_deg.lo, -45.0);
}

const char* kRandomized = R"({"randomize": {"target": ["cup", "bottle", "box", "book"],
    "distance_m": [1, 3], "bearing_deg": [-30, 30], "heading_deg": [-45, 45],
    "lighting_scale": [0.6, 1.2], "track_slip": {"longitudinal": [0, 0.05], "yaw": [0.02, 0.1]}}})";

TEST_F(ScenarioTest, RandomizationHonoursItsRangesAndTheGeometry) {
  std::set<std::string> targets;
  for (uint64_t seed = 0; seed < 12; ++seed) {
    World world(World::DefaultSceneFile());
    const Scenario s = ParseScenario(json::parse(kRandomized), world);
    const RealizedScenario r = SetUpWorld(s, seed, &world);
    SCOPED_TRACE("seed " + std::to_string(seed) + ": " + r.ToJson().dump());
    ASSERT_TRUE(r.randomized);
    targets.insert(r.target);
    EXPECT_GE(r.distance_m, 1.0);
    EXPECT_LE(r.distance_m, 3.0);
    EXPECT_GE(r.bearing_deg, -30.0);
    EXPECT_LE(r.bearing_deg, 30.0);
    EXPECT_GE(r.heading_deg, -45.0);
    EXPECT_LE(r.heading_deg, 45.0);
    EXPECT_GE(r.light_scale, 0.6);
    EXPECT_LE(r.light_scale, 1.2);
    EXPECT_GE(r.slip_long, 0.0);
    EXPECT_LE(r.slip_long, 0.05);
    EXPECT_GE(r.slip_yaw, 0.02);
    EXPECT_LE(r.slip_yaw, 0.1);
    EXPECT_GE(r.draws, 1);

    // The world is where the draw says: horizontal distance to the mark, the
    // bearing about its outward normal, and the heading off facing it squarely.
    const BasePose2d pose = world.BasePose();
    EXPECT_NEAR(pose.x_m, r.robot_start.x_m, 1e-9);
    EXPECT_NEAR(pose.y_m, r.robot_start.y_m, 1e-9);
    const Transform world_T_mark = world.world_T_mark_cm(r.target);
    const Eigen::Vector3d mark_m = world_T_mark.translation() / 100.0;
    const Eigen::Vector2d to_robot(pose.x_m - mark_m.x(), pose.y_m - mark_m.y());
    EXPECT_NEAR(to_robot.norm(), r.distance_m, 1e-9);
    const Eigen::Vector3d n = -world_T_mark.linear().col(2);  // out of the label
    const double bearing =
        WrapAngle(std::atan2(to_robot.y(), to_robot.x()) - std::atan2(n.y(), n.x()));
    EXPECT_NEAR(bearing * 180 / M_PI, r.bearing_deg, 1e-6);
    const double facing = std::atan2(-to_robot.y(), -to_robot.x());
    EXPECT_NEAR(WrapAngle(pose.yaw_rad - facing) * 180 / M_PI, r.heading_deg, 1e-6);

    // Free: the robot touches nothing but the floor, there and turned to any
    // heading (SEARCH turns in place).
    const mjModel* m = world.model();
    const int root = m->body_rootid[world.BodyId("base")];
    auto expect_free = [&](const char* where) {
      for (int i = 0; i < world.data()->ncon; ++i) {
        const mjContact& c = world.data()->contact[i];
        const bool r1 = m->body_rootid[m->geom_bodyid[c.geom1]] == root;
        const bool r2 = m->body_rootid[m->geom_bodyid[c.geom2]] == root;
        if (r1 == r2) continue;
        const int other = r1 ? c.geom2 : c.geom1;
        if (m->geom_type[other] != mjGEOM_PLANE) {
          EXPECT_GE(c.dist, 0.0) << where << ": " << mj_id2name(m, mjOBJ_GEOM, other);
        }
      }
    };
    expect_free("start");
    for (int k = 1; k < 72; ++k) {
      BasePose2d turned = pose;
      turned.yaw_rad = WrapAngle(pose.yaw_rad + k * 5.0 * M_PI / 180.0);
      world.SetBasePose(turned);
      expect_free("turned in place");
    }
    world.SetBasePose(pose);
    // Inside the room (the walls are at x = -1.5 and 3.5, y = +-2.5).
    EXPECT_GT(pose.x_m, -1.5);
    EXPECT_LT(pose.x_m, 3.5);
    EXPECT_LT(std::abs(pose.y_m), 2.5);
  }
  // The target really is chosen: twelve seeds hit more than one of four objects.
  EXPECT_GE(targets.size(), 2u);
}

TEST_F(ScenarioTest, RandomizationIsDeterministicInTheSeed) {
  auto realize = [](uint64_t seed) {
    World world(World::DefaultSceneFile());
    return SetUpWorld(ParseScenario(json::parse(kRandomized), world), seed, &world).ToJson();
  };
  const json a = realize(42), b = realize(42), c = realize(43);
  EXPECT_EQ(a, b);  // bit for bit: JSON doubles print round-trippably
  EXPECT_NE(a, c);
}

TEST_F(ScenarioTest, LightingAndSlipAloneLeaveThePoseAlone) {
  World world(World::DefaultSceneFile());
  const Scenario s = ParseScenario(
      json::parse(R"({"robot_start": {"x_m": 0.3}, "randomize": {"lighting_scale": [0.6, 1.2]}})"),
      world);
  const RealizedScenario r = SetUpWorld(s, 5, &world);
  EXPECT_TRUE(r.randomized);
  EXPECT_TRUE(r.target.empty());
  EXPECT_NEAR(world.BasePose().x_m, 0.3, 1e-12);
  EXPECT_GE(r.light_scale, 0.6);
  EXPECT_LE(r.light_scale, 1.2);
  EXPECT_FALSE(r.ToJson().contains("distance_m"));
}

TEST_F(ScenarioTest, AntialiasSamplesReachTheModel) {
  World world(World::DefaultSceneFile());
  const int model_default = world.model()->vis.quality.offsamples;
  SetUpWorld(ParseScenario(json::parse("{}"), world), 1, &world);
  EXPECT_EQ(world.model()->vis.quality.offsamples, model_default);
  SetUpWorld(ParseScenario(json::parse(R"({"camera": {"antialias_samples": 0}})"), world), 1,
             &world);
  EXPECT_EQ(world.model()->vis.quality.offsamples, 0);
}

TEST_F(ScenarioTest, ImpossibleRangesAreAClearError) {
  World world(World::DefaultSceneFile());
  // Eight metres from the cup is outside the 5 x 5 m room whatever the bearing.
  const Scenario s = ParseScenario(
      json::parse(R"({"randomize": {"target": "cup", "distance_m": [7.5, 8]}})"), world);
  try {
    SetUpWorld(s, 1, &world);
    FAIL() << "expected an error";
  } catch (const cli::CliError& e) {
    EXPECT_NE(std::string(e.what()).find("no start 7.5 to 8 m from the mark of 'cup'"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(ScenarioTest, HilFaultsParse) {
  const Scenario s = ParseScenario(json::parse(R"({"hil_faults": {
    "drop_request_fraction": 0.02, "drop_reply_fraction": 0.01,
    "silent_modules": [{"module_id": 3, "time_s": 12}, {"module_id": 5, "time_s": 20}],
    "arcos_bad_checksum_fraction": 0.05, "arcos_garbage": {"period_s": 0.5, "bytes": 8}}})"),
                                   *world_);
  const HilFaultConfig& h = s.hil_faults;
  EXPECT_TRUE(h.any());
  EXPECT_EQ(h.drop_request_fraction, 0.02);
  EXPECT_EQ(h.drop_reply_fraction, 0.01);
  ASSERT_EQ(h.silent_modules.size(), 2u);
  EXPECT_EQ(h.silent_modules[1].module_id, 5);
  EXPECT_EQ(h.silent_modules[1].time_s, 20.0);
  EXPECT_EQ(h.arcos_bad_checksum_fraction, 0.05);
  EXPECT_EQ(h.arcos_garbage_period_s, 0.5);
  EXPECT_EQ(h.arcos_garbage_bytes, 8);
  EXPECT_FALSE(ParseScenario(json::object(), *world_).hil_faults.any());
}

TEST_F(ScenarioTest, ExampleScenariosStayValid) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(VSGRASP_SIM_SCENARIOS_DIR)) {
    if (entry.path().extension() != ".json") continue;
    SCOPED_TRACE(entry.path().string());
    World world(World::DefaultSceneFile());
    const Scenario s = ParseScenario(ReadScenarioJson(entry.path().string()), world);
    EXPECT_NO_THROW(SetUpWorld(s, 7, &world));
    ++count;
  }
  EXPECT_GE(count, 3);  // default, faults, randomized
}

TEST(Uniform01Test, CoversTheUnitIntervalWithoutReachingOne) {
  EXPECT_EQ(Uniform01(0), 0.0);
  EXPECT_LT(Uniform01(~0ull), 1.0);
  EXPECT_GT(Uniform01(~0ull), 1.0 - 1e-15);
  EXPECT_DOUBLE_EQ(Uniform01(1ull << 63), 0.5);
}

}  // namespace
}  // namespace vsgrasp::sim
