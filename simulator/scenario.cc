#include "simulator/scenario.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>

#include "common/io/cli.h"
#include "common/math/rotation.h"

namespace vsgrasp::sim {
namespace {

using cli::CliError;
using nlohmann::json;

constexpr double kDeg = M_PI / 180.0;
constexpr int kMaxDraws = 1000;

std::string Fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void CheckKeys(const json& j, const std::set<std::string>& allowed, const std::string& where) {
  if (!j.is_object()) throw CliError(where + " must be a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!allowed.count(it.key())) {
      std::string list;
      for (const std::string& k : allowed) list += (list.empty() ? "" : ", ") + k;
      throw CliError(where + ": unknown key '" + it.key() + "' (known: " + list + ")");
    }
  }
}

double Num(const json& j, const std::string& what, double lo, double hi) {
  const double v = cli::FiniteNumberFromJson(j, what);
  if (v < lo || v > hi)
    throw CliError(what + " = " + Fmt(v) + " is outside [" + Fmt(lo) + ", " + Fmt(hi) + "]");
  return v;
}

// [lo, hi] with lo <= hi, both inside [min, max].
Range RangeOf(const json& j, const std::string& what, double min, double max) {
  if (!j.is_array() || j.size() != 2) throw CliError(what + " must be a range [lo, hi]");
  Range r;
  r.lo = Num(j[0], what + "[0]", min, max);
  r.hi = Num(j[1], what + "[1]", min, max);
  if (r.lo > r.hi) throw CliError(what + " = [" + Fmt(r.lo) + ", " + Fmt(r.hi) + "] has lo > hi");
  r.set = true;
  return r;
}

bool HasMark(const World& world, const std::string& body) {
  for (const MarkInfo& m : world.marks()) {
    if (m.object_body == body) return true;
  }
  return false;
}

std::string MarkedBodies(const World& world) {
  std::string list;
  for (const MarkInfo& m : world.marks()) list += (list.empty() ? "" : ", ") + m.object_body;
  return list;
}

RandomizeSpec ParseRandomize(const json& r, const World& world) {
  RandomizeSpec spec;
  CheckKeys(r,
            {"target", "distance_m", "bearing_deg", "heading_deg", "lighting_scale", "track_slip"},
            "randomize");
  if (r.contains("target")) {
    const json& t = r["target"];
    std::vector<std::string> names;
    if (t.is_string()) {
      names.push_back(t.get<std::string>());
    } else if (t.is_array() && !t.empty()) {
      for (const json& n : t) {
        if (!n.is_string())
          throw CliError("randomize.target must be an object name or a list of them");
        names.push_back(n.get<std::string>());
      }
    } else {
      throw CliError("randomize.target must be an object name or a non-empty list of them");
    }
    for (const std::string& n : names) {
      if (!HasMark(world, n)) {
        throw CliError("randomize.target: no object with a mark named '" + n +
                       "' (marked: " + MarkedBodies(world) + ")");
      }
      if (std::find(spec.targets.begin(), spec.targets.end(), n) != spec.targets.end()) {
        throw CliError("randomize.target names '" + n + "' twice");
      }
      spec.targets.push_back(n);
    }
    // The default ranges: 1 to 3 m, +-30 deg, +-45 deg.
    spec.distance_m = {1.0, 3.0, true};
    spec.bearing_deg = {-30.0, 30.0, true};
    spec.heading_deg = {-45.0, 45.0, true};
  }
  const bool has_pose_key =
      r.contains("distance_m") || r.contains("bearing_deg") || r.contains("heading_deg");
  if (has_pose_key && spec.targets.empty()) {
    throw CliError(
        "randomize: distance_m, bearing_deg and heading_deg are about a target's mark; "
        "give randomize.target");
  }
  if (r.contains("distance_m"))
    spec.distance_m = RangeOf(r["distance_m"], "randomize.distance_m", 0.3, 8.0);
  if (r.contains("bearing_deg"))
    spec.bearing_deg = RangeOf(r["bearing_deg"], "randomize.bearing_deg", -180, 180);
  if (r.contains("heading_deg"))
    spec.heading_deg = RangeOf(r["heading_deg"], "randomize.heading_deg", -180, 180);
  if (r.contains("lighting_scale")) {
    spec.lighting_scale = RangeOf(r["lighting_scale"], "randomize.lighting_scale", 0.0, 5.0);
  }
  if (r.contains("track_slip")) {
    const json& s = r["track_slip"];
    CheckKeys(s, {"longitudinal", "yaw"}, "randomize.track_slip");
    if (s.contains("longitudinal")) {
      spec.slip_longitudinal =
          RangeOf(s["longitudinal"], "randomize.track_slip.longitudinal", 0.0, 0.9);
    }
    if (s.contains("yaw")) spec.slip_yaw = RangeOf(s["yaw"], "randomize.track_slip.yaw", 0.0, 0.9);
  }
  return spec;
}

// The robot touches only the floor (planes) and its own parts.
bool RobotIsFree(World* world) {
  const mjModel* m = world->model();
  const mjData* d = world->data();
  const int robot_root = m->body_rootid[world->BodyId("base")];
  for (int i = 0; i < d->ncon; ++i) {
    const int g1 = d->contact[i].geom1, g2 = d->contact[i].geom2;
    const bool r1 = m->body_rootid[m->geom_bodyid[g1]] == robot_root;
    const bool r2 = m->body_rootid[m->geom_bodyid[g2]] == robot_root;
    if (r1 == r2) continue;  // not the robot, or robot-robot (self-collision is off)
    const int other = r1 ? g2 : g1;
    if (m->geom_type[other] == mjGEOM_PLANE) continue;
    if (d->contact[i].dist < 0) return false;
  }
  return true;
}

// The base can turn in place at `pose`: free at every 10 degrees of yaw, also
// with the base 5 cm off in any of four directions (the turns of SEARCH and
// its survey revolution, and a little drift). Leaves the world at `pose`.
bool CanTurnInPlace(World* world, const BasePose2d& pose) {
  constexpr double kSpareM = 0.05;
  const double offsets[5][2] = {{0, 0}, {kSpareM, 0}, {-kSpareM, 0}, {0, kSpareM}, {0, -kSpareM}};
  bool free = true;
  for (int k = 0; k < 36 && free; ++k) {
    for (const auto& o : offsets) {
      BasePose2d p = pose;
      p.x_m += o[0];
      p.y_m += o[1];
      p.yaw_rad = WrapAngle(pose.yaw_rad + k * 10.0 * kDeg);
      world->SetBasePose(p);
      if (!RobotIsFree(world)) {
        free = false;
        break;
      }
    }
  }
  world->SetBasePose(pose);
  return free;
}

// A ray from the mark toward the robot (at the mark's height) reaches the robot's
// footprint before anything else; labels and the target itself do not block.
bool MarkInView(World* world, const std::string& target, const Eigen::Vector3d& mark_m,
                const BasePose2d& pose) {
  const mjModel* m = world->model();
  const Eigen::Vector3d robot(pose.x_m, pose.y_m, mark_m.z());
  Eigen::Vector3d dir = robot - mark_m;
  const double dist = dir.norm();
  dir /= dist;
  const int robot_root = m->body_rootid[world->BodyId("base")];
  mjtNum pnt[3] = {mark_m.x(), mark_m.y(), mark_m.z()};
  mjtNum vec[3] = {dir.x(), dir.y(), dir.z()};
  mjtNum from_start = 0;
  int geom = -1;
  // Step past hits on the target body (the mark sits on it) up to a few times.
  for (int hop = 0; hop < 8; ++hop) {
    const mjtNum h = mj_ray(m, world->data(), pnt, vec, nullptr, 1, world->BodyId(target), &geom);
    if (h < 0) return true;  // nothing at all
    if (m->body_rootid[m->geom_bodyid[geom]] == robot_root) return true;
    if (from_start + h >= dist) return true;
    // A paper-thin label (no contact, no mass) of another object does not hide it.
    if (m->geom_contype[geom] == 0 && m->geom_conaffinity[geom] == 0 &&
        m->geom_size[3 * geom + 2] < 0.002) {
      for (int k = 0; k < 3; ++k) pnt[k] += (h + 1e-4) * vec[k];
      from_start += h + 1e-4;
      continue;
    }
    return false;
  }
  return false;
}

// "hil_faults": {...} (hil_faults.h; simulator/README.md, "Faults at the wire").
HilFaultConfig ParseHilFaults(const json& f) {
  HilFaultConfig c;
  CheckKeys(f,
            {"drop_request_fraction", "drop_reply_fraction", "silent_modules",
             "arcos_bad_checksum_fraction", "arcos_garbage"},
            "hil_faults");
  if (f.contains("drop_request_fraction"))
    c.drop_request_fraction =
        Num(f["drop_request_fraction"], "hil_faults.drop_request_fraction", 0, 0.99);
  if (f.contains("drop_reply_fraction"))
    c.drop_reply_fraction =
        Num(f["drop_reply_fraction"], "hil_faults.drop_reply_fraction", 0, 0.99);
  if (f.contains("silent_modules")) {
    const json& list = f["silent_modules"];
    if (!list.is_array())
      throw CliError("hil_faults.silent_modules must be a list of {\"module_id\", \"time_s\"}");
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string where = "hil_faults.silent_modules[" + std::to_string(i) + "]";
      CheckKeys(list[i], {"module_id", "time_s"}, where);
      if (!list[i].contains("module_id") || !list[i].contains("time_s"))
        throw CliError(where + " needs module_id (an M5 id, 1..31) and time_s");
      const double id = Num(list[i]["module_id"], where + ".module_id", 1, 31);
      if (id != std::floor(id)) throw CliError(where + ".module_id must be a whole number 1..31");
      c.silent_modules.push_back(
          {static_cast<int>(id), Num(list[i]["time_s"], where + ".time_s", 0, 1e6)});
    }
  }
  if (f.contains("arcos_bad_checksum_fraction"))
    c.arcos_bad_checksum_fraction =
        Num(f["arcos_bad_checksum_fraction"], "hil_faults.arcos_bad_checksum_fraction", 0, 0.99);
  if (f.contains("arcos_garbage")) {
    const json& g = f["arcos_garbage"];
    CheckKeys(g, {"period_s", "bytes"}, "hil_faults.arcos_garbage");
    if (!g.contains("period_s") || !g.contains("bytes"))
      throw CliError("hil_faults.arcos_garbage needs period_s and bytes");
    c.arcos_garbage_period_s = Num(g["period_s"], "hil_faults.arcos_garbage.period_s", 0.001, 3600);
    const double n = Num(g["bytes"], "hil_faults.arcos_garbage.bytes", 1, 1000);
    if (n != std::floor(n))
      throw CliError("hil_faults.arcos_garbage.bytes must be a whole number 1..1000");
    c.arcos_garbage_bytes = static_cast<int>(n);
  }
  return c;
}

}  // namespace

