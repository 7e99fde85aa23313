// Physics step benchmark (the time outside rendering in --fast). Run by hand:
//   build/benchmarks/sim_step_benchmark [--pairs] [seconds=20] [CONTENDER...]
// CONTENDER is SCENE_FILE[,key=value...] (default: simulator/models/home.xml);
// keys override the loaded model's <option>: mpr_tolerance, mpr_iterations,
// tolerance, iterations, noslip_iterations; filter=0 steps it with MuJoCo's
// built-in contact filter instead of simulator/contact_filter.h's; idle=1 starts
// it as vsgrasp-sim without a scenario (base at the origin, arm at 0) and sends no
// commands (the first contender decides which drive the others get compared in). Every contender
// runs the same scripted drive (the base weaving forward/back and turning, the arm ramping between
// two poses, the gripper opening and closing) with the real drivers (RobotSim), in blocks of 1
// simulated second alternated between contenders, so a changing load on the machine falls on all of
// them alike. Prints, per contender, the median and mean of RobotSim::Step in us, MuJoCo's own
// stage timers (mjcb_time) in us a step, the mean contact and constraint counts, whether its state
// stayed equal to the first contender's bit for bit, and how far its trajectory parts from the
// first's (base and free objects, mm, at the end and at most).
// --pairs also times MuJoCo's narrow phase per geom pair (its exported table of
// pair functions, mjCOLLISIONFUNC, wrapped) and prints the costliest pairs of the
// first contender: calls and us a step, and the contacts they make.

#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "simulator/contact_filter.h"
#include "simulator/robot_sim.h"
#include "simulator/world.h"

namespace {

using Clock = std::chrono::steady_clock;
using vsgrasp::sim::RobotSim;
using vsgrasp::sim::World;

mjtNum NowUs() {
  return std::chrono::duration<double, std::micro>(Clock::now().time_since_epoch()).count();
}

// --pairs: the narrow phase of every geom pair, timed.
struct PairCost {
  double calls = 0, us = 0, contacts = 0;
};
mjfCollision g_original[mjNGEOMTYPES][mjNGEOMTYPES];
std::map<std::pair<int, int>, PairCost>* g_pairs = nullptr;
const mjModel* g_profiled = nullptr;

int TimedCollision(const mjModel* m, const mjData* d, mjContact* con, int g1, int g2,
                   mjtNum margin) {
  const auto t0 = Clock::now();
  const int n = g_original[m->geom_type[g1]][m->geom_type[g2]](m, d, con, g1, g2, margin);
  if (m == g_profiled) {
    PairCost& c = (*g_pairs)[{g1, g2}];
    c.calls += 1;
    c.us += std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    c.contacts += n;
  }
  return n;
}

double g_filter_calls = 0, g_filter_us = 0;
struct BodyPairCalls {
  double calls = 0, passed = 0;
};
std::map<std::pair<int, int>, BodyPairCalls> g_body_pairs;
int TimedFilter(const mjModel* m, mjData* d, int g1, int g2) {
  const auto t0 = Clock::now();
  const int r = vsgrasp::sim::ContactFilter(m, d, g1, g2);
  if (m == g_profiled) {
    const int b1 = m->geom_bodyid[g1], b2 = m->geom_bodyid[g2];
    BodyPairCalls& bp = g_body_pairs[{std::min(b1, b2), std::max(b1, b2)}];
    bp.calls += 1;
    bp.passed += r == 0;
    g_filter_calls += 1;
    g_filter_us += std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
  }
  return r;
}

void WrapCollisionTable() {
  for (int i = 0; i < mjNGEOMTYPES; ++i) {
    for (int j = 0; j < mjNGEOMTYPES; ++j) {
      g_original[i][j] = mjCOLLISIONFUNC[i][j];
      if (mjCOLLISIONFUNC[i][j] != nullptr) mjCOLLISIONFUNC[i][j] = TimedCollision;
    }
  }
}

std::string GeomName(const mjModel* m, int g) {
  const char* name = mj_id2name(m, mjOBJ_GEOM, g);
  if (name != nullptr) return name;
  return std::string(mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[g])) + "#" + std::to_string(g);
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(p * static_cast<double>(v.size() - 1))];
}

