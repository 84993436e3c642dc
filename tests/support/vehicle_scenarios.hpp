#pragma once
// Vehicles of any size on maps of any density, judged by the generator's truth: fractal
// terrain with holes sampled as a DTM or a scan, start/goal pairs on gentle ground, and a
// check of every path (no footprint over a hole, no pose steeper than the vehicle's limits).
// Shared by the library's tests and the command-line ones.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "muons/planner.hpp"
#include "muons/random.hpp"
#include "muons/synthetic_terrain.hpp"
#include "muons/vehicle_profile.hpp"

namespace muons::test {

struct Hole {
  double x, y, r;
};

// Roll and pitch of the plane fitted to the true surface under a footprint (0.1 m samples).
inline std::pair<double, double> true_attitude(const synthetic::Heightfield& h, double x, double y, double yaw, double length,
                                        double width) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (double u = -length / 2; u <= length / 2 + 1e-9; u += 0.1)
    for (double v = -width / 2; v <= width / 2 + 1e-9; v += 0.1) {
      const Eigen::Vector3d row(u, v, 1);
      a += row * row.transpose();
      b += row * h(x + c * u - s * v, y + s * u + c * v);
    }
  const Eigen::Vector3d p = a.ldlt().solve(b);  // z = p0 u + p1 v + p2 in the vehicle frame
  return {std::atan(p.y()), std::atan(p.x())};  // roll: left side up; pitch: nose down is positive
}

struct Scenario {
  std::shared_ptr<const TerrainMap> map;
  synthetic::Heightfield truth;
  std::vector<Hole> holes;
  double half;  // the map spans [-half, half]^2
};

inline bool in_hole(const std::vector<Hole>& holes, double x, double y, double margin = 0) {
  for (const Hole& h : holes)
    if (std::hypot(x - h.x, y - h.y) < h.r + margin) return true;
  return false;
}

// Start/goal pairs `distance` apart whose surroundings the truth says are gentle (under 8 deg
// over a 6 m disc, away from holes): the ground any vehicle should plan from.
inline std::vector<std::pair<PlanEndpoint, PlanEndpoint>> gentle_pairs(const Scenario& s, int n, double distance,
                                                                uint64_t seed) {
  Rng rng(seed);
  const auto gentle = [&](double x, double y) {
    if (std::abs(x) > s.half - 8 || std::abs(y) > s.half - 8 || in_hole(s.holes, x, y, 6)) return false;
    for (double yaw : {0.0, M_PI / 2}) {
      const auto [roll, pitch] = true_attitude(s.truth, x, y, yaw, 6, 6);
      if (std::abs(roll) > 8 * M_PI / 180 || std::abs(pitch) > 8 * M_PI / 180) return false;
    }
    return true;
  };
  std::vector<std::pair<PlanEndpoint, PlanEndpoint>> out;
  for (int tries = 0; static_cast<int>(out.size()) < n && tries < 20000; ++tries) {
    const double x = rng.uniform(-s.half, s.half), y = rng.uniform(-s.half, s.half), a = rng.uniform(0, 2 * M_PI);
    const double gx = x + distance * std::cos(a), gy = y + distance * std::sin(a);
    if (gentle(x, y) && gentle(gx, gy)) out.push_back({{x, y}, {gx, gy}});
  }
  return out;
}

// How a test plans one pair: the waypoints of a successful plan, or nullopt (and why, printed).
using PlanPair = std::function<std::optional<std::vector<Pose>>(const PlanEndpoint& start, const PlanEndpoint& goal,
                                                               uint64_t seed)>;

// Plans every pair with `planner` (which plans for `v` and nothing else); returns how many
// succeeded, and checks each path against the truth. `hole_margin`: how far a footprint's
// corner may overhang a hole unseen (TA's coverage grid has cells of two point spacings).
inline int plan_and_check(const Scenario& s, const VehicleModel& v, const PlanPair& planner, int pairs, double distance,
                          double tolerance, double hole_margin) {
  const auto missions = gentle_pairs(s, pairs, distance, 11);
  EXPECT_EQ(static_cast<int>(missions.size()), pairs);
  int planned = 0;
  for (std::size_t i = 0; i < missions.size(); ++i) {
    const std::optional<std::vector<Pose>> path = planner(missions[i].first, missions[i].second, i);
    if (!path) continue;
    ++planned;
    EXPECT_GE(path->size(), 2u) << "mission " << i << ": a plan without its waypoints";
    for (std::size_t k = 0; k < path->size(); ++k) {
      const Pose& p = (*path)[k];
      const double c = std::cos(p.yaw), sn = std::sin(p.yaw);
      for (double du : {-v.length / 2, 0.0, v.length / 2})
        for (double dv : {-v.width / 2, 0.0, v.width / 2})
          EXPECT_FALSE(in_hole(s.holes, p.x + c * du - sn * dv, p.y + sn * du + c * dv, -hole_margin))
              << "mission " << i << " waypoint " << k << " over a hole at " << p.x << "," << p.y;
      const auto [roll, pitch] = true_attitude(s.truth, p.x, p.y, p.yaw, v.length, v.width);
      const auto where = [&] {
        return "mission " + std::to_string(i) + " waypoint " + std::to_string(k) + " at " + std::to_string(p.x) + ", " +
               std::to_string(p.y) + " (TA: roll " + std::to_string(p.roll) + ", pitch " + std::to_string(p.pitch) + ")";
      };
      EXPECT_LT(std::abs(roll), v.roll_limit + tolerance) << where();
      EXPECT_GT(pitch, v.pitch_min - tolerance) << where();
      EXPECT_LT(pitch, v.pitch_max + tolerance) << where();
    }
  }
  return planned;
}

