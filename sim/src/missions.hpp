#pragma once
// Random navigation tasks as the paper selects them: start and goal a fixed Euclidean
// distance apart, the start on low-roughness terrain, the goal on low or semi, both inside
// the map with a margin; spread over the map (no two starts, and no two goals, closer than
// min_separation); and, in make_world, joined on the ground truth (ground_truth_routes.hpp).
// Seeded, so a terrain's missions are a reproducible set.
#include <cstdint>
#include <functional>
#include <vector>

#include "fractal_terrain.hpp"

namespace muons::sim {

struct Mission {
  int index = 0;  // 1-based within its terrain
  double sx = 0, sy = 0, gx = 0, gy = 0;
  double reference_length = 0;  // the ground truth's shortest drivable way (0: not joined)
  double distance() const { return std::hypot(gx - sx, gy - sy); }
};

struct MissionOptions {
  int count = 5;
  double distance = 35.0;      // m between start and goal
  double margin = 5.0;         // m from the map's edge
  double clear_radius = 0.25;   // the class must hold within this radius (about the vehicle's half-length)
  double min_separation = 10;  // m between any two starts and between any two goals
  uint64_t seed = 1;
  ClassThresholds classes;
};

// How the candidates drawn fared (the generator says how many it refused, and why).
struct MissionDraw {
  std::vector<Mission> missions;
  long candidates = 0;   // drawn in all
  long off_map = 0;      // the goal fell outside the margin
  long class_refused = 0;  // start not low or goal not low/semi
  long too_close = 0;    // within min_separation of an earlier start or goal
  long refused = 0;      // refused by `accept` (in make_world: not joined on the ground truth)
};

// Throws InputError when the options are bad or the map has no room for them (saying what
// was refused). `accept`, when given, must also hold for a mission to be kept (e.g. the ground
// truth joins its ends); it sees the mission with the index it would get and may fill in its
// reference_length.
// InputError naming the option unless missions so asked can be drawn on h at all (the count,
// and a distance that fits inside the map with its margin).
void validate_mission_options(const Heightmap& h, const MissionOptions& options);

MissionDraw random_missions(const Heightmap& h, const MissionOptions& options,
                            const std::function<bool(Mission&)>& accept = {});

// Share of the map's 10 m blocks holding a mission's start or goal, among the blocks with
// ground a start may stand on (a measure of how much of the terrain the missions sample).
double mission_coverage(const Heightmap& h, const std::vector<Mission>& missions, const ClassThresholds& classes,
                        double block = 10);

// Whether every DEM cell within `radius` of (x, y) has a class in [Low, worst].
bool area_is(const Heightmap& h, const std::vector<TerrainClass>& cls, double x, double y, double radius,
             TerrainClass worst);

}  // namespace muons::sim