struct Contender {
  std::string spec;
  std::unique_ptr<World> world;
  std::unique_ptr<RobotSim> sim;
  std::vector<double> step_us;
  double ncon_sum = 0, nefc_sum = 0;
  double max_part_mm = 0, end_part_mm = 0;
  long steps = 0;
  bool filter = true;     // simulator/contact_filter.h's filter, else MuJoCo's own
  bool idle = false;      // vsgrasp-sim's start without a scenario: origin, arm at 0, no commands
  bool identical = true;  // qpos and qvel equal to the first contender's after every block
};

void ApplyOverride(Contender* c, const std::string& kv) {
  mjModel* m = c->world->mutable_model();
  const size_t eq = kv.find('=');
  if (eq == std::string::npos)
    throw std::invalid_argument("override '" + kv + "' is not key=value");
  const std::string key = kv.substr(0, eq);
  const double value = std::atof(kv.c_str() + eq + 1);
  if (key == "filter") {
    c->filter = value != 0;
  } else if (key == "idle") {
    c->idle = value != 0;
  } else if (key == "mpr_tolerance") {
    m->opt.mpr_tolerance = value;
  } else if (key == "mpr_iterations") {
    m->opt.mpr_iterations = static_cast<int>(value);
  } else if (key == "tolerance") {
    m->opt.tolerance = value;
  } else if (key == "iterations") {
    m->opt.iterations = static_cast<int>(value);
  } else if (key == "noslip_iterations") {
    m->opt.noslip_iterations = static_cast<int>(value);
  } else {
    throw std::invalid_argument("unknown override key '" + key + "'");
  }
}

std::unique_ptr<Contender> MakeContender(const std::string& spec) {
  auto c = std::make_unique<Contender>();
  c->spec = spec;
  std::stringstream parts(spec);
  std::string file;
  std::getline(parts, file, ',');
  c->world = std::make_unique<World>(file.empty() ? World::DefaultSceneFile() : file);
  for (std::string kv; std::getline(parts, kv, ',');) ApplyOverride(c.get(), kv);
  if (c->idle) {
    c->world->SetArmPositions({0, 0, 0, 0});
    c->world->SetBasePose({0, 0, 0});
  } else {
    c->world->SetBasePose({0.5, 0.15, 0.0});
    c->world->SetArmPositions({0, 0.25, 0, -1.75});
  }
  c->sim = std::make_unique<RobotSim>(c->world.get(), true);
  c->sim->base().CommandEnable(0.0);
  return c;
}

// The scripted drive at time t (commands every 20 ms, as a 50 Hz controller).
void Command(RobotSim& sim, double t) {
  const double v = 0.15 * std::sin(2 * M_PI * t / 8.0);
  const double w = 0.4 * std::sin(2 * M_PI * t / 5.0);
  sim.base().CommandVelocity(v, w, t);
  const double tt = std::fmod(t, 4.0);
  if (std::abs(tt) < 1e-9) {
    sim.module(1).MoveRamp(0.6, 1.0, 2.0, t);
    sim.module(3).MoveRamp(-1.2, 1.0, 2.0, t);
    sim.gripper().Move(0.06, 0.05);
  } else if (std::abs(tt - 2.0) < 1e-9) {
    sim.module(1).MoveRamp(0.25, 1.0, 2.0, t);
    sim.module(3).MoveRamp(-1.75, 1.0, 2.0, t);
    sim.gripper().Move(0.02, 0.05);
  }
}

