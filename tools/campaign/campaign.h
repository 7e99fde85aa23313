#pragma once

// The campaign's logic without processes (vsgrasp-campaign is the shell that
// runs the episodes): per-trial seeds and draws, the per-trial scenario, the
// reading of an episode's output into a trial record, and the summary
// statistics. Everything here is deterministic and tested without running an
// episode (tests/tools/campaign_test.cc).

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace vsgrasp::campaign {

// ---------------------------------------------------------------------------
// Seeds and draws

/// The episode seed of trial `trial_index` (0-based) in the campaign seeded
/// `campaign_seed`:
///   z = campaign_seed + (trial_index + 1) * 0x9E3779B97F4A7C15   (mod 2^64)
///   seed = SplitMix64Mix(z) >> 33                                 (31 bits)
/// where SplitMix64Mix is the finalizer of Steele, Lea & Flood's SplitMix64
/// (z ^= z >> 30; z *= 0xBF58476D1CE4E5B9; z ^= z >> 27; z *= 0x94D049BB133111EB;
/// z ^= z >> 31). 31 bits, so every tool's --seed parser takes it exactly.
/// The same (campaign_seed, trial_index) always gives the same trial, whatever
/// the number of trials or the configuration.
uint64_t TrialSeed(uint64_t campaign_seed, int trial_index);

/// A marked object of the home scene (simulator/models/home.xml): its payload
/// id (name + serial, what the task asks for) and its MuJoCo body (what a
/// scenario's randomize.target names).
struct SceneObject {
  std::string id;    // "Wb1"
  std::string body;  // "bottle"
};

/// Every marked object of the home scene: cup Rc1, bottle Wb1, box Cb1, book Sb1
/// (the test checks this table against home.xml's mark payloads).
const std::vector<SceneObject>& HomeSceneObjects();

/// The object whose body is `body`, or nullopt.
std::optional<SceneObject> ObjectOfBody(const std::string& body);

/// What the campaign itself draws for a trial. The start pose (distance,
/// bearing, heading), lighting and track slip are drawn by the simulator's
/// scenario randomization from the trial's seed (simulator/scenario.cc: it
/// redraws until the start is collision-free and sees the mark); the campaign
/// draws what the simulator does not know about.
struct DrawSpec {
  std::vector<SceneObject> objects;    // drawn uniformly
  double depth_guess_scale_min = 0.7;  // Z* times this, uniform in [min, max]
  double depth_guess_scale_max = 1.3;
};

struct TrialDraw {
  int trial_index = 0;
  uint64_t episode_seed = 0;
  SceneObject object;
  double depth_guess_scale = 1.0;
};

/// Trial `trial_index`'s draw: episode_seed = TrialSeed(...), then from a
/// std::mt19937_64 seeded by std::seed_seq{seed low 32 bits, seed high 32
/// bits, 0x63616d70 ("camp")} (a stream of its own, apart from the
/// simulator's, which seeds seed_seq with the seed alone), in this order:
/// the object (k = floor(u * n), u = top 53 bits / 2^53), then the depth
/// guess scale (min + u * (max - min)). Throws std::invalid_argument for an
/// empty object list or an empty/inverted scale range.
TrialDraw DrawTrial(uint64_t campaign_seed, int trial_index, const DrawSpec& spec);

/// The objects a base scenario lets the campaign draw: the bodies in its
/// randomize.target (a name or a list), or, when it names none, the home
/// scene's objects without the book (its payload asks an "above" grasp the
/// controller rejects by design). Throws std::invalid_argument for a scenario
/// that fixes the start (robot_start) or names a body that is not a marked
/// object of the home scene.
std::vector<SceneObject> ObjectsOfScenario(const nlohmann::json& base_scenario);

/// The scenario one trial runs: the base with randomize.target set to the
/// drawn object's body alone (the other randomize ranges kept; an absent
/// randomize section is created, which means the simulator's default ranges).
nlohmann::json TrialScenario(const nlohmann::json& base_scenario, const SceneObject& object);

// ---------------------------------------------------------------------------
// Variants: a controller configuration run in one way

/// How an episode runs: "plain" (the simulator in lockstep with the
/// controller, as fast as it goes: vsgrasp-episode's default), "realtime" (the
/// same on the wall clock) or "hil" (on the wall clock with vsgrasp-arm-driver
/// and vsgrasp-base-driver between the simulator and the controller).
const std::vector<std::string>& EpisodeModes();

/// A configuration and the mode it runs in. Its label names it in the trial
/// records, the summary and the trial folders: the configuration alone for
/// "plain" ("default"), else configuration "+" mode ("default+hil").
struct Variant {
  std::string config = "default";
  std::string mode = "plain";
  std::string Label() const;
  /// vsgrasp-episode's flags for the mode: none, --realtime or --hil.
  std::vector<std::string> EpisodeFlags() const;
};

/// The variant a label names. Throws std::invalid_argument for an unknown
/// mode after "+".
Variant VariantOfLabel(const std::string& label);

// ---------------------------------------------------------------------------
// Episode output

/// How the episode process ended.
struct ProcessOutcome {
  std::string stdout_text;
  int exit_code = -1;   // exit status, or -1 when killed by a signal
  int term_signal = 0;  // the signal that ended it, 0 when it exited
  bool wall_timeout = false;
  double wall_timeout_s = 0;
  bool spawn_failed = false;
  std::string spawn_error;
};

/// The episode verdict of one trial in vsgrasp-episode's format (seven keys,
/// tools/episode/episode_main.cc, plus the episode's extras when it printed
/// them), and why the trial failed as a process when it did. A verdict is accepted when the last
/// non-empty line of stdout is a JSON object whose seven keys have the documented types and the
/// exit status agrees with it (0 success; 1 or 3 failure). Otherwise (no
/// output, garbage, a crash, a wall-clock timeout, a contradiction) the
/// verdict is a failure with phase_reached "UNKNOWN" and the reason, never an
/// exception.
struct EpisodeVerdict {
  nlohmann::json episode;
  std::optional<std::string> process_failure;
};
EpisodeVerdict ReadEpisodeOutput(const ProcessOutcome& outcome);

/// Checks the verdict's seven keys and their types; returns the first problem.
std::optional<std::string> CheckEpisodeJson(const nlohmann::json& j);

// ---------------------------------------------------------------------------
// Trial records (one JSON line each in trials.jsonl)

struct TrialRecord {
  int trial = 0;
  std::string config = "default";
  uint64_t campaign_seed = 0;
  TrialDraw draw;
  nlohmann::json episode;  // the verdict (its seven keys + extras)
  std::optional<std::string> process_failure;
  double wall_s = 0;
  std::string trial_dir;  // where its files are

  // Read from `episode` (derived, not stored separately).
  bool Success() const;
  std::string PhaseReached() const;
  std::optional<std::string> Reason() const;
  std::optional<double> CamErrorCm() const;
  std::optional<double> CamErrorDeg() const;
  std::optional<double> TimeToGraspS() const;
  std::optional<double> TimeS() const;
  /// A value the simulator's randomization drew ("distance_m", "bearing_deg",
  /// "heading_deg", "lighting_scale"), from episode.randomized.
  std::optional<double> Drawn(const std::string& key) const;
};

nlohmann::json TrialToJson(const TrialRecord& record);
/// Throws std::invalid_argument naming the problem.
TrialRecord TrialFromJson(const nlohmann::json& j);

/// Reads trials.jsonl; a line that does not parse (an interrupted write) is
/// skipped and counted in `*bad_lines`.
std::vector<TrialRecord> ReadTrialsJsonl(const std::string& path, int* bad_lines);

// ---------------------------------------------------------------------------
// Summary

/// The q-quantile (q in [0, 1]) of `values` by linear interpolation between
/// order statistics (position q * (n - 1), numpy's default "linear");
/// nullopt for no values.
std::optional<double> Quantile(std::vector<double> values, double q);

struct Spread {
  int n = 0;
  std::optional<double> p50, p90, max;
};
Spread SpreadOf(const std::vector<double>& values);

struct ConfigSummary {
  std::string config;
  int trials = 0;
  int successes = 0;
  double success_rate = 0;  // successes / trials (0 for no trials)
  /// Failures by phase_reached, and within each by reason (exact text) and by
  /// kind (ReasonKind: the reason with its numbers masked).
  std::map<std::string, std::map<std::string, int>> failures;
  std::map<std::string, std::map<std::string, int>> failure_kinds;
  Spread cam_error_cm, cam_error_deg;  // over trials where the grasp started
  Spread time_to_grasp_s;              // over trials where the object was held
  Spread success_time_s;               // episode sim time of the successes
  Spread wall_s;                       // wall time per trial
};

/// A reason with every number masked as "#" ("gripper closed to 0.3 cm without
/// an object" -> "gripper closed to # cm without an object"), so failures that
/// differ only in a measured figure count together.
std::string ReasonKind(const std::string& reason);

/// Summarizes the records of one configuration (others are ignored).
ConfigSummary Summarize(const std::vector<TrialRecord>& records, const std::string& config);

/// Side by side on the same trials (trial indices run under both).
struct PairedSummary {
  std::string a, b;
  int trials = 0, both = 0, only_a = 0, only_b = 0, neither = 0;
  /// |a - b| of the camera error at the grasp, over the trials where both
  /// started the grasp: how closely the two agree trial by trial.
  Spread cam_error_delta_cm, cam_error_delta_deg;
};
PairedSummary Pair(const std::vector<TrialRecord>& records, const std::string& a,
                   const std::string& b);

nlohmann::json SpreadToJson(const Spread& s);
nlohmann::json ConfigSummaryToJson(const ConfigSummary& s);

/// The summary JSON: {"campaign_seed", "trials", "configs": {NAME: summary},
/// "paired": {...} (when two configurations ran), ...}.
nlohmann::json SummaryJson(uint64_t campaign_seed, int trials_requested,
                           const std::vector<std::string>& configs,
                           const std::vector<TrialRecord>& records);

/// The human table: one row per trial, then a totals row per configuration.
std::string FormatTable(const std::vector<TrialRecord>& records,
                        const std::vector<std::string>& configs);

}  // namespace vsgrasp::campaign