double Uniform01(uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }

json RealizedScenario::ToJson() const {
  json j = {{"lighting_scale", light_scale},
            {"track_slip", {{"longitudinal", slip_long}, {"yaw", slip_yaw}}}};
  if (!target.empty()) {
    j["target"] = target;
    j["distance_m"] = distance_m;
    j["bearing_deg"] = bearing_deg;
    j["heading_deg"] = heading_deg;
    j["draws"] = draws;
    j["robot_start"] = {
        {"x_m", robot_start.x_m}, {"y_m", robot_start.y_m}, {"yaw_rad", robot_start.yaw_rad}};
  }
  return j;
}

json ReadScenarioJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CliError("cannot read scenario file '" + path + "'");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw CliError("scenario '" + path + "' is not valid JSON: " + e.what());
  }
}

std::string SceneFileOf(const json& j) {
  if (!j.is_object() || !j.contains("scene")) return World::DefaultSceneFile();
  const json& scene = j["scene"];
  if (!scene.is_string())
    throw CliError("scene: expected a file name of simulator/models/, e.g. \"home.xml\"");
  const std::string name = scene.get<std::string>();
  const std::filesystem::path path = std::filesystem::path(World::ModelsDirectory()) / name;
  if (name.empty() || name.find('/') != std::string::npos || name.size() < 5 ||
      name.compare(name.size() - 4, 4, ".xml") != 0 || !std::filesystem::is_regular_file(path)) {
    throw CliError("scene: '" + name + "' is not a model file of " + World::ModelsDirectory());
  }
  return path.string();
}

