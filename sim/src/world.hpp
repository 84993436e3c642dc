#pragma once
// A simulation world: a terrain (preset or spec), its lidar point-cloud map and its
// missions, all derived deterministically from the spec and seeds. The map is cached on
// disk, keyed by everything it depends on, since scanning takes seconds.
#include <memory>
#include <string>
#include <vector>

#include "fractal_terrain.hpp"
#include "missions.hpp"
#include "muons/terrain_map.hpp"
#include "virtual_lidar.hpp"

namespace muons::sim {

struct WorldSpec {
  TerrainSpec terrain;
  LidarMapOptions lidar;
  MissionOptions missions;
};

// A named preset world: terrain T1/T2/T3, optionally resized (size 0 keeps 100 m); missions
// of the paper's 35 m unless `distance` is given, seeded from the terrain.
WorldSpec world_preset(const std::string& terrain, double size = 0, double distance = 0);

struct World {
  WorldSpec spec;
  Heightmap terrain;
  std::vector<Mission> missions;
  std::string map_path;  // the lidar map, binary PCD
  std::string map_key;   // a name for the map that changes with everything it depends on
  // The lidar map as the planner sees it (ingested here too): missions are drawn so both ends
  // pass TA on it, and failed drives are explained with it.
  std::shared_ptr<const TerrainMap> map;
  // The lidar map as a heightmap on the terrain's grid, for dry runs of plans (dry_run.hpp).
  std::shared_ptr<const Heightmap> map_ground;
};

// Generates the terrain, the map unless it is cached under cache_dir, and the missions: the
// paper's DEM-class rules, and both ends passing TA (the start facing the goal) on the lidar
// map under both vehicle profiles (the paper's limits and the measured Husky's), as the paper
// picks feasible missions.
// `progress` (may be null) gets one line per long step.
World make_world(const WorldSpec& spec, const std::string& cache_dir, void (*progress)(const std::string&) = nullptr);

}  // namespace muons::sim
