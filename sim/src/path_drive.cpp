#include "path_drive.hpp"

#include <cmath>
#include <cstdio>
#include <optional>

#include "drive.hpp"
#include "dry_run.hpp"
#include "muons/error.hpp"

namespace muons::sim {

void validate_speed_scale(double scale) {
  if (!(scale >= 0.5 && scale <= 2)) throw InputError("--speed-scale", "must be in [0.5, 2]");
}

int drive_paths(const World& world, const std::vector<NamedPath>& paths, const PathDriveOptions& o) {
  if (o.on_map && !world.map_ground) throw InputError("--on-map", "the world has no lidar map");
  if (o.sharpen > 0 && !o.on_map) throw InputError("--dry-run-sharpen", "needs --on-map (it sharpens the map's heightmap)");
  if (o.fill != HoleFill::Mean && !o.on_map)
    throw InputError("--dry-run-hole-fill", "needs --on-map (it fills the map's heightmap)");
  validate_recoveries(o.recoveries, "--drive-recoveries");
  std::optional<DryRunGrounds> map_grounds;
  if (o.on_map) map_grounds.emplace(*world.map_ground, *world.map, o.fill, o.sharpen);
  const Heightmap& ground = map_grounds ? map_grounds->last() : world.terrain;
  DriveOptions options;  // a trial's
  options.recovery.attempts = o.recoveries;
  validate_speed_scale(o.speed_scale);
  options.pursuit.speed *= o.speed_scale;
  int reached = 0, driven = 0;
  for (const NamedPath& p : paths) {
    std::vector<Eigen::Vector2d> xy;
    for (const Pose& w : p.waypoints) xy.emplace_back(w.x, w.y);
    if (xy.size() < 2) {
      std::printf(o.json ? "{\"key\": \"%s\", \"outcome\": null}\n" : "%s: fewer than two waypoints, not driven\n",
                  json_escape(p.name).c_str());
      continue;
    }
    ++driven;
    const DriveResult r = drive_plan(ground, HuskyParams{}, xy, options);
    if (r.outcome == DriveOutcome::Success) ++reached;
    const HuskyState& s = r.final_state;
    // least_progress_m: what dry_run's min_progress is compared with (null: under 3 s).
    char least[32] = "null";
    if (std::isfinite(r.least_progress)) std::snprintf(least, sizeof least, "%.4f", r.least_progress);
    if (o.json) {
      std::printf("{\"key\": \"%s\", \"outcome\": \"%s\", \"tpl_m\": %.4f, \"drive_time_s\": %.2f, \"end\": [%.3f, %.3f], "
                  "\"least_progress_m\": %s, \"recoveries\": %d",
                  json_escape(p.name).c_str(), drive_outcome_name(r.outcome), r.traversed, r.time_s, s.x, s.y, least,
                  r.recoveries);
      if (o.trajectory) {
        std::printf(", \"trajectory\": [");
        for (std::size_t k = 0; k < r.trajectory.size(); ++k)
          std::printf("%s[%.3f, %.3f, %.3f]", k ? ", " : "", r.trajectory[k].x(), r.trajectory[k].y(), r.trajectory[k].z());
        std::printf("]");
      }
      std::printf("}\n");
    } else
      std::printf("%s: %s, TPL %.2f m in %.1f s simulated, ending at (%.2f, %.2f), %d stall recoveries\n",
                  p.name.c_str(), drive_outcome_name(r.outcome), r.traversed, r.time_s, s.x, s.y, r.recoveries);
  }
  std::fprintf(stderr, "muons-sim: %d of %d paths reached their goal on %s\n", reached, driven,
               o.on_map ? "the lidar map's heightmap" : "the terrain");
  return reached == driven ? 0 : 1;
}

}  // namespace muons::sim