Scenario ParseScenario(const json& j, const World& world) {
  Scenario s;
  if (j.is_null()) return s;
  CheckKeys(j,
            {"robot_start", "arm_start", "modules_homed", "lighting", "track_slip", "objects",
             "faults", "hil_faults", "randomize", "camera", "scene"},
            "scenario");
  if (j.contains("scene")) SceneFileOf(j);  // validated here too, for a clear error from either
  if (j.contains("camera")) {
    CheckKeys(j["camera"], {"antialias_samples"}, "camera");
    if (j["camera"].contains("antialias_samples")) {
      const double n = Num(j["camera"]["antialias_samples"], "camera.antialias_samples", 0, 16);
      if (n != std::floor(n))
        throw CliError("camera.antialias_samples must be a whole number 0..16");
      s.antialias_samples = static_cast<int>(n);
    }
  }
  if (j.contains("robot_start")) {
    const json& r = j["robot_start"];
    CheckKeys(r, {"x_m", "y_m", "yaw_rad"}, "robot_start");
    s.robot_start_given = true;
    s.robot_start.x_m = Num(r.value("x_m", json(0.0)), "robot_start.x_m", -10, 10);
    s.robot_start.y_m = Num(r.value("y_m", json(0.0)), "robot_start.y_m", -10, 10);
    s.robot_start.yaw_rad = Num(r.value("yaw_rad", json(0.0)), "robot_start.yaw_rad", -M_PI, M_PI);
  }
  if (j.contains("arm_start")) {
    const json& a = j["arm_start"];
    if (!a.is_array() || a.size() != 4)
      throw CliError("arm_start must be 4 angles (rad), module ids 1..4");
    for (int i = 0; i < 4; ++i) {
      s.arm_start[i] = Num(a[i], "arm_start[" + std::to_string(i) + "]",
                           world.config().arm_soft_min_rad[i], world.config().arm_soft_max_rad[i]);
    }
  }
  if (j.contains("modules_homed")) {
    if (!j["modules_homed"].is_boolean()) throw CliError("modules_homed must be true or false");
    s.modules_homed = j["modules_homed"];
  }
  if (j.contains("lighting")) {
    CheckKeys(j["lighting"], {"scale"}, "lighting");
    s.light_scale_given = j["lighting"].contains("scale");
    s.light_scale = Num(j["lighting"].value("scale", json(1.0)), "lighting.scale", 0.0, 5.0);
  }
  if (j.contains("track_slip")) {
    CheckKeys(j["track_slip"], {"longitudinal", "yaw"}, "track_slip");
    s.slip_long = Num(j["track_slip"].value("longitudinal", json(world.config().base_slip_long)),
                      "track_slip.longitudinal", 0.0, 0.9);
    s.slip_yaw = Num(j["track_slip"].value("yaw", json(world.config().base_slip_yaw)),
                     "track_slip.yaw", 0.0, 0.9);
  }
  if (j.contains("objects")) {
    const json& objects = j["objects"];
    if (!objects.is_object()) throw CliError("objects must map body names to poses");
    const std::vector<std::string> bodies = world.FreeBodies();
    for (auto it = objects.begin(); it != objects.end(); ++it) {
      if (std::find(bodies.begin(), bodies.end(), it.key()) == bodies.end()) {
        throw CliError("objects: the scene has no movable object '" + it.key() + "'");
      }
      const std::string where = "objects." + it.key();
      CheckKeys(it.value(), {"p_m", "yaw_rad"}, where);
      if (!it.value().contains("p_m")) throw CliError(where + " needs p_m [x, y, z] in metres");
      const json& p = it.value().at("p_m");
      if (!p.is_array() || p.size() != 3)
        throw CliError(where + ".p_m must be [x, y, z] in metres");
      const Eigen::Vector3d pos(Num(p[0], where + ".p_m[0]", -10, 10),
                                Num(p[1], where + ".p_m[1]", -10, 10),
                                Num(p[2], where + ".p_m[2]", 0, 3));
      s.objects[it.key()] = {
          pos, Num(it.value().value("yaw_rad", json(0.0)), where + ".yaw_rad", -M_PI, M_PI)};
    }
  }
  if (j.contains("faults")) {
    const json& f = j["faults"];
    FaultConfig& c = s.faults;
    CheckKeys(f,
              {"image_noise_std", "drop_every_nth_frame", "drop_frame_fraction", "added_latency_s",
               "module_error"},
              "faults");
    if (f.contains("image_noise_std"))
      c.image_noise_std = Num(f["image_noise_std"], "faults.image_noise_std", 0, 100);
    if (f.contains("drop_every_nth_frame")) {
      const double n = Num(f["drop_every_nth_frame"], "faults.drop_every_nth_frame", 0, 1000);
      if (n != std::floor(n) || n == 1) {
        throw CliError(
            "faults.drop_every_nth_frame must be a whole number >= 2 (0: none); 1 would drop every "
            "frame");
      }
      c.drop_every_nth_frame = static_cast<int>(n);
    }
    if (f.contains("drop_frame_fraction")) {
      c.drop_frame_fraction = Num(f["drop_frame_fraction"], "faults.drop_frame_fraction", 0, 0.99);
    }
    if (f.contains("added_latency_s"))
      c.added_latency_s = Num(f["added_latency_s"], "faults.added_latency_s", 0, 1);
    if (f.contains("module_error")) {
      const json& m = f["module_error"];
      CheckKeys(m, {"module_id", "time_s"}, "faults.module_error");
      if (!m.contains("module_id") || !m.contains("time_s")) {
        throw CliError("faults.module_error needs module_id (1..4) and time_s");
      }
      const double id = Num(m["module_id"], "faults.module_error.module_id", 1, 4);
      if (id != std::floor(id))
        throw CliError("faults.module_error.module_id must be a whole number 1..4");
      c.error_module_id = static_cast<int>(id);
      c.error_time_s = Num(m["time_s"], "faults.module_error.time_s", 0, 1e6);
    }
  }
  if (j.contains("hil_faults")) s.hil_faults = ParseHilFaults(j["hil_faults"]);
  if (j.contains("randomize")) {
    s.randomize = ParseRandomize(j["randomize"], world);
    const RandomizeSpec& r = s.randomize;
    if (!r.targets.empty() && s.robot_start_given) {
      throw CliError("robot_start and randomize.target both set the robot's start; keep one");
    }
    if (r.lighting_scale.set && s.light_scale_given) {
      throw CliError("lighting.scale and randomize.lighting_scale both set the lighting; keep one");
    }
    if ((r.slip_longitudinal.set || r.slip_yaw.set) && s.slip_long >= 0) {
      throw CliError("track_slip and randomize.track_slip both set the slip; keep one");
    }
  }
  return s;
}

