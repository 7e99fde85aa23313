// The contact filter (simulator/contact_filter.h) changes no contact: a pair whose
// bounding boxes it finds apart makes no contact in MuJoCo's narrow phase, and a
// scene stepped with it has the same contacts and the same state, bit for bit, as
// with MuJoCo's built-in filter.

#include "simulator/contact_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "simulator/robot_sim.h"
#include "simulator/world.h"
#include "tests/simulator/test_scene.h"

namespace vsgrasp::sim {
namespace {

// Restores our filter when a test that stepped with MuJoCo's own ends.
struct BuiltinFilter {
  BuiltinFilter() { mjcb_contactfilter = nullptr; }
  ~BuiltinFilter() { mjcb_contactfilter = ContactFilter; }
};

void ExpectSameContacts(const mjData* a, const mjData* b, const std::string& where) {
  ASSERT_EQ(a->ncon, b->ncon) << where;
  for (int i = 0; i < a->ncon; ++i) {
    const mjContact& x = a->contact[i];
    const mjContact& y = b->contact[i];
    ASSERT_EQ(x.geom1, y.geom1) << where << " contact " << i;
    ASSERT_EQ(x.geom2, y.geom2) << where << " contact " << i;
    ASSERT_EQ(x.dim, y.dim) << where << " contact " << i;
    ASSERT_EQ(x.exclude, y.exclude) << where << " contact " << i;
    ASSERT_EQ(x.dist, y.dist) << where << " contact " << i;
    for (int k = 0; k < 3; ++k) ASSERT_EQ(x.pos[k], y.pos[k]) << where << " contact " << i;
    for (int k = 0; k < 9; ++k) ASSERT_EQ(x.frame[k], y.frame[k]) << where << " contact " << i;
  }
}

// Geoms of every type the filter bounds, in pairs, at random poses near touching:
// whenever their boxes are apart by the margin plus the slack, MuJoCo's narrow
// phase finds no contact. And the test has teeth: many pairs are apart while their
// bounding spheres overlap (the pairs the filter exists for), and many touch.
TEST(ContactFilterTest, BoxesApartMeansNoContactInTheNarrowPhase) {
  const char* types[] = {"sphere", "capsule", "ellipsoid", "cylinder", "box"};
  const char* sizes[] = {"0.05", "0.03 0.08", "0.04 0.07 0.02", "0.03 0.05", "0.3 0.5 0.02"};
  for (const double margin : {0.0, 0.01}) {
    int apart_spheres_overlapping = 0, touching = 0, wrongly_apart = 0;
    for (int a = 0; a < 5; ++a) {
      for (int b = a; b < 5; ++b) {
        std::string xml = "<mujoco><option timestep=\"0.002\"/><worldbody>";
        for (int k = 0; k < 2; ++k) {
          const int t = k == 0 ? a : b;
          xml += std::string("<body name=\"b") + std::to_string(k) +
                 "\"><freejoint/><geom type=\"" + types[t] + "\" size=\"" + sizes[t] +
                 "\" margin=\"" + std::to_string(margin) + "\"/></body>";
        }
        xml += "</worldbody></mujoco>";
        const std::string path = ::testing::TempDir() + "contact_filter_pair.xml";
        std::ofstream(path) << xml;
        char error[500] = "";
        mjModel* m = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
        ASSERT_NE(m, nullptr) << error;
        mjData* d = mj_makeData(m);
        std::mt19937_64 rng(17 + 5 * a + b);
        std::normal_distribution<double> gauss(0.0, 1.0);
        std::uniform_real_distribution<double> spread(0.0, 1.0);
        const int g1 = m->geom_type[0] <= m->geom_type[1] ? 0 : 1, g2 = 1 - g1;
        const mjfCollision narrow = mjCOLLISIONFUNC[m->geom_type[g1]][m->geom_type[g2]];
        ASSERT_NE(narrow, nullptr);
        for (int trial = 0; trial < 4000; ++trial) {
          for (int k = 0; k < 2; ++k) {
            mjtNum* q = d->qpos + 7 * k;
            // Body 0 at the origin; body 1 at a random direction, at distances
            // that straddle touching for these sizes.
            const double scale = k == 0 ? 0.0 : 0.02 + 0.6 * spread(rng);
            double dir[3] = {gauss(rng), gauss(rng), gauss(rng)};
            const double n = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
            for (int i = 0; i < 3; ++i) q[i] = scale * dir[i] / n;
            double quat[4] = {gauss(rng), gauss(rng), gauss(rng), gauss(rng)};
            mju_normalize4(quat);
            for (int i = 0; i < 4; ++i) q[3 + i] = quat[i];
          }
          mj_kinematics(m, d);
          mjContact con[mjMAXCONPAIR];
          const int contacts = narrow(m, d, con, g1, g2, margin);
          const bool apart = GeomBoxesApart(m, d, g1, g2, margin + kApartSlackM);
          if (contacts > 0) ++touching;
          if (contacts > 0 && apart) ++wrongly_apart;
          const double dist = mju_dist3(d->geom_xpos, d->geom_xpos + 3);
          if (apart && dist < m->geom_rbound[0] + m->geom_rbound[1] + margin)
            ++apart_spheres_overlapping;
        }
        mj_deleteData(d);
        mj_deleteModel(m);
      }
    }
    EXPECT_EQ(wrongly_apart, 0) << "margin " << margin;
    EXPECT_GT(touching, 10000) << "margin " << margin;
    EXPECT_GT(apart_spheres_overlapping, 5000) << "margin " << margin;
  }
}

TEST(ContactFilterTest, SkipsTheWallsButNotTheTableUnderTheCup) {
  World world(World::DefaultSceneFile());
  const mjModel* m = world.model();
  mjData* d = world.data();
  const int cup = mj_name2id(m, mjOBJ_GEOM, "cup");
  EXPECT_EQ(ContactFilter(m, d, cup, mj_name2id(m, mjOBJ_GEOM, "wall_front")), 1);
  EXPECT_EQ(ContactFilter(m, d, cup, mj_name2id(m, mjOBJ_GEOM, "ceiling")), 1);
  EXPECT_EQ(ContactFilter(m, d, cup, mj_name2id(m, mjOBJ_GEOM, "table_top")), 0);
  // Labels never collide; the robot's own links never collide with each other.
  EXPECT_EQ(ContactFilter(m, d, cup, mj_name2id(m, mjOBJ_GEOM, "cup_label")), 1);
  EXPECT_EQ(
      ContactFilter(m, d, mj_name2id(m, mjOBJ_GEOM, "pad_l"), mj_name2id(m, mjOBJ_GEOM, "pad_r")),
      1);
  EXPECT_EQ(ContactFilter(m, d, mj_name2id(m, mjOBJ_GEOM, "chassis"),
                          mj_name2id(m, mjOBJ_GEOM, "track_l")),
            1);
}

// home.xml and robot.xml exclude body pairs from the broad phase to save MuJoCo
// the work; they must be pairs MuJoCo's own rules never let collide anyway.
TEST(ContactFilterTest, ExcludedBodyPairsNeverCollideAnyway) {
  World world(World::DefaultSceneFile());
  const mjModel* m = world.model();
  ASSERT_GE(m->nexclude, 31);  // the robot's 28 and the scene's 3
  for (int e = 0; e < m->nexclude; ++e) {
    const int b1 = (m->exclude_signature[e] >> 16) - 1, b2 = (m->exclude_signature[e] & 0xFFFF) - 1;
    for (int g1 = m->body_geomadr[b1]; g1 < m->body_geomadr[b1] + m->body_geomnum[b1]; ++g1) {
      for (int g2 = m->body_geomadr[b2]; g2 < m->body_geomadr[b2] + m->body_geomnum[b2]; ++g2) {
        EXPECT_TRUE(BuiltinFilterDiscards(m, g1, g2))
            << mj_id2name(m, mjOBJ_BODY, b1) << " - " << mj_id2name(m, mjOBJ_BODY, b2) << ": geoms "
            << g1 << ", " << g2;
      }
    }
  }
}

// Two Worlds of one scene, one stepped with MuJoCo's built-in filter and one with
// ours, driven alike from `base_x_m`: after every step the same contacts and the
// same state. Returns the number of steps with a contact of the robot's.
int ExpectSameRun(const std::string& scene, void (*drive)(RobotSim&, double), int steps,
                  double base_x_m) {
  World ours_world(scene), theirs_world(scene);
  for (World* w : {&ours_world, &theirs_world}) w->SetBasePose({base_x_m, 0.0, 0.0});
  RobotSim ours(&ours_world, true), theirs(&theirs_world, true);
  for (RobotSim* s : {&ours, &theirs}) s->base().CommandEnable(0.0);
  const mjModel* m = ours_world.model();
  const int robot_root = m->body_rootid[ours_world.BodyId("base")];
  int robot_touching_steps = 0;
  for (int i = 0; i < steps; ++i) {
    drive(ours, ours.now_s());
    drive(theirs, theirs.now_s());
    ours.Step();
    {
      BuiltinFilter builtin;
      theirs.Step();
    }
    const mjData* a = ours_world.data();
    const mjData* b = theirs_world.data();
    ExpectSameContacts(a, b, "step " + std::to_string(i));
    if (::testing::Test::HasFailure()) return robot_touching_steps;
    EXPECT_EQ(std::memcmp(a->qpos, b->qpos, sizeof(mjtNum) * m->nq), 0) << "step " << i;
    EXPECT_EQ(std::memcmp(a->qvel, b->qvel, sizeof(mjtNum) * m->nv), 0) << "step " << i;
    if (::testing::Test::HasFailure()) return robot_touching_steps;
    bool robot_touches = false;
    for (int c = 0; c < a->ncon; ++c) {
      robot_touches = robot_touches ||
                      m->body_rootid[m->geom_bodyid[a->contact[c].geom1]] == robot_root ||
                      m->body_rootid[m->geom_bodyid[a->contact[c].geom2]] == robot_root;
    }
    robot_touching_steps += robot_touches;
  }
  return robot_touching_steps;
}

// The home scene with the base driving into the table and the arm sweeping low
// over it, so the base's bumpers, the gripper and the objects all make contacts.
void DriveIntoTheTable(RobotSim& sim, double t) {
  if (std::fmod(t + 1e-9, 0.02) > 2e-3) return;  // commands at 50 Hz
  sim.base().CommandVelocity(t < 1.5 ? 0.5 : -0.2, 0.3 * std::sin(3 * t), t);
  if (t < 1e-9) {
    sim.module(1).MoveRamp(1.2, 1.5, 3.0, t);
    sim.module(3).MoveRamp(-0.6, 1.5, 3.0, t);
    sim.gripper().Move(0.068, 0.08);
  }
  if (std::abs(t - 1.0) < 1e-9) sim.module(2).MoveRamp(1.0, 1.5, 3.0, t);
}

TEST(ContactFilterTest, HomeSceneSameContactsAndStateBitForBit) {
  // The base starts with its front 0.25 m before the table's edge (x = 1.0 m).
  const int robot_touching =
      ExpectSameRun(World::DefaultSceneFile(), DriveIntoTheTable, 1500, 0.45);
  EXPECT_GT(robot_touching, 100);
}

// The built-in filter's weld and parent rules, which the home scene's robot (kept
// apart by contype/conaffinity) does not exercise: a chain of bodies with
// overlapping geoms, with the parent filter on (parent and child never collide,
// grandchild and grandparent do) and off.
void Sway(RobotSim&, double) {}

std::string ChainScene(bool filterparent) {
  const std::string chain =
      "<body name=\"a\" pos=\"2 2 0.5\"><freejoint/><geom type=\"box\" size=\"0.1 0.1 0.1\"/>"
      "<body name=\"b\" pos=\"0 0 0.15\"><joint type=\"hinge\" axis=\"1 0 0\"/>"
      "<geom type=\"capsule\" fromto=\"0 0 -0.1 0 0 0.1\" size=\"0.06\"/>"
      "<body name=\"c\" pos=\"0 0 0.12\"><joint type=\"hinge\" axis=\"0 1 0\"/>"
      "<geom type=\"cylinder\" size=\"0.08 0.05\"/>"
      "<body name=\"w\" pos=\"0 0 0.05\"><geom type=\"sphere\" size=\"0.05\"/></body>"  // welded to
                                                                                        // c
      "</body></body></body>"
      "<geom name=\"floor\" type=\"plane\" size=\"5 5 0.1\"/>";
  std::string path = test::WriteTestScene(chain);
  if (!filterparent) {
    // Rewrite the scene's <option> to switch the parent filter off.
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    std::string s = text.str();
    const std::string option = "jacobian=\"sparse\"/>";
    s.replace(s.find(option), option.size(),
              "jacobian=\"sparse\"><flag filterparent=\"disable\"/></option>");
    std::ofstream(path) << s;
  }
  return path;
}

TEST(ContactFilterTest, ParentAndWeldRulesAsBuiltIn) {
  for (const bool filterparent : {true, false}) {
    SCOPED_TRACE(filterparent ? "filterparent on" : "filterparent off");
    ExpectSameRun(ChainScene(filterparent), Sway, 500, 0.0);
  }
}

TEST(ContactFilterTest, RefusesToReplaceAnotherFilter) {
  BuiltinFilter restore;
  mjcb_contactfilter = [](const mjModel*, mjData*, int, int) { return 0; };
  EXPECT_THROW(InstallContactFilter(), std::logic_error);
  mjcb_contactfilter = nullptr;
  EXPECT_NO_THROW(InstallContactFilter());
  EXPECT_EQ(mjcb_contactfilter, ContactFilter);
}

}  // namespace
}  // namespace vsgrasp::sim
