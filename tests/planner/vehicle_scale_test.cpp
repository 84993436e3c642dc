// One TA for any vehicle and map: a 3.0 x 2.7 m rover profile, named and nothing else, plans
// on a regular 0.5 m DTM grid of fractal terrain with holes, and a 0.5 m robot on a terrestrial-scan-like map
// (2 cm near the scanner, ten times sparser at the edge). The generator's truth checks every
// path: no footprint over a hole, no pose steeper than the vehicle's limits.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <Eigen/Dense>

#include "muons/planner.hpp"
#include "muons/random.hpp"
#include "muons/vehicle_profile.hpp"
#include "test_maps.hpp"

namespace muons {
namespace {

struct Hole {
  double x, y, r;
};

// Roll and pitch of the plane fitted to the true surface under a footprint (0.1 m samples).
std::pair<double, double> true_attitude(const synthetic::Heightfield& h, double x, double y, double yaw, double length,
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

bool in_hole(const std::vector<Hole>& holes, double x, double y, double margin = 0) {
  for (const Hole& h : holes)
    if (std::hypot(x - h.x, y - h.y) < h.r + margin) return true;
  return false;
}

// Start/goal pairs `distance` apart whose surroundings the truth says are gentle (under 8 deg
// over a 6 m disc, away from holes): the ground any vehicle should plan from.
std::vector<std::pair<PlanEndpoint, PlanEndpoint>> gentle_pairs(const Scenario& s, int n, double distance,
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

// Plans every pair with `profile` and nothing else; returns how many succeeded, and checks
// each path against the truth. `hole_margin`: how far a footprint's corner may overhang a hole
// unseen (TA's coverage grid has cells of two point spacings).
int plan_and_check(const Scenario& s, const VehicleProfile& profile, int pairs, double distance, double tolerance,
                   double hole_margin) {
  const auto missions = gentle_pairs(s, pairs, distance, 11);
  EXPECT_EQ(static_cast<int>(missions.size()), pairs);
  const VehicleModel& v = profile.vehicle;
  int planned = 0;
  for (std::size_t i = 0; i < missions.size(); ++i) {
    PlanRequest req;
    profile.apply_to(req);
    req.params = *find_parameter_set("PS3");
    req.seed = i;
    req.start = missions[i].first;
    req.goal = missions[i].second;
    const PlanResult res = plan(s.map, req);
    if (res.outcome != PlanOutcome::Success) {
      std::printf("  mission %zu: %s %s\n", i, plan_outcome_name(res.outcome), res.message.c_str());
      continue;
    }
    ++planned;
    for (std::size_t k = 0; k < res.waypoints.size(); ++k) {
      const Pose& p = res.waypoints[k];
      const double c = std::cos(p.yaw), sn = std::sin(p.yaw);
      for (double du : {-v.length / 2, 0.0, v.length / 2})
        for (double dv : {-v.width / 2, 0.0, v.width / 2})
          EXPECT_FALSE(in_hole(s.holes, p.x + c * du - sn * dv, p.y + sn * du + c * dv, -hole_margin))
              << "mission " << i << " waypoint " << k << " over a hole at " << p.x << "," << p.y;
      const auto [roll, pitch] = true_attitude(s.truth, p.x, p.y, p.yaw, v.length, v.width);
      EXPECT_LT(std::abs(roll), v.roll_limit + tolerance) << "mission " << i << " waypoint " << k;
      EXPECT_GT(pitch, v.pitch_min - tolerance) << "mission " << i << " waypoint " << k;
      EXPECT_LT(pitch, v.pitch_max + tolerance) << "mission " << i << " waypoint " << k;
    }
  }
  return planned;
}

VehicleProfile rover() {
  return parse_vehicle_profile(R"({"name": "rover", "description": "3.0 x 2.7 m planetary rover",
      "vehicle": {"length": 3.0, "width": 2.7, "roughness_limit": 0.5, "roll_limit": 0.35, "pitch_min": -0.35,
                  "pitch_max": 0.35, "body_height": 1.5, "patch_band": 2.0},
      "planner": {"refine_evaluations": 0}})", "rover.json");
}

class RoverOnDtm : public ::testing::TestWithParam<double> {};

TEST_P(RoverOnDtm, PlansNinetyPercentOfGentlePairsAndNeverCrossesWhatTheTruthForbids) {
  const double post = GetParam();
  Scenario s;
  s.half = 80;
  synthetic::RoughTerrainOptions o;
  o.size = 2 * s.half;
  o.relief = 6;
  o.seed = 21;
  s.truth = synthetic::rough_terrain_height(o);
  s.holes = {{20, 10, 5}, {-30, -25, 6}, {-10, 40, 4}, {45, -35, 5}};
  PointList posts;
  for (const auto& p : synthetic::sample_heightfield(-s.half, -s.half, s.half, s.half, post, s.truth, 1, 0.0))
    if (!in_hole(s.holes, p.x(), p.y())) posts.push_back(p);
  s.map = TerrainMap::build(std::move(posts));
  const VehicleProfile r = rover();
  const TerrainAssessor ta(s.map, r.vehicle);
  std::printf("%.1f m posts: patch %.2f x %.2f m\n", post, ta.patch_length(), ta.patch_width());
  EXPECT_GE(ta.patch_length(), r.vehicle.length);
  const int n = 10;
  // The truth is judged over the footprint itself; a coarse DTM cannot resolve slopes finer
  // than its posts, so the bound loosens with them.
  const int planned = plan_and_check(s, r, n, 40, 0.05 + 0.05 * post, 2 * post);
  std::printf("%.1f m posts: %d of %d gentle pairs planned\n", post, planned, n);
  EXPECT_GE(planned, 9);
}

// 2 m posts are not yet here: on this terrain the goals read rough and hole rims sparse
// (docs/VEHICLES.md, "Not yet"); 1 m posts plan since roughness on sparse maps is measured
// from a quadric, not a plane.
INSTANTIATE_TEST_SUITE_P(Grids, RoverOnDtm, ::testing::Values(0.5, 1.0));

// A terrestrial scan: 2 cm posts near the scanner at the origin, sparser with distance (as a
// scanner's beams spread), on gentle ground with rocks; a 0.5 x 0.4 m robot.
TEST(SmallRobot, PlansOnATerrestrialScanLikeMap) {
  Scenario s;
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
  s.map = TerrainMap::build(std::move(pts));
  const VehicleProfile robot = parse_vehicle_profile(R"({"name": "small",
      "vehicle": {"length": 0.5, "width": 0.4, "roughness_limit": 0.08, "body_height": 0.3, "patch_band": 0.4},
      "planner": {"refine_evaluations": 0}})", "small.json");
  std::printf("scan: %zu points, spacing %.3f m at the scanner, %.3f m at 10 m\n", s.map->points().size(),
              s.map->spacing_at(0.5, 0.5), s.map->spacing_at(10, 0));
  const int planned = plan_and_check(s, robot, 10, 12, 0.08, 2 * 0.1);
  std::printf("small robot: %d of 10 gentle pairs planned\n", planned);
  EXPECT_GE(planned, 9);
}

}  // namespace
}  // namespace muons
