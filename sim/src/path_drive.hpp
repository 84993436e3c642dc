#pragma once
// Driving given paths with the simulated Husky, without a server: a plan from muons-plan, a
// campaign's paths file, a path drawn by hand. On the terrain itself (the trial's drive) or
// on the dry runs' heightmap of the lidar map (what the robot knows of the ground).
#include <vector>

#include "dry_run.hpp"
#include "muons/plan_json.hpp"
#include "world.hpp"

namespace muons::sim {

struct PathDriveOptions {
  bool json = false;        // JSON lines instead of a summary per path
  bool trajectory = false;  // with json: each line holds the driven trajectory too
  // On the dry runs' heightmap of the map instead of the terrain: its shadows filled as `fill`
  // says, and with sharpen > 0 that heightmap sharpened (dry_run.hpp's DryRunGrounds).
  bool on_map = false;
  double sharpen = 0;
  HoleFill fill = HoleFill::Mean;
  int recoveries = 0;  // stall recoveries per drive (DriveOptions::recovery)
  // The tracker's speed (and so its yaw rates) times this: how sure a drive's outcome is,
  // since a drive over rough ground is chaotic and 1 % faster is another draw.
  double speed_scale = 1;
};

// InputError naming --speed-scale unless scale is in [0.5, 2].
void validate_speed_scale(double scale);

// Drives every path (xy only; muons::read_paths_json reads them) from its first waypoint as
// a trial does, prints one line per path and returns 0 when all reach their goal, 1
// otherwise. InputError for options that need on_map without it.
int drive_paths(const World& world, const std::vector<NamedPath>& paths, const PathDriveOptions& options);

}  // namespace muons::sim
