#include "world.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cache_file.hpp"
#include "capability.hpp"
#include "dry_run.hpp"
#include "muons/hash.hpp"
#include "muons/planner.hpp"
#include "muons/point_cloud_io.hpp"
#include "muons/terrain_assessor.hpp"

namespace muons::sim {
namespace {

// Everything the map depends on, as text.
std::string describe(const WorldSpec& w) {
  std::ostringstream o;
  o.precision(17);
  const TerrainSpec& t = w.terrain;
  o << "v1 " << t.size << " " << t.resolution << " " << t.seed << " " << t.mask_sharpness;
  for (const WmLayer& l : t.layers)
    o << " [" << l.D << " " << l.G << " " << l.L << " " << l.gamma << " " << l.M << " " << l.min_wavelength << " " << l.masked << "]";
  const LidarModel& L = w.lidar.lidar;
  o << " lidar " << L.beams << " " << L.vertical_fov_deg << " " << L.columns << " " << L.max_range << " " << L.min_range << " "
    << L.mount_height << " " << w.lidar.sweep.line_spacing << " " << w.lidar.sweep.scan_spacing << " " << w.lidar.sweep.margin
    << " " << w.lidar.voxel;
  return o.str();
}

}  // namespace

WorldSpec world_preset(const std::string& terrain, double size, double distance) {
  WorldSpec w;
  w.terrain = terrain_preset(terrain);
  if (size > 0) w.terrain.size = size;
  w.missions.seed = w.terrain.seed;
  if (distance > 0) w.missions.distance = distance;
  return w;
}

World make_world(const WorldSpec& spec, const std::string& cache_dir, void (*progress)(const std::string&)) {
  World w;
  w.spec = spec;
  w.terrain = generate_terrain(spec.terrain);
  char key[32];
  std::snprintf(key, sizeof key, "%016llx", static_cast<unsigned long long>(fnv1a64(describe(spec))));
  w.map_key = (spec.terrain.name.empty() ? std::string("terrain") : spec.terrain.name) + "-" + key;
  std::filesystem::create_directories(cache_dir);
  w.map_path = cache_dir + "/" + w.map_key + ".pcd";
  if (!std::filesystem::exists(w.map_path)) {
    if (progress) progress("scanning " + w.map_key + " with the virtual lidar...");
    LidarMapStats st;
    const PointList pts = scan_terrain(w.terrain, spec.lidar, &st);
    save_point_cloud(w.map_path, pts);  // written to a temporary file and renamed
    if (progress) {
      char line[200];
      std::snprintf(line, sizeof line, "map %s: %zu scans, %zu rays, %zu hits, %zu points after the voxel filter, %.1f s",
                    w.map_key.c_str(), st.scans, st.rays, st.hits, st.points, st.ms / 1000);
      progress(line);
    }
  }
  w.map = TerrainMap::build(load_point_cloud(w.map_path).points);
  w.map_ground = std::make_shared<const Heightmap>(map_heightmap(*w.map, w.terrain));
  // Missions are kept in the cache too (finding a path for each takes a while), keyed by the
  // map, the mission options and the measured profile they were checked with.
  const VehicleModel measured_limits = measured_vehicle(cached_capability(cache_dir));
  std::ostringstream mkey;
  mkey.precision(17);
  const MissionOptions& mo = spec.missions;
  mkey << "missions v2 " << w.map_key << " " << mo.count << " " << mo.distance << " " << mo.margin << " " << mo.clear_radius
       << " " << mo.seed << " " << mo.with_path << " " << mo.classes.low_max << " " << mo.classes.semi_max << " " << mo.classes.baseline << " " << measured_limits.roughness_limit << " "
       << measured_limits.ground_clearance << " " << measured_limits.roll_limit << " " << measured_limits.pitch_min << " "
       << measured_limits.pitch_max;
  std::snprintf(key, sizeof key, "%016llx", static_cast<unsigned long long>(fnv1a64(mkey.str())));
  const std::string missions_path = cache_dir + "/" + w.map_key + "-missions-" + key + ".txt";
  if (std::ifstream in(missions_path); in) {
    Mission m;
    while (in >> m.index >> m.sx >> m.sy >> m.gx >> m.gy) w.missions.push_back(m);
    if (static_cast<int>(w.missions.size()) == mo.count) return w;
    w.missions.clear();  // torn or stale: draw again
  }
  if (progress) progress("drawing " + std::to_string(mo.count) + " feasible missions on " + w.map_key + "...");
  // Feasible as the paper's missions are meant to be: both ends pass TA on the lidar map under
  // both profiles (the start facing the goal), and (missions 1..with_path, the planned ones)
  // a path exists for the measured profile
  // (stricter than the paper's in every limit), found by PS3 (seed 0) within 5,000 Bi-RRT
  // iterations: an iteration cap, not a time budget, so the missions are the same everywhere.
  const TerrainAssessor paper(w.map, VehicleModel{}), measured(w.map, measured_limits);
  w.missions = random_missions(w.terrain, mo, [&](const Mission& m) {
    const double yaw = std::atan2(m.gy - m.sy, m.gx - m.sx);
    for (const TerrainAssessor* ta : {&paper, &measured})
      if (!ta->assess(m.sx, m.sy, yaw).traversable || !ta->assess(m.gx, m.gy, yaw).traversable) return false;
    if (m.index > mo.with_path) return true;
    PlanRequest req;
    req.start = {m.sx, m.sy};
    req.goal = {m.gx, m.gy};
    req.params = *find_parameter_set("PS3");
    req.vehicle = measured_limits;
    req.options.birrt_max_iterations = 5000;
    return plan(w.map, req).outcome == PlanOutcome::Success;
  });
  std::ostringstream out;
  out.precision(17);
  for (const Mission& m : w.missions) out << m.index << " " << m.sx << " " << m.sy << " " << m.gx << " " << m.gy << "\n";
  write_cache_file(missions_path, out.str());
  return w;
}

}  // namespace muons::sim
