#include "world.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "capability.hpp"
#include "muons/hash.hpp"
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
  // Feasible for every profile a study compares: the paper's limits and the measured Husky's.
  const TerrainAssessor paper(w.map, VehicleModel{}), measured(w.map, measured_vehicle(cached_capability(cache_dir)));
  w.missions = random_missions(w.terrain, spec.missions, [&](const Mission& m) {
    const double yaw = std::atan2(m.gy - m.sy, m.gx - m.sx);
    for (const TerrainAssessor* ta : {&paper, &measured})
      if (!ta->assess(m.sx, m.sy, yaw).traversable || !ta->assess(m.gx, m.gy, yaw).traversable) return false;
    return true;
  });
  return w;
}

}  // namespace muons::sim