// The pairs planned in process, as a library caller would: the profile applied, PS3.
inline PlanPair in_process(const std::shared_ptr<const TerrainMap>& map, const VehicleProfile& profile) {
  return [map, profile](const PlanEndpoint& start, const PlanEndpoint& goal, uint64_t seed) -> std::optional<std::vector<Pose>> {
    PlanRequest req;
    profile.apply_to(req);
    req.params = *find_parameter_set("PS3");
    req.seed = seed;
    req.start = start;
    req.goal = goal;
    const PlanResult res = plan(map, req);
    if (res.outcome == PlanOutcome::Success) return res.waypoints;
    std::printf("  mission %llu: %s %s\n", static_cast<unsigned long long>(seed), plan_outcome_name(res.outcome),
                res.message.c_str());
    return std::nullopt;
  };
}

// The rover on a DTM of `post` m posts: fractal terrain of 6 m relief over 160 x 160 m, four
// holes (no posts inside them). Seed 21 is the tests' terrain and holes; any other seed draws
// its own (the train terrains TA's sparse-map choices were made on: vehicle_screen.cpp).
// Returns the scenario and the posts.
inline PointList rover_dtm(Scenario& s, double post, uint64_t seed = 21) {
  s.half = 80;
  synthetic::RoughTerrainOptions o;
  o.size = 2 * s.half;
  o.relief = 6;
  o.seed = seed;
  s.truth = synthetic::rough_terrain_height(o);
  if (seed == 21) {
    s.holes = {{20, 10, 5}, {-30, -25, 6}, {-10, 40, 4}, {45, -35, 5}};
  } else {
    Rng rng(seed * 7 + 1);
    s.holes.clear();
    for (int h = 0; h < 4; ++h) s.holes.push_back({rng.uniform(-60, 60), rng.uniform(-60, 60), rng.uniform(4, 6)});
  }
  PointList posts;
  for (const auto& p : synthetic::sample_heightfield(-s.half, -s.half, s.half, s.half, post, s.truth, 1, 0.0))
    if (!in_hole(s.holes, p.x(), p.y())) posts.push_back(p);
  return posts;
}

// The rover's profile as a file holds it.
inline constexpr const char* kRoverProfileJson = R"({"name": "rover", "description": "3.0 x 2.7 m planetary rover",
      "vehicle": {"length": 3.0, "width": 2.7, "roughness_limit": 0.5, "roll_limit": 0.35, "pitch_min": -0.35,
                  "pitch_max": 0.35, "body_height": 1.5, "patch_band": 2.0},
      "planner": {"refine_evaluations": 0}})";
inline VehicleProfile rover() { return parse_vehicle_profile(kRoverProfileJson, "rover.json"); }

// A terrestrial scan: 2 cm posts near the scanner at the origin, sparser with distance (as a
// scanner's beams spread), on gentle ground with rocks, 28 x 28 m. Returns the points.
inline PointList terrestrial_scan(Scenario& s) {
  s.half = 14;
  synthetic::RoughTerrainOptions o;
  o.size = 2 * s.half;
  o.relief = 1.5;
  o.mounds = 2;
  o.seed = 5;
  s.truth = synthetic::rough_terrain_height(o);
  Rng keep(3);
  PointList pts;
  for (const auto& p : synthetic::sample_heightfield(-s.half, -s.half, s.half, s.half, 0.02, s.truth, 2)) {
    const double r = std::hypot(p.x(), p.y());
    const double share = 1.0 / ((1 + r / 2) * (1 + r / 2));  // spacing 2 cm x (1 + r / 2 m)
    if (keep.uniform(0, 1) < share) pts.push_back(p);
  }
  return pts;
}

// A 0.5 x 0.4 m robot's profile as a file holds it.
inline constexpr const char* kSmallRobotProfileJson = R"({"name": "small",
      "vehicle": {"length": 0.5, "width": 0.4, "roughness_limit": 0.08, "body_height": 0.3, "patch_band": 0.4},
      "planner": {"refine_evaluations": 0}})";
inline VehicleProfile small_robot() { return parse_vehicle_profile(kSmallRobotProfileJson, "small.json"); }

}  // namespace muons::test
