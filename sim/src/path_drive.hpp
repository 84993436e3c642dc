#pragma once
// Driving given paths with the simulated Husky, without a server: a plan from muons-plan, a
// campaign's paths file, a path drawn by hand. On the terrain itself (the trial's drive) or
// on the dry runs' heightmap of the lidar map (what the robot knows of the ground).
#include <vector>

#include "dry_run.hpp"
#include "muons/plan_json.hpp"
#include "world.hpp"

namespace muons::sim {

// Drives every path (xy only; muons::read_paths_json reads them) from its first waypoint as
// a trial does, prints one line per path (JSON lines with `json`, each with the driven
// trajectory too with `trajectory`) and returns 0 when all reach their goal, 1 otherwise.
// With `on_map` the ground is the dry runs' heightmap of the map, its shadows filled as `fill`
// says, and with sharpen > 0 that heightmap sharpened (dry_run.hpp).
int drive_paths(const World& world, const std::vector<NamedPath>& paths, bool on_map, bool json,
                bool trajectory = false, double sharpen = 0, HoleFill fill = HoleFill::Mean);

}  // namespace muons::sim