// Largest distance (mm) between the base and free-body positions of two worlds.
double PartMm(const World& a, const World& b) {
  const mjModel* m = a.model();
  const mjData* da = a.data();
  const mjData* db = b.data();
  double worst = 0;
  for (int j = 0; j < m->njnt; ++j) {
    const int adr = m->jnt_qposadr[j];
    if (m->jnt_type[j] == mjJNT_FREE) {
      const double dx = da->qpos[adr] - db->qpos[adr], dy = da->qpos[adr + 1] - db->qpos[adr + 1],
                   dz = da->qpos[adr + 2] - db->qpos[adr + 2];
      worst = std::max(worst, 1000.0 * std::sqrt(dx * dx + dy * dy + dz * dz));
    } else if (m->jnt_type[j] == mjJNT_SLIDE) {
      worst = std::max(worst, 1000.0 * std::abs(da->qpos[adr] - db->qpos[adr]));
    }
  }
  return worst;
}

}  // namespace

int main(int argc, char** argv) {
  int arg = 1;
  const bool pairs = argc > arg && std::string(argv[arg]) == "--pairs";
  if (pairs) ++arg;
  const double seconds = argc > arg ? std::atof(argv[arg]) : 20.0;
  std::vector<std::unique_ptr<Contender>> contenders;
  for (int i = arg + 1; i < argc; ++i) contenders.push_back(MakeContender(argv[i]));
  if (contenders.empty()) contenders.push_back(MakeContender(""));
  std::map<std::pair<int, int>, PairCost> pair_costs;
  if (pairs) {
    g_pairs = &pair_costs;
    g_profiled = contenders[0]->world->model();
    WrapCollisionTable();
  }
  mjcb_time = NowUs;
  const int per_block = static_cast<int>(std::lround(1.0 / contenders[0]->world->timestep_s()));
  const int command_every =
      static_cast<int>(std::lround(0.02 / contenders[0]->world->timestep_s()));
  const int blocks = static_cast<int>(std::lround(seconds));
  for (auto& c : contenders) {
    for (int i = 0; i < mjNTIMER; ++i) c->world->data()->timer[i] = mjTimerStat{0, 0};
  }
  for (int block = 0; block < blocks; ++block) {
    for (auto& c : contenders) {
      RobotSim& sim = *c->sim;
      mjcb_contactfilter =
          c->filter ? (pairs ? TimedFilter : vsgrasp::sim::ContactFilter) : nullptr;
      for (int s = 0; s < per_block; ++s) {
        if (!c->idle && c->steps % command_every == 0) Command(sim, sim.now_s());
        const auto t0 = Clock::now();
        sim.Step();
        c->step_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
        const mjData* d = c->world->data();
        c->ncon_sum += d->ncon;
        c->nefc_sum += d->nefc;
        ++c->steps;
      }
    }
    for (auto& c : contenders) {
      c->end_part_mm = PartMm(*contenders[0]->world, *c->world);
      c->max_part_mm = std::max(c->max_part_mm, c->end_part_mm);
      const mjModel* m = c->world->model();
      const mjData* d0 = contenders[0]->world->data();
      const mjData* d = c->world->data();
      c->identical = c->identical && m->nq == contenders[0]->world->model()->nq &&
                     std::memcmp(d->qpos, d0->qpos, sizeof(mjtNum) * m->nq) == 0 &&
                     std::memcmp(d->qvel, d0->qvel, sizeof(mjtNum) * m->nv) == 0;
    }
  }

  std::printf(
      "sim_step_benchmark: %d s simulated each, %d steps of %.1f ms, 1 s blocks alternated\n",
      blocks, per_block * blocks, 1000 * contenders[0]->world->timestep_s());
  const mjOption& o = contenders[0]->world->model()->opt;
  std::printf(
      "first contender's options: mpr_tolerance %g, mpr_iterations %d, tolerance %g, iterations "
      "%d, "
      "solver %d, jacobian %d, cone %d\n",
      o.mpr_tolerance, o.mpr_iterations, o.tolerance, o.iterations, o.solver, o.jacobian, o.cone);
  std::printf(
      "| contender | step us p50 | mean | p90 | kinematics | inertia | collision | make constraint "
      "| "
      "project | velocity | constraint solver | rest | contacts | rows | same as first | parts "
      "from first, "
      "mm end / max |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | "
      "--- |\n");
  for (auto& c : contenders) {
    const mjData* d = c->world->data();
    const double n = static_cast<double>(c->steps);
    auto timer = [&](int t) { return d->timer[t].duration / n; };
    double mean = 0;
    for (double x : c->step_us) mean += x;
    mean /= n;
    const int stages[] = {mjTIMER_POS_KINEMATICS, mjTIMER_POS_INERTIA, mjTIMER_POS_COLLISION,
                          mjTIMER_POS_MAKE,       mjTIMER_POS_PROJECT, mjTIMER_VELOCITY,
                          mjTIMER_CONSTRAINT};
    double rest = mean;
    std::printf("| %s | %.1f | %.1f | %.1f |", c->spec.empty() ? "home.xml" : c->spec.c_str(),
                Percentile(c->step_us, 0.5), mean, Percentile(c->step_us, 0.9));
    for (int t : stages) {
      std::printf(" %.1f |", timer(t));
      rest -= timer(t);
    }
    std::printf(" %.1f | %.1f | %.1f | %s | %.3f / %.3f |\n", rest, c->ncon_sum / n,
                c->nefc_sum / n, c->identical ? "bit for bit" : "no", c->end_part_mm,
                c->max_part_mm);
  }
  if (pairs) {
    const mjModel* m = contenders[0]->world->model();
    const double n = static_cast<double>(contenders[0]->steps);
    std::vector<std::pair<std::pair<int, int>, PairCost>> sorted(pair_costs.begin(),
                                                                 pair_costs.end());
    std::sort(sorted.begin(), sorted.end(),
              [](const auto& a, const auto& b) { return a.second.us > b.second.us; });
    double total = 0;
    for (const auto& p : sorted) total += p.second.us;
    std::printf(
        "\nnarrow phase of %s: %.1f us a step in %zu geom pairs (timed; the timing adds ~0.05 us a "
        "call)\n",
        contenders[0]->spec.empty() ? "home.xml" : contenders[0]->spec.c_str(), total / n,
        sorted.size());
    std::printf("contact filter: %.1f calls a step, %.2f us a step (timed)\n", g_filter_calls / n,
                g_filter_us / n);
    std::vector<std::pair<std::pair<int, int>, BodyPairCalls>> bodies(g_body_pairs.begin(),
                                                                      g_body_pairs.end());
    std::sort(bodies.begin(), bodies.end(),
              [](const auto& a, const auto& b) { return a.second.calls > b.second.calls; });
    std::printf(
        "| body pair | filter calls a step | passed to the narrow phase a step |\n| --- | --- | "
        "--- |\n");
    for (size_t i = 0; i < bodies.size() && i < 40; ++i) {
      std::printf("| %s - %s | %.1f | %.3f |\n", mj_id2name(m, mjOBJ_BODY, bodies[i].first.first),
                  mj_id2name(m, mjOBJ_BODY, bodies[i].first.second), bodies[i].second.calls / n,
                  bodies[i].second.passed / n);
    }
    std::printf(
        "| geom pair | types | calls a step | us a step | us a call | contacts a step |\n"
        "| --- | --- | --- | --- | --- | --- |\n");
    for (size_t i = 0; i < sorted.size() && i < 25; ++i) {
      const auto& [g, c] = sorted[i];
      std::printf("| %s - %s | %d-%d | %.2f | %.2f | %.2f | %.2f |\n", GeomName(m, g.first).c_str(),
                  GeomName(m, g.second).c_str(), m->geom_type[g.first], m->geom_type[g.second],
                  c.calls / n, c.us / n, c.us / std::max(c.calls, 1.0), c.contacts / n);
    }
  }
  return 0;
}