RealizedScenario SetUpWorld(const Scenario& s, uint64_t seed, World* world) {
  // Read by CameraRenderer when it makes its context, so set before it exists.
  if (s.antialias_samples >= 0)
    world->mutable_model()->vis.quality.offsamples = s.antialias_samples;
  for (const auto& [body, pose] : s.objects) {
    world->SetBodyPose(
        body, pose.first,
        Eigen::Quaterniond(Eigen::AngleAxisd(pose.second, Eigen::Vector3d::UnitZ())));
  }
  world->SetArmPositions(s.arm_start);
  world->SetBasePose(s.robot_start);

  RealizedScenario out;
  out.randomized = s.randomize.any();
  out.robot_start = s.robot_start;
  out.light_scale = s.light_scale;
  out.slip_long = s.slip_long >= 0 ? s.slip_long : world->config().base_slip_long;
  out.slip_yaw = s.slip_yaw >= 0 ? s.slip_yaw : world->config().base_slip_yaw;

  // One stream, drawn in a fixed order: target, start pose (redrawn until valid),
  // lighting, slip. Stream id 1 keeps it apart from the image noise and frame drops,
  // which are seeded from the same --seed with other ids (camera_faults.h).
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), 1u};
  std::mt19937_64 rng(seq);
  auto draw = [&rng](const Range& r) { return r.lo + (r.hi - r.lo) * Uniform01(rng()); };
  const RandomizeSpec& r = s.randomize;
  if (!r.targets.empty()) {
    const size_t k =
        std::min(r.targets.size() - 1, static_cast<size_t>(Uniform01(rng()) * r.targets.size()));
    out.target = r.targets[k];
    // The printed mark frame has z into the label, so its outward normal is -z.
    const Transform world_T_mark = world->world_T_mark_cm(out.target);
    const Eigen::Vector3d mark_m = world_T_mark.translation() / 100.0;
    const Eigen::Vector3d normal = -world_T_mark.linear().col(2);
    if (std::hypot(normal.x(), normal.y()) < 0.1) {
      throw CliError("randomize.target '" + out.target +
                     "': its mark faces up or down; a bearing is undefined");
    }
    const double normal_yaw = std::atan2(normal.y(), normal.x());
    bool found = false;
    for (out.draws = 1; out.draws <= kMaxDraws; ++out.draws) {
      out.distance_m = draw(r.distance_m);
      out.bearing_deg = draw(r.bearing_deg);
      out.heading_deg = draw(r.heading_deg);
      const double phi = normal_yaw + out.bearing_deg * kDeg;
      BasePose2d pose;
      pose.x_m = mark_m.x() + out.distance_m * std::cos(phi);
      pose.y_m = mark_m.y() + out.distance_m * std::sin(phi);
      // Facing the mark squarely is yaw = phi + pi; heading turns away from that.
      pose.yaw_rad = WrapAngle(phi + M_PI + out.heading_deg * kDeg);
      world->SetBasePose(pose);  // runs mj_forward: contacts and poses are current
      if (RobotIsFree(world) && MarkInView(world, out.target, mark_m, pose) &&
          CanTurnInPlace(world, pose)) {
        out.robot_start = pose;
        found = true;
        break;
      }
    }
    if (!found) {
      throw CliError("randomize: no start " + Fmt(r.distance_m.lo) + " to " + Fmt(r.distance_m.hi) +
                     " m from the mark of '" + out.target +
                     "' that is collision-free, sees the mark and lets the base turn in place in " +
                     std::to_string(kMaxDraws) + " draws; widen the ranges or move the object");
    }
  }
  if (r.lighting_scale.set) out.light_scale = draw(r.lighting_scale);
  if (r.slip_longitudinal.set) out.slip_long = draw(r.slip_longitudinal);
  if (r.slip_yaw.set) out.slip_yaw = draw(r.slip_yaw);

  world->SetBasePose(out.robot_start);
  world->SetLightScale(out.light_scale);
  world->SetBaseSlip(out.slip_long, out.slip_yaw);
  world->Forward();
  return out;
}

}  // namespace vsgrasp::sim
