#pragma once
// Whether the simulator's own terrain joins two places for a vehicle, and how long the way is:
// the judge of which missions exist, independent of the lidar map and of the planner's TA.
//
// Ground truth: the heightmap itself. A pose (x, y, yaw) is drivable when a plane fitted to the
// DEM cells under the footprint has roll and pitch inside the vehicle's limits and no cell
// under it is rougher than its roughness limit, roughness being the paper's definition (the
// largest step between cells within `roughness_radius`, measured along their local plane's
// normal) computed on the DEM. Ways: a lattice of `lattice` m with 16 headings (moves to the
// 16 nearest lattice directions, turns on the spot between neighbouring headings), every pose
// on a move, at most `lattice` / 2 apart, drivable. The shortest way is the mission's
// reference path; its length is at most a few per cent above the true drivable shortest.
#include <cstdint>
#include <optional>
#include <vector>

#include "heightmap.hpp"
#include "muons/vehicle_model.hpp"

namespace muons::sim {

struct GroundTruthOptions {
  double lattice = 0.5;           // m between lattice nodes
  double roughness_radius = 0.25; // m, as TA's default neighbourhood
  double turn_cost = 0.05;        // m charged per turn step, so equal-length ways prefer fewer turns
};

class GroundTruthRoutes {
 public:
  // Evaluates every lattice pose and move once (in parallel; the result does not depend on the
  // thread count). Throws InputError naming the field on bad options.
  GroundTruthRoutes(const Heightmap& h, const VehicleModel& vehicle, const GroundTruthOptions& options = {});

  bool pose_drivable(double x, double y, double yaw) const;

  // Length of the shortest drivable way from (sx, sy) to (gx, gy), from the lattice node
  // nearest the start in any heading to the node nearest the goal in any heading, plus the
  // two short links to the exact ends; none when the terrain does not join them or the
  // vehicle cannot stand at the exact start or goal in any of the 16 headings.
  std::optional<double> shortest_length(double sx, double sy, double gx, double gy) const;

  // Share of the lattice's poses that are drivable (a terrain statistic).
  double drivable_share() const;

 private:
  struct Move {
    int di, dj;
    double yaw, length;
  };
  int node(double x, double y) const;  // nearest lattice node, or -1 off the lattice
  const Heightmap& h_;
  VehicleModel vehicle_;
  GroundTruthOptions options_;
  std::vector<float> roughness_;  // per DEM cell
  std::vector<Move> moves_;       // one per heading
  int nx_ = 0, ny_ = 0;           // lattice nodes
  std::vector<uint8_t> pose_ok_, move_ok_;  // per state (node * 16 + heading)
  // Weakly connected components of the drivable states: a goal outside the start's component
  // is refused at once (most refused candidates), without searching the start's whole reach.
  std::vector<uint32_t> component_;
};

}  // namespace muons::sim
