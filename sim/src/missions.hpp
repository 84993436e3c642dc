#pragma once
// Random navigation tasks as the paper selects them: start and goal a fixed Euclidean
// distance apart, the start on low-roughness terrain, the goal on low or semi, both inside
// the map with a margin. Seeded, so the paper's 15 missions (5 per terrain) are a
// reproducible set.
#include <cstdint>
#include <functional>
#include <vector>

#include "fractal_terrain.hpp"

namespace muons::sim {

struct Mission {
  int index = 0;  // 1-based within its terrain
  double sx = 0, sy = 0, gx = 0, gy = 0;
  double distance() const { return std::hypot(gx - sx, gy - sy); }
};

struct MissionOptions {
  int count = 5;
  double distance = 35.0;      // m between start and goal
  double margin = 5.0;         // m from the map's edge
  double clear_radius = 0.5;   // the class must hold within this radius (about the vehicle's half-length)
  uint64_t seed = 1;
  ClassThresholds classes;
  // make_world: missions 1..this must also have a path (the planned missions); further ones
  // (a baseline's calibration missions) need only their ends to pass TA.
  int with_path = 5;
};

// Throws InputError when the options are bad or the map has no room for them. `accept`, when
// given, must also hold for a mission to be kept (e.g. both ends pass TA on the lidar map);
// it sees the mission with the index it would get.
std::vector<Mission> random_missions(const Heightmap& h, const MissionOptions& options,
                                     const std::function<bool(const Mission&)>& accept = {});

// Whether every DEM cell within `radius` of (x, y) has a class in [Low, worst].
bool area_is(const Heightmap& h, const std::vector<TerrainClass>& cls, double x, double y, double radius,
             TerrainClass worst);

}  // namespace muons::sim
