// The simulation client end to end: a real muons-server on a free loopback port, a small
// fractal terrain and its lidar map, plans fetched over gRPC and driven by the DART Husky.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "../planner/test_maps.hpp"
#include "../support/server_process.hpp"
#include "capability.hpp"
#include "muons/error.hpp"
#include "muons/planner.hpp"
#include "muons/point_cloud_io.hpp"
#include "muons/terrain_assessor.hpp"
#include "picture.hpp"
#include "trial.hpp"
#include "world.hpp"

namespace muons::sim {
namespace {

std::string bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(SimTrial, PlansAndDrivesAMissionToSuccessThroughTheServer) {
  test::TempDir dir;
  test::ServerProcess server(dir.file("data"));
  const World world = make_world(world_preset("T2", 30, 12), dir.file("cache"));
  ASSERT_EQ(world.missions.size(), 5u);
  PlanningClient client(server.address());
  const std::string id = client.ensure_map(world);
  EXPECT_EQ(client.ensure_map(world), id);  // uploaded once
  int successes = 0;
  for (int m = 1; m <= 5; ++m) {
    TrialRequest req;
    req.preset = "PS3";
    req.seed = 1;
    const TrialRecord r = run_trial(client, world, id, m, req);
    EXPECT_NEAR(r.distance, 12.0, 1e-9);
    if (r.outcome == "success") {
      ++successes;
      EXPECT_EQ(r.plan_outcome, "SUCCESS");
      EXPECT_GT(r.pt_ms, 0);
      EXPECT_GT(r.tpl, r.distance - 1.5);  // the goal tolerance is 1 m
      EXPECT_NEAR(r.excess, r.tpl - r.distance, 1e-9);
      EXPECT_GT(r.trajectory.size(), 20u);
      EXPECT_DOUBLE_EQ(r.params.r_exp_birrt, 1.84);
    } else {
      EXPECT_FALSE(r.failure_reason.empty()) << "mission " << m;
    }
  }
  EXPECT_GE(successes, 1);
  TrialRequest straight;
  straight.straight_line = true;
  const TrialRecord b = run_trial(client, world, id, 1, straight);
  EXPECT_EQ(b.preset, "straight-line");
  EXPECT_FALSE(b.outcome.empty());
  const std::string json = trial_json(b, true);
  EXPECT_NE(json.find("\"trajectory\": [["), std::string::npos);
  write_terrain_png(dir.file("t.png"), world.terrain, world.missions, {b.planned, b.trajectory}, 0.2);
  EXPECT_EQ(bytes_of(dir.file("t.png")).substr(1, 3), "PNG");
}

TEST(SimWorld, MissionsPassTerrainAssessmentOnTheLidarMap) {
  test::TempDir dir;
  WorldSpec spec = world_preset("T2", 40, 15);
  spec.missions.count = 12;
  spec.missions.with_path = 12;
  const World world = make_world(spec, dir.file("cache"));
  ASSERT_EQ(world.missions.size(), 12u);
  ASSERT_TRUE(world.map);
  // An independent look at the same map file: both ends of every mission pass TA there.
  const auto map = TerrainMap::build(load_point_cloud(world.map_path).points);
  const TerrainAssessor ta(map, VehicleModel{});
  const TerrainAssessor measured(map, measured_vehicle(cached_capability(dir.file("cache"))));
  for (const Mission& m : world.missions) {
    const double yaw = std::atan2(m.gy - m.sy, m.gx - m.sx);
    for (const TerrainAssessor* t : {&ta, &measured}) {
      EXPECT_TRUE(t->assess(m.sx, m.sy, yaw).traversable) << "start of M" << m.index;
      EXPECT_TRUE(t->assess(m.gx, m.gy, yaw).traversable) << "goal of M" << m.index;
    }
  }
  // A path exists for each under the measured profile (another preset than the filter's PS3).
  int planned = 0;
  for (const Mission& m : world.missions) {
    PlanRequest req;
    req.start = {m.sx, m.sy};
    req.goal = {m.gx, m.gy};
    req.params = *find_parameter_set("DoPC");
    req.vehicle = measured_vehicle(cached_capability(dir.file("cache")));
    planned += plan(world.map, req).outcome == PlanOutcome::Success;
  }
  EXPECT_GE(planned, 10);
  // The missions are cached beside the map, and read back the same.
  const World again = make_world(spec, dir.file("cache"));
  ASSERT_EQ(again.missions.size(), world.missions.size());
  for (std::size_t i = 0; i < world.missions.size(); ++i) EXPECT_EQ(again.missions[i].gy, world.missions[i].gy);
  // Drawn with the DEM rules alone, some of these positions fail TA on the map: the filter matters.
  MissionOptions dem_only = spec.missions;
  dem_only.count = 30;
  int failing = 0;
  for (const Mission& m : random_missions(world.terrain, dem_only)) {
    const double yaw = std::atan2(m.gy - m.sy, m.gx - m.sx);
    failing += !ta.assess(m.sx, m.sy, yaw).traversable || !ta.assess(m.gx, m.gy, yaw).traversable;
  }
  EXPECT_GT(failing, 0);
}

TEST(SimTrial, FailedDrivesAreExplainedWhereTheyEnded) {
  test::TempDir dir;
  test::ServerProcess server(dir.file("data"));
  WorldSpec spec = world_preset("T2", 40, 15);
  spec.missions.count = 12;
  const World world = make_world(spec, dir.file("cache"));
  PlanningClient client(server.address());
  const std::string id = client.ensure_map(world);
  int explained = 0, failed = 0;
  for (int m = 1; m <= 12; ++m) {
    TrialRequest straight;
    straight.straight_line = true;
    const TrialRecord r = run_trial(client, world, id, m, straight);
    if (r.outcome == "success") {
      EXPECT_FALSE(r.failure.set);
      continue;
    }
    ++failed;
    ASSERT_TRUE(r.failure.set) << r.outcome;
    const Eigen::Vector3d& last = r.trajectory.back();
    EXPECT_NEAR(r.failure.x, last.x(), 1e-9);
    EXPECT_NEAR(r.failure.y, last.y(), 1e-9);
    EXPECT_FALSE(r.failure.ta_reason.empty());
    // The path is the straight segment: the cross-track error is the distance to that line.
    const Eigen::Vector2d a(r.sx, r.sy), b(r.gx, r.gy), p(r.failure.x, r.failure.y);
    const Eigen::Vector2d d = (b - a).normalized();
    EXPECT_NEAR(r.failure.cross_track, std::abs(d.x() * (p - a).y() - d.y() * (p - a).x()), 1e-6);
    EXPECT_EQ(r.failure.in_corridor, r.failure.cross_track <= VehicleModel{}.width / 2);
    EXPECT_GE(r.max_cross_track, r.failure.cross_track - 1e-9);
    explained += trial_json(r, false).find("\"failure\": {") != std::string::npos;
  }
  EXPECT_GT(failed, 0);  // the straight line fails somewhere on this terrain
  EXPECT_EQ(explained, failed);
}

TEST(SimTrial, DryRunsCheckThePlanOnTheMapAndLeaveThePapersPlanAlone) {
  test::TempDir dir;
  test::ServerProcess server(dir.file("data"));
  const World world = make_world(world_preset("T2", 30, 12), dir.file("cache"));
  // What the dry runs drive on: the lidar map on the terrain's grid, close to the ground.
  ASSERT_TRUE(world.map_ground);
  ASSERT_EQ(world.map_ground->z.size(), world.terrain.z.size());
  double diff = 0;
  for (std::size_t k = 0; k < world.terrain.z.size(); ++k) diff += std::abs(world.map_ground->z[k] - world.terrain.z[k]);
  EXPECT_LT(diff / world.terrain.z.size(), 0.03);
  EXPECT_NE(world.map_ground->z, world.terrain.z);  // rebuilt from the map, not copied
  PlanningClient client(server.address());
  const std::string id = client.ensure_map(world);
  for (int m = 1; m <= 2; ++m) {
    TrialRequest paper;
    paper.seed = 4;
    TrialRequest checked = paper;
    checked.dry_run_plans = 1;  // dry-run the one plan, drive it whatever the dry runs say
    const TrialRecord a = run_trial(client, world, id, m, paper), b = run_trial(client, world, id, m, checked);
    EXPECT_EQ(a.plans, 1);
    EXPECT_EQ(a.dry_runs_passed, -1);
    EXPECT_EQ(a.dry_run_wall_ms, 0);
    EXPECT_EQ(b.plans, 1);
    EXPECT_EQ(b.driven_plan, 1);
    EXPECT_GE(b.dry_runs_passed, 0);
    EXPECT_LE(b.dry_runs_passed, 2);
    EXPECT_GT(b.dry_run_wall_ms, 0);
    ASSERT_EQ(a.planned.size(), b.planned.size()) << "mission " << m;
    for (std::size_t i = 0; i < a.planned.size(); ++i) EXPECT_EQ(a.planned[i], b.planned[i]);
    EXPECT_EQ(a.outcome, b.outcome);  // the same plan, the same drive
    EXPECT_NE(trial_json(b, false).find("\"dry_runs_passed\": "), std::string::npos);
  }
  TrialRequest bad;
  bad.dry_run_plans = 21;
  EXPECT_THROW(run_trial(client, world, id, 1, bad), InputError);
}

TEST(SimWorld, SameSeedSameTerrainMapAndMissions) {
  test::TempDir a, b;
  const WorldSpec spec = world_preset("T2", 30, 10);
  const World w1 = make_world(spec, a.file("cache")), w2 = make_world(spec, b.file("cache"));
  EXPECT_EQ(w1.terrain.z, w2.terrain.z);
  EXPECT_EQ(w1.map_key, w2.map_key);
  EXPECT_EQ(bytes_of(w1.map_path), bytes_of(w2.map_path));
  ASSERT_EQ(w1.missions.size(), w2.missions.size());
  for (std::size_t i = 0; i < w1.missions.size(); ++i) EXPECT_EQ(w1.missions[i].gx, w2.missions[i].gx);
  WorldSpec other = spec;
  other.terrain.seed += 1;
  EXPECT_NE(make_world(other, a.file("cache")).map_key, w1.map_key);
}

}  // namespace
}  // namespace muons::sim
