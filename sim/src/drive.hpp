#pragma once
// Driving a path with the simulated Husky and pure pursuit, and judging the outcome as the
// paper's trials do: success within the goal tolerance, or rolled over, stuck, timed out,
// or off the map.
#include <Eigen/Core>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "husky.hpp"
#include "pure_pursuit.hpp"

namespace muons::sim {

// ShortOfGoal: the path ends short of a goal given apart from it (DriveOptions::goal) and the
// Husky reached its end, not the goal.
enum class DriveOutcome { Success, RolledOver, Stuck, TimedOut, LeftMap, ShortOfGoal };
const char* drive_outcome_name(DriveOutcome o);

struct DriveOptions {
  double goal_tolerance = 1.0;  // m from the goal
  // Where success is judged: the mission's goal when a plan ends short of it (a goal
  // tolerance); unset: the path's last point. With a goal beyond the path, the drive goes on
  // to the path's very end (within end_reached) before it ends short of the goal.
  std::optional<Eigen::Vector2d> goal;
  double end_reached = 0.25;    // m
  double stuck_seconds = 10;    // no progress of stuck_distance in this long: stuck
  double stuck_distance = 0.25; // m
  double timeout_factor = 3.0;  // time limit = max(min_timeout, factor x path length / speed)
  double min_timeout = 30;      // s
  double rollover_angle = 1.0;  // rad of roll or pitch (57 deg): rolled over
  double record_period = 0.1;   // s between trajectory samples
  double progress_window = 3;   // s over which DriveResult::least_progress is measured (<= stuck_seconds)
  PursuitParams pursuit;
  // A stall (stuck_seconds without stuck_distance) ends the drive as stuck unless a recovery
  // is left: then the Husky backs straight up `backup` m at `speed` and tracks the path again,
  // as a navigation stack's back-up recovery would. Only when a backup itself stalls, or no
  // recovery is left, is the drive stuck. 0 recoveries: the paper's trial.
  struct StallRecovery {
    int attempts = 0;
    double backup = 1.0;  // m
    double speed = 0.5;   // m/s, reversing
    static constexpr int kMaxAttempts = 10;
  } recovery;
};

// InputError naming `field` unless n is in [0, StallRecovery::kMaxAttempts].
void validate_recoveries(int n, const std::string& field);

struct DriveResult {
  DriveOutcome outcome = DriveOutcome::TimedOut;
  double time_s = 0;
  double traversed = 0;  // 3D length of the driven trajectory (TPL), m
  std::vector<Eigen::Vector3d> trajectory;  // base_link every record_period
  // The least xy distance covered in any progress_window s of the drive (infinity when it
  // lasted less): how near it came to stalling, since a stall is judged over stuck_seconds.
  double least_progress = std::numeric_limits<double>::infinity();
  int recoveries = 0;  // stalls backed out of (DriveOptions::recovery)
  HuskyState final_state;
};

// Something the drive does every `every` m the Husky covers (xy): a live trial scans there and
// plans again. A path `call` returns replaces the one driven, from where the Husky is; none
// keeps it.
struct DriveHook {
  double every = 0;  // m; 0: never called
  std::function<std::optional<std::vector<Eigen::Vector2d>>(const HuskyState&)> call;
};

// Drives `path` (xy, start to goal) from the Husky's current pose.
DriveResult drive_path(Husky& husky, const Heightmap& terrain, const std::vector<Eigen::Vector2d>& path,
                       const DriveOptions& options = {}, const DriveHook& hook = {});

}  // namespace muons::sim
