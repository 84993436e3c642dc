#pragma once
// Monte-Carlo campaigns: a campaign file (JSON, the muons.sim.v1.Campaign message) expanded
// into trials, each with a deterministic seed derived from (terrain, mission, parameter set,
// repetition); run in parallel, resumable, shardable across machines, with one CSV row per
// trial appended atomically.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "dry_run.hpp"
#include "muons/parameters.hpp"
#include "world.hpp"

namespace muons::sim {

struct CampaignSet {
  std::string name;
  std::string preset;          // empty for explicit or sampled values
  PlannerParameters values;
  bool straight_line = false;  // the baseline
};

struct CampaignTrial {
  std::string key;  // "T1/M3/PS3/r7", "T1s4/M3/PS3/r7" on terrain seed 4: unique, stable
  std::string terrain;
  uint64_t terrain_seed = 0;
  int mission = 0;
  int set = 0;  // index into CampaignPlan::sets
  int repetition = 0;
  uint64_t seed = 0;
};

struct CampaignPlan {
  std::string name, server;
  double terrain_size = 100, mission_distance = 35, time_budget_s = 0, goal_tolerance_m = 0;
  std::string vehicle_profile = "paper";  // or "measured"
  double measured_margin = 0.8;  // the measured profile's margin on the measured figures
  bool rough_climb = false;      // the measured profile with TA's rough-climb criterion
  bool partial_extensions = false;
  int birrt_max_iterations = 0;  // 0: the planner's default
  std::optional<int> birrt_focus_iterations;  // unset: the profile's
  double tracking_margin_m = 0;  // added to the profile's vehicle (0: none)
  double drift_margin_m = 0;     // likewise
  double ta_cost_limit = 0;      // likewise (with server_profile: an override of its field)
  double slide_per_roll = 0;     // likewise
  bool allow_untraversable_start = false;  // plan requests' (the vehicle stands at the start)
  bool no_capability_search = false;       // plan requests' (no second search at the capability)
  double refine_time_s = 0;      // plan requests refine this long after the three phases
  int64_t refine_evaluations = 0;  // ... or for this many TA evaluations (the same rows anywhere)
  double w_turn = 0;             // the refinement's turn cost
  double w_terrain = 0;          // the refinement's terrain cost
  int dry_run_plans = 0;         // dry runs before each drive: up to this many plans (0: none)
  double dry_run_weak_friction = 0;  // the weaker twin's friction (0: dry_run.hpp's default)
  std::vector<double> dry_run_start_offsets;  // the dry runs' starts beside the plan's (m)
  double dry_run_min_progress = 0;  // m a dry run must cover in every 3 s (0: only a stall fails it)
  double dry_run_sharpen = 0;    // dry runs again on the heightmap sharpened this much (0: not)
  double dry_run_keep_out = 0;   // radius of the keep-out zone a failed dry run adds (0: none)
  bool dry_run_every_drive = false;  // dry runs do not stop at the first failed drive
  double dry_run_cautious_margin = 0;  // replans after a failed dry run: the measured Husky at this margin (0: off)
  HoleFill dry_run_hole_fill = HoleFill::Mean;  // how the dry runs' heightmap fills lidar shadows
  double live_scan_every = 0;    // m between a planned trial's live scans and plans (0: none)
  int drive_recoveries = 0;      // stall recoveries per judged drive (drive.hpp; 0: the paper's trial)
  std::string server_profile;    // plan requests name this server profile and carry only what is set
  int missions_per_terrain = 5;
  int sets_per_mission = 0;      // 0: every set on every mission
  double mission_separation_m = 0;  // 0: the world's default (a tenth of the side, at most 10 m)
  uint64_t mission_seed = 0;     // 0: derived from each terrain's seed
  std::string split;             // "train", "test" or empty
  std::vector<double> terrain_g_scales;  // multiply the layers' G: one for all, or one per layer (calibration)
  double terrain_mask_sharpness = 0;     // the roughness mask's steepness (0: the presets'; calibration)
  double terrain_mask_offset = 0;        // the roughness mask's offset (SDs; > 0: more patches; calibration)
  double terrain_mask_scale = 0;         // the roughness mask's wavelengths (share; 0: the presets'; calibration)
  std::vector<std::string> terrains;
  std::vector<uint64_t> terrain_seeds = {0};
  std::vector<CampaignSet> sets;
  std::vector<CampaignTrial> trials;  // in a fixed order
};

// Parses and validates a campaign file; throws InputError naming the field.
CampaignPlan load_campaign(const std::string& path);
CampaignPlan parse_campaign(const std::string& json, const std::string& source);

// The world a campaign runs terrain t's realization `terrain_seed` on: the preset with the
// campaign's size, mission length, number and spread of missions and calibration scales.
WorldSpec campaign_world(const CampaignPlan& plan, const std::string& t, uint64_t terrain_seed);

// Parameter sets drawn from the paper's distributions: r_exp^bi-rrt ~ U[0.03, 3];
// k, r_exp^rrt* ~ N(0.1, 0.1) > 0; alpha ~ N(0.25, 0.25) in (0, 1]; N_max ~ U[5, 100];
// delta_max ~ U[0.01, 1] and delta_min ~ U[0.001, 0.1] with delta_min <= delta_max.
std::vector<PlannerParameters> sample_parameter_sets(int count, uint64_t seed);

// One process runs its trials one after the other (DART and ODE keep per-process state
// that is not safe to share between threads); `muons-sim campaign --jobs N` runs N such
// processes, each taking the shard's next trial when it is free. Each appends its rows to
// the same results file.
struct CampaignRun {
  std::string results = "results.csv";
  std::string server;  // overrides the campaign's
  std::string cache_dir = "muons-sim-cache";
  std::string token;
  int shard = 0, shards = 1;  // runs trials with index % shards == shard
  bool progress = true;
  bool worker = false;  // one of several processes appending to the same file
  // With several workers: the TrialClaims counter through which they take this shard's
  // trials one at a time (empty: this process runs all of them, in order).
  std::string claims;
};

// Makes the worlds' maps (cached) and uploads them, so that parallel workers find them ready.
void prepare_campaign(const CampaignPlan& plan, const CampaignRun& run);

struct CampaignSummary {
  std::size_t in_shard = 0, already_done = 0, ran = 0, succeeded = 0;
  double seconds = 0;
};

CampaignSummary run_campaign(const CampaignPlan& plan, const CampaignRun& run);

// The results file: its header, and a merge of shard files into one (rows by key, each once).
const std::string& results_header();
// What a results file holds so far, the planned trials and the straight line apart (their SRs
// are the study's two figures): for progress lines. Missing file: all zero.
struct ResultsTally {
  std::size_t rows = 0, planned = 0, planned_ok = 0, straight = 0, straight_ok = 0;
  // "SR 0.950 of 150 planned, straight line 0.731 of 26"
  std::string line() const;
};
ResultsTally tally_results(const std::string& path);
void merge_results(const std::vector<std::string>& inputs, const std::string& output);

}  // namespace muons::sim
