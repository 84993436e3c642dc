#pragma once
// A simulation world: a terrain (preset or spec), its lidar point-cloud map and its
// missions, all derived deterministically from the spec and seeds. The map is cached on
// disk, keyed by everything it depends on, since scanning takes seconds.
#include <cstdint>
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

// A named preset world: terrain T1/T2/T3 in realization `terrain_seed` (0: the preset's own
// surface), optionally resized (size 0 keeps 100 m); missions of the paper's 35 m unless
// `distance` is given, seeded from the terrain, at least a tenth of the side apart (10 m on 100 m).
WorldSpec world_preset(const std::string& terrain, double size = 0, double distance = 0, uint64_t terrain_seed = 0);

struct World {
  WorldSpec spec;
  Heightmap terrain;
  std::vector<Mission> missions;
  std::string map_path;  // the lidar map, binary PCD
  std::string map_key;   // a name for the map that changes with everything it depends on
  std::string map_checksum;  // FNV-1a 64 of the map's points, hex: equal on every machine
  std::string label;     // "T1", "T1s4": the terrain and its realization
  MissionDraw draw;      // how the missions were drawn: the candidates refused, and why (its missions moved out)
  // The lidar map as the planner sees it (ingested here too): missions are drawn so both ends
  // pass TA on it, and failed drives are explained with it.
  std::shared_ptr<const TerrainMap> map;
  // The lidar map as a heightmap on the terrain's grid, for dry runs of plans (dry_run.hpp).
  std::shared_ptr<const Heightmap> map_ground;
};

// Generates the terrain, the map unless it is cached under cache_dir, and the missions: the
// paper's DEM-class rules, spread (MissionOptions::min_separation), and joined on the ground
// truth for the measured Husky (ground_truth_routes.hpp), never on the map or the planner.
// `progress` (may be null) gets one line per long step.
// FNV-1a 64 over the points' float bits (little-endian), as 16 hex digits.
std::string map_checksum(const PointList& points);

// What a world is made with: the map alone (`muons-sim map`) or the missions alone (a
// straight-line baseline plans nothing, so it needs no map: map_path, map and map_ground stay
// empty).
struct WorldParts {
  bool map = true, missions = true;
};
World make_world(const WorldSpec& spec, const std::string& cache_dir, void (*progress)(const std::string&) = nullptr,
                 WorldParts parts = {});

}  // namespace muons::sim
