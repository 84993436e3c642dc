#pragma once
// One trial as the paper runs it: the map uploaded to muons-server (once), a plan requested
// for a mission, and the plan driven by the simulated Husky with pure pursuit. The sim talks
// to the planner only through the service's gRPC API, as fleet software would.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "drive.hpp"
#include "dry_run.hpp"
#include "muons/keep_out.hpp"
#include "muons/parameters.hpp"
#include "muons/vehicle_model.hpp"
#include "muons/vehicle_profile.hpp"
#include "world.hpp"

namespace muons::sim {

struct TrialRequest;

class PlanningClient {
 public:
  PlanningClient(const std::string& address, std::string token = "");
  ~PlanningClient();
  // The id of the world's map on the server, uploading it if no map has its key as name.
  std::string ensure_map(const World& world);

  struct Plan {
    std::string outcome, message;  // outcome as the proto enum name without its prefix, e.g. "SUCCESS"
    std::vector<Eigen::Vector3d> waypoints;
    double planning_ms = 0, length = 0, wall_ms = 0;
    PlannerParameters params;
    bool start_forgiven = false;  // the start failed TA and allow_untraversable_start let it pass
    bool at_capability = false;   // no path within the vehicle's limits: planned at its capability
    // TA along the path on the map (PlanResponse.path_terrain), when the plan has one.
    std::optional<double> mean_ta_cost, max_ta_cost;
    std::optional<VehicleModel> vehicle;  // the vehicle it was judged for (PlanResponse.vehicle)
    bool cautious = false;  // the trial asked it for TrialRequest::dry_run_cautious_vehicle
  };
  // Uploads the world's map under `name` and returns its id (ensure_map's upload; a live
  // trial's own copy).
  std::string upload_map(const World& world, const std::string& name);
  struct Update {
    uint64_t version = 0;  // the map's version the update made
    uint64_t added = 0;    // points the scan added
    double wall_ms = 0;    // until the server answered (stored and plannable)
  };
  // Adds `scan`, seen from `sensor`, to map `map_id` as one new version (UpdateMap; the beams
  // clear what they passed through). Throws std::runtime_error with the status on an RPC error.
  Update update_map(const std::string& map_id, const PointList& scan, const Eigen::Vector3d& sensor);
  // Whether every pose along `path` (every kPathCheckStep m, heading along it) passes TA on map
  // `map_id` for the vehicle `request` plans for (AssessTerrain).
  bool path_passes(const std::string& map_id, const std::vector<Eigen::Vector2d>& path, const TrialRequest& request);
  static constexpr double kPathCheckStep = 0.25;  // m
  // Deletes map `map_id` and all its versions (DeleteMap).
  void delete_map(const std::string& map_id);
  // Plans mission m as `request` says (preset or values, seed, budget, mode, tolerance).
  // Throws std::runtime_error with the status on an RPC error.
  Plan plan(const std::string& map_id, const Mission& m, const TrialRequest& request);
  // Stores a vehicle profile on the server (PutVehicleProfile), for requests to name it.
  void put_profile(const VehicleProfile& profile);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct TrialRequest {
  std::string preset = "PS3";
  std::optional<PlannerParameters> values;  // instead of the preset
  uint64_t seed = 0;
  bool straight_line = false;  // the baseline: drive the straight segment, no planning
  bool paper_mode = false;
  double time_budget_s = 0;
  double goal_tolerance_m = 0;  // the plan request's goal tolerance
  bool partial_extensions = false;  // the plan request's (Bi-RRT keeps blocked extensions' beginnings)
  int birrt_max_iterations = 0;     // the plan request's (0: the planner's default)
  std::optional<int> birrt_focus_iterations;  // the plan request's (unset: the profile's)
  double refine_time_s = 0;         // the plan request's (refinement after the three phases)
  int64_t refine_evaluations = 0;   // the plan request's (the refinement's work bound)
  double w_turn = 0;                // the plan request's (the refinement's turn cost)
  double w_terrain = 0;             // the plan request's (the refinement's terrain cost)
  bool allow_untraversable_start = false;  // the plan request's (the vehicle stands at the start)
  // With server_profile: the request turns the profile's second search at the vehicle's
  // capability off (the plan as before that search existed).
  bool no_capability_search = false;
  std::optional<VehicleModel> vehicle;  // limits for the plan request; default: the planner's (paper)
  // Non-empty: the request names this server profile and carries only the options above that
  // are set (non-zero or true), no vehicle: what a client without options gets.
  std::string server_profile;
  // With server_profile: VehicleLimits fields set in the request ("roll_limit", 0.4), the
  // rest the profile's.
  std::vector<std::pair<std::string, double>> vehicle_fields;
  // InputError naming `name` with VehicleModel::validate's problem unless a vehicle with
  // `field` = value (the rest the paper's) is valid: a vehicle field given on its own (a
  // campaign field, a flag) keeps the vehicle's bounds in one place.
  static void validate_vehicle_field(double VehicleModel::*field, double value, const std::string& name);
  // Dry runs (dry_run.hpp): 0 drives the first plan as it comes (the paper's trial). N >= 1
  // dry-runs each plan on the map first and asks for up to N plans (seeds seed, seed + 1, ...)
  // until one passes; if none does, the one that passed most dry runs is driven.
  int dry_run_plans = 0;
  static constexpr int kMaxDryRunPlans = 20;
  // InputError naming `field` unless n is in [0, kMaxDryRunPlans].
  static void validate_dry_run_plans(int n, const std::string& field);
  // InputError naming `field` if an option of the dry runs is set (`used`) where
  // `dry_run_plans` (named `plans_field`) asks for none.
  static void require_dry_runs(bool used, int dry_run_plans, const std::string& field, const std::string& plans_field);
  double dry_run_weak_friction = kDefaultWeakFriction;  // the dry runs' weaker twin (dry_run_vehicles)
  static constexpr double kDefaultWeakFriction = 0.8;
  // InputError naming `field` unless f is 0 (the default) or in (0, 1].
  static void validate_weak_friction(double f, const std::string& field);
  // The dry runs also drive the nominal Husky from starts this far (m) to either side of the
  // plan's first segment (empty: none): a plan whose drive turns on a centimetre is refused.
  std::vector<double> dry_run_start_offsets;
  static constexpr double kMaxStartOffset = 0.5;
  // InputError naming `field` unless every offset is in (0, kMaxStartOffset] m.
  static void validate_start_offsets(const std::vector<double>& offsets, const std::string& field);
  // A dry run also fails where the drive covers less than this (m) in some
  // drive.progress_window s (dry_run's min_progress; 0: only a stall fails it).
  double dry_run_min_progress = 0;
  // InputError naming `field` unless m is in [0, the tracker's speed x the window).
  void validate_min_progress(double m, const std::string& field) const;
  // With amount > 0 a plan that passes its dry runs drives them all again on the map's
  // heightmap sharpened by this amount (dry_run.hpp's sharpened; 1: the map's blur undone to
  // first order), since the map is smoother than the ground; 0: the plain heightmap only.
  double dry_run_sharpen = 0;
  static constexpr double kMaxSharpen = 2;
  // InputError naming `field` unless s is in [0, kMaxSharpen].
  static void validate_sharpen(double s, const std::string& field);
  // With radius > 0 each failed dry run adds a keep-out zone of that radius (m) where its
  // vehicle stopped or tipped, and the trial's next plans keep out of every zone so far
  // (another seed alone often crosses the same spot again). None within the radius and the
  // Husky's half-diagonal of the start or the goal: a plan could not leave or reach them.
  double dry_run_keep_out = 0;
  static constexpr double kMaxKeepOut = 5;
  // InputError naming `field` unless r is in [0, kMaxKeepOut].
  static void validate_keep_out(double r, const std::string& field);
  std::vector<KeepOutZone> keep_out;  // the plan request's (the map's frame)
  // Every dry-run drive is made, none skipped after a failure (dry_run_every_drive), so that
  // plans which all fail somewhere are ranked by how many drives they pass, not by the first.
  bool dry_run_every_drive = false;
  // Set: each plan after one whose dry runs failed is asked first for this vehicle (its
  // roll, pitch, roughness and clearance limits; no second search at the capability), a
  // cautious plan that keeps off the marginal ground another seed would cross again; where it
  // finds none, the request's own vehicle is asked in the same slot. Campaigns and the CLI set
  // it to the measured Husky at dry_run_cautious_margin (measured_vehicle).
  std::optional<VehicleModel> dry_run_cautious_vehicle;
  // How the dry runs' heightmap of the map fills lidar shadows (dry_run.hpp's HoleFill; Mean:
  // the world's map_ground; Lowest: rebuilt per trial, and sharpened from that).
  HoleFill dry_run_hole_fill = HoleFill::Mean;
  // InputError naming `field` unless m is 0 (off) or in (0, 1].
  static void validate_cautious_margin(double m, const std::string& field);
  // Live mapping (0: off): the plan is driven while the Husky maps. Every live_scan_every m
  // it covers, its lidar (the map's model, kLiveScanHeight above the ground) scans the
  // terrain and the scan goes to the trial's own copy of the map on the server as an update
  // (UpdateMap, with the sensor origin). Where the rest of the path driven no longer passes
  // TA on that version, the Husky plans again on it, from kLiveSpliceAhead m ahead on the path
  // (kept up to there: the planner knows no heading); a plan that succeeds and does not turn
  // back there replaces the rest. The simulation waits for the update and the plan. The copy
  // is deleted when the trial ends.
  double live_scan_every = 0;
  static constexpr double kMinLiveScanEvery = 1, kMaxLiveScanEvery = 1000;  // m
  static constexpr double kLiveScanHeight = 0.7;  // m: a lidar on the Husky's top plate
  static constexpr double kLiveSpliceAhead = 2;   // m: a live plan starts this far ahead on the path driven
  // InputError naming `field` unless m is 0 or in [kMinLiveScanEvery, kMaxLiveScanEvery].
  static void validate_live_scan_every(double m, const std::string& field);
  // How many drives a plan's dry runs make: the vehicles', then two per start offset, on the
  // heightmap and (with dry_run_sharpen) again on the sharpened one.
  int dry_runs() const;
  DriveOptions drive;
};

struct TrialRecord {
  std::string terrain;  // the class: T1, T2, T3
  uint64_t terrain_seed = 0;  // its realization
  std::string map_checksum;   // of the lidar map the plan was made on
  int mission = 0;
  double sx = 0, sy = 0, gx = 0, gy = 0, distance = 0;
  double reference_length = 0;  // the ground truth's shortest drivable way (m)
  std::string preset;  // "straight-line" for the baseline
  PlannerParameters params;
  uint64_t seed = 0;
  std::string plan_outcome;  // "SUCCESS", "NO_PATH", ... ("-" for the baseline)
  double pt_ms = 0;          // planning time reported by the server (with dry runs: of all the trial's plans)
  double planned_length = 0;
  std::string outcome;         // success, plan_failed, rolled_over, stuck, timed_out, left_map
  std::string failure_reason;  // empty on success
  double tpl = 0;              // traversed path length (m)
  double excess = 0;           // delta x = TPL - straight-line distance
  double excess_over_reference = 0;  // TPL - the reference path's length
  double drive_time_s = 0;     // simulated
  double plan_wall_ms = 0, drive_wall_ms = 0;  // of all the trial's plans, and of the drive
  int plans = 0;          // plan requests made (1 without dry runs; 0 for the baseline)
  int driven_plan = 0;    // which of them was driven (1-based; its seed is seed + driven_plan - 1)
  bool driven_cautious = false;  // it was asked for the cautious vehicle (dry_run_cautious_vehicle)
  int recoveries = 0;     // stalls the judged drive backed out of (DriveOptions::recovery)
  int dry_runs_passed = -1;  // dry runs the driven plan passed (-1: none asked for)
  double dry_run_wall_ms = 0;
  // The start failed TA on the map and the plan left it anyway (allow_untraversable_start):
  // without that option the trial would have ended START_UNTRAVERSABLE.
  bool start_forgiven = false;
  // The plan's first search, within the vehicle's limits, ended NO_PATH and this one is the
  // second, at the profile's capability (PlanResponse.at_capability).
  bool at_capability = false;
  // The planned path's TA on the map (mean and largest TA cost of its samples): how near the
  // limits the driven plan runs. Unset for the straight line and failed plans.
  std::optional<double> planned_mean_ta_cost, planned_max_ta_cost;
  // Live mapping (TrialRequest::live_scan_every): the scans sent as map updates, the plans
  // made on them (where the rest of the path failed TA on the new version) and how many of
  // those replaced it, the copy's last version, and the updates' wall time in all (ms). Their
  // plans count in pt_ms and plan_wall_ms too.
  int live_updates = 0, live_replans = 0, live_replans_driven = 0;
  uint64_t live_map_version = 0;
  double live_update_ms = 0;
  std::vector<Eigen::Vector3d> planned, trajectory;
  double max_cross_track = 0;  // m: the driven trajectory's largest distance from the planned path
  // Why a drive failed, in numbers: where it ended, what TA says of the map there (for the
  // vehicle the plan was judged for, at its heading and level), how far it was from the
  // planned path, and whether it was still inside the planned corridor (cross-track <= half
  // the footprint width).
  struct Forensics {
    bool set = false;
    double x = 0, y = 0;
    std::string ta_reason;
    double roll = 0, pitch = 0, roughness = 0;
    double cross_track = 0;
    bool in_corridor = false;
  } failure;
};

// The plan a trial drives. Without dry runs (dry_run_plans 0) the first plan, as the paper's
// trial. Otherwise plans k = 0, 1, ... up to dry_run_plans are asked for (plan_k(k)) and
// dry-run (dry_run(path) returns how many of `dry_runs` vehicles drove it) until one passes
// all; if none does, the first that passed most. Plans that fail are skipped; `driven` is
// empty only when every plan failed, and `first_failed` then says why.
struct PlanChoice {
  std::optional<PlanningClient::Plan> driven, first_failed;
  std::vector<Eigen::Vector2d> path;  // the driven plan's waypoints in xy
  int plans = 0, driven_plan = 0, dry_runs_passed = -1;
  double pt_ms = 0, wall_ms = 0, dry_run_wall_ms = 0;
};
PlanChoice choose_plan(int dry_run_plans, int dry_runs, const std::function<PlanningClient::Plan(int k)>& plan_k,
                       const std::function<int(const std::vector<Eigen::Vector2d>&)>& dry_run);

// `attempt` asked for `cautious`'s roll, pitch, roughness and clearance limits (the rest of
// its vehicle as it was: the server profile's, or its own) and without the second search at
// the capability, which would loosen them again (TrialRequest::dry_run_cautious_vehicle).
TrialRequest cautious_request(TrialRequest attempt, const VehicleModel& cautious);
// A plan slot after a failed dry run: ask(true), the cautious request, marked `cautious`;
// where it finds no path, ask(false), the slot's own request, with both asks' times.
PlanningClient::Plan cautious_first(const std::function<PlanningClient::Plan(bool cautious)>& ask);

// The keep-out zone a failed dry run adds where its vehicle stopped (`radius`,
// TrialRequest::dry_run_keep_out; 0: none), none within the radius and the Husky's
// half-diagonal of the mission's start or goal.
std::optional<KeepOutZone> dry_run_keep_out_zone(const Eigen::Vector2d& stopped, const Mission& m, double radius);

TrialRecord run_trial(PlanningClient& client, const World& world, const std::string& map_id, int mission,
                      const TrialRequest& request);
// JSON, with the planned path and the trajectory when keep_paths.
std::string trial_json(const TrialRecord& r, bool keep_paths);

}  // namespace muons::sim
