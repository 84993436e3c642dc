#pragma once
// One trial as the paper runs it: the map uploaded to muons-server (once), a plan requested
// for a mission, and the plan driven by the simulated Husky with pure pursuit. The sim talks
// to the planner only through the service's gRPC API, as fleet software would.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "drive.hpp"
#include "muons/parameters.hpp"
#include "muons/vehicle_model.hpp"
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
  };
  // Plans mission m as `request` says (preset or values, seed, budget, mode, tolerance).
  // Throws std::runtime_error with the status on an RPC error.
  Plan plan(const std::string& map_id, const Mission& m, const TrialRequest& request);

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
  double refine_time_s = 0;         // the plan request's (refinement after the three phases)
  double w_turn = 0;                // the plan request's (the refinement's turn cost)
  std::optional<VehicleModel> vehicle;  // limits for the plan request; default: the planner's (paper)
  DriveOptions drive;
};

struct TrialRecord {
  std::string terrain;
  int mission = 0;
  double sx = 0, sy = 0, gx = 0, gy = 0, distance = 0;
  std::string preset;  // "straight-line" for the baseline
  PlannerParameters params;
  uint64_t seed = 0;
  std::string plan_outcome;  // "SUCCESS", "NO_PATH", ... ("-" for the baseline)
  double pt_ms = 0;          // planning time reported by the server
  double planned_length = 0;
  std::string outcome;         // success, plan_failed, rolled_over, stuck, timed_out, left_map
  std::string failure_reason;  // empty on success
  double tpl = 0;              // traversed path length (m)
  double excess = 0;           // delta x = TPL - straight-line distance
  double drive_time_s = 0;     // simulated
  double plan_wall_ms = 0, drive_wall_ms = 0;
  std::vector<Eigen::Vector3d> planned, trajectory;
  double max_cross_track = 0;  // m: the driven trajectory's largest distance from the planned path
  // Why a drive failed, in numbers: where it ended, what TA says of the map there (the
  // vehicle's heading, its level), how far it was from the planned path, and whether it was
  // still inside the planned corridor (cross-track <= half the footprint width).
  struct Forensics {
    bool set = false;
    double x = 0, y = 0;
    std::string ta_reason;
    double roll = 0, pitch = 0, roughness = 0;
    double cross_track = 0;
    bool in_corridor = false;
  } failure;
};

TrialRecord run_trial(PlanningClient& client, const World& world, const std::string& map_id, int mission,
                      const TrialRequest& request);
// JSON, with the planned path and the trajectory when keep_paths.
std::string trial_json(const TrialRecord& r, bool keep_paths);

}  // namespace muons::sim
