// The simulation client end to end: a real muons-server on a free loopback port, a small
// fractal terrain and its lidar map, plans fetched over gRPC and driven by the DART Husky.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "../planner/test_maps.hpp"
#include "../support/server_process.hpp"
#include "capability.hpp"
#include "ground_truth_routes.hpp"
#include "muons/error.hpp"
#include "muons/planner.hpp"
#include "muons/point_cloud_io.hpp"
#include "muons/terrain_assessor.hpp"
#include "muons/v1/planning.grpc.pb.h"
#include "picture.hpp"
#include "trial.hpp"
#include "world.hpp"

namespace muons::sim {
namespace {

std::string bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A real server on a free loopback port and the small T2 world most trials here plan on, its
// map uploaded.
class SimTrialOnT2 : public ::testing::Test {
 protected:
  test::TempDir dir;
  test::ServerProcess server{dir.file("data")};
  World world = make_world(world_preset("T2", 30, 12, 1), dir.file("cache"));
  PlanningClient client{server.address()};
  const std::string id = client.ensure_map(world);
};

TEST_F(SimTrialOnT2, PlansAndDrivesAMissionToSuccessThroughTheServer) {
  ASSERT_EQ(world.missions.size(), 5u);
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
      // The driven plan's TA on the map: it passed TA, so no sample reached a limit.
      ASSERT_TRUE(r.planned_max_ta_cost && r.planned_mean_ta_cost);
      EXPECT_GT(*r.planned_mean_ta_cost, 0);
      EXPECT_GE(*r.planned_max_ta_cost, *r.planned_mean_ta_cost);
      EXPECT_LT(*r.planned_max_ta_cost, 1);
    } else {
      EXPECT_FALSE(r.failure_reason.empty()) << "mission " << m;
    }
  }
  EXPECT_GE(successes, 1);
  // As a client without options: the server's profile by name, and nothing else.
  const Mission& m1 = world.missions[0];
  TrialRequest bare;
  bare.server_profile = "husky";
  bare.seed = 1;
  const PlanningClient::Plan husky = client.plan(id, m1, bare);
  bare.server_profile = "husky-paper";
  const PlanningClient::Plan paper = client.plan(id, m1, bare);
  // Each plan says which vehicle it was judged for (failure forensics assess with it).
  ASSERT_TRUE(husky.vehicle && paper.vehicle);
  EXPECT_EQ(husky.vehicle->roughness_limit, find_builtin_profile("husky")->vehicle.roughness_limit);
  EXPECT_EQ(paper.vehicle->roughness_limit, find_builtin_profile("husky-paper")->vehicle.roughness_limit);
  EXPECT_NE(husky.vehicle->roughness_limit, paper.vehicle->roughness_limit);
  if (husky.outcome == "SUCCESS" && paper.outcome == "SUCCESS") {
    EXPECT_GT(husky.planning_ms, paper.planning_ms) << "husky refines (100,000 TA evaluations), husky-paper does not";
  }
  if (paper.outcome == "SUCCESS") {  // a field set in the request overrides the profile's
    bare.vehicle_fields = {{"roll_limit", 0.001}, {"pitch_max", 0.001}, {"pitch_min", -0.001}};
    EXPECT_NE(client.plan(id, m1, bare).outcome, "SUCCESS") << "no ground is that flat";
    bare.vehicle_fields.clear();
  }
  bare.server_profile = "no-such-profile";
  try {
    client.plan(id, m1, bare);
    ADD_FAILURE() << "an unknown server profile was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-profile"), std::string::npos) << e.what();
  }
  TrialRequest straight;
  straight.straight_line = true;
  const TrialRecord b = run_trial(client, world, id, 1, straight);
  EXPECT_EQ(b.preset, "straight-line");
  EXPECT_FALSE(b.outcome.empty());
  EXPECT_FALSE(b.planned_max_ta_cost) << "the straight line has no plan";
  const std::string json = trial_json(b, true);
  EXPECT_NE(json.find("\"trajectory\": [["), std::string::npos);
  write_terrain_png(dir.file("t.png"), world.terrain, world.missions, {b.planned, b.trajectory}, 0.2);
  EXPECT_EQ(bytes_of(dir.file("t.png")).substr(1, 3), "PNG");
}

TEST_F(SimTrialOnT2, ARowSaysWhenTheStartFailedTaAndThePlanLeftItAnyway) {
  // A start on the map's edge: its footprint hangs over it, so TA refuses it (a hole).
  Mission edge = world.missions[0];
  edge.sx = world.map->bounds().min.x() + world.map->origin().x() + 0.1;
  edge.gx = edge.sx + 6;
  world.missions.push_back(edge);
  const int m = static_cast<int>(world.missions.size());
  TrialRequest req;
  req.preset = "PS3";
  req.seed = 1;
  const TrialRecord refused = run_trial(client, world, id, m, req);
  EXPECT_EQ(refused.plan_outcome, "START_UNTRAVERSABLE");
  EXPECT_FALSE(refused.start_forgiven);
  req.allow_untraversable_start = true;
  const TrialRecord left = run_trial(client, world, id, m, req);
  EXPECT_NE(left.plan_outcome, "START_UNTRAVERSABLE");
  EXPECT_TRUE(left.start_forgiven) << left.plan_outcome << " " << left.failure_reason;
  EXPECT_NE(trial_json(left, false).find("\"start_forgiven\": true"), std::string::npos);
  // A start TA accepts is not forgiven: the option changes nothing there.
  req.allow_untraversable_start = false;
  int accepted = 1;
  while (accepted < m && run_trial(client, world, id, accepted, req).plan_outcome == "START_UNTRAVERSABLE") ++accepted;
  ASSERT_LT(accepted, m);
  const TrialRecord plain = run_trial(client, world, id, accepted, req);
  req.allow_untraversable_start = true;
  const TrialRecord same = run_trial(client, world, id, accepted, req);
  EXPECT_FALSE(same.start_forgiven);
  EXPECT_EQ(same.planned, plain.planned);
}

TEST(SimWorld, MissionsAreJoinedOnTheGroundTruthAndCached) {
  test::TempDir dir;
  WorldSpec spec = world_preset("T2", 40, 15, 1);
  spec.missions.count = 12;
  spec.missions.min_separation = 3;
  const World world = make_world(spec, dir.file("cache"));
  ASSERT_EQ(world.missions.size(), 12u);
  ASSERT_TRUE(world.map);
  EXPECT_EQ(world.map_checksum, map_checksum(load_point_cloud(world.map_path).points));
  // An independent search on the same terrain and vehicle joins every one, at the same length,
  // never shorter than the straight line and not absurdly longer.
  const GroundTruthRoutes routes(world.terrain, measured_vehicle(cached_capability(dir.file("cache")), 1.0));
  for (const Mission& m : world.missions) {
    const auto length = routes.shortest_length(m.sx, m.sy, m.gx, m.gy);
    ASSERT_TRUE(length) << "M" << m.index;
    EXPECT_DOUBLE_EQ(*length, m.reference_length) << "M" << m.index;
    EXPECT_GE(m.reference_length, m.distance() - 0.75) << "M" << m.index;  // the ends snap to a 0.5 m lattice
    EXPECT_LT(m.reference_length, 3 * m.distance()) << "M" << m.index;
  }
  EXPECT_EQ(world.draw.candidates,
            world.draw.off_map + world.draw.class_refused + world.draw.too_close + world.draw.refused + 12);
  // The missions are cached, and read back the same with the same account of the draw.
  const World again = make_world(spec, dir.file("cache"));
  ASSERT_EQ(again.missions.size(), world.missions.size());
  EXPECT_EQ(again.draw.refused, world.draw.refused);
  EXPECT_EQ(again.map_checksum, world.map_checksum);
  for (std::size_t i = 0; i < world.missions.size(); ++i) {
    EXPECT_EQ(again.missions[i].gy, world.missions[i].gy);
    EXPECT_EQ(again.missions[i].reference_length, world.missions[i].reference_length);
  }
  // Another realization of the class is another surface with other missions.
  WorldSpec other = world_preset("T2", 40, 15, 3);
  other.missions = spec.missions;
  other.missions.seed = other.terrain.seed;
  const World w3 = make_world(other, dir.file("cache"));
  EXPECT_EQ(w3.label, "T2s3");
  EXPECT_NE(w3.map_checksum, world.map_checksum);
  EXPECT_NE(w3.terrain.z[1000], world.terrain.z[1000]);
  EXPECT_NE(w3.missions[0].sx, world.missions[0].sx);
  // A damaged cached map is noticed by its checksum and scanned again.
  {
    std::fstream f(world.map_path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(-4, std::ios::end);
    f.write("\x7f\x7f\x7f\x7f", 4);
  }
  EXPECT_EQ(make_world(spec, dir.file("cache")).map_checksum, world.map_checksum);
  std::filesystem::resize_file(world.map_path, 100);  // torn: unreadable
  EXPECT_EQ(make_world(spec, dir.file("cache")).map_checksum, world.map_checksum);
}

TEST(SimTrial, FailedDrivesAreExplainedWhereTheyEnded) {
  test::TempDir dir;
  test::ServerProcess server(dir.file("data"));
  WorldSpec spec = world_preset("T3", 40, 15, 1);
  spec.missions.min_separation = 3;
  spec.missions.count = 16;
  const World world = make_world(spec, dir.file("cache"));
  PlanningClient client(server.address());
  const std::string id = client.ensure_map(world);
  int explained = 0, failed = 0;
  bool overridden = false;
  for (int m = 1; m <= spec.missions.count; ++m) {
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
    if (!overridden) {
      // With a server profile, the fields the request overrides are the vehicle judged: TA
      // where the drive ended says one thing under limits nothing fails, another under limits
      // everything fails (unless the map has no ground there for either: a hole is one for
      // any vehicle, so the missions are enough for a failure elsewhere).
      TrialRequest named = straight;
      named.server_profile = "husky";
      named.vehicle_fields = {{"roll_limit", 1.5}, {"pitch_min", -1.5}, {"pitch_max", 1.5}, {"roughness_limit", 10}};
      const std::string lenient = run_trial(client, world, id, m, named).failure.ta_reason;
      named.vehicle_fields = {{"roll_limit", 1e-3}, {"pitch_min", -1e-3}, {"pitch_max", 1e-3}, {"roughness_limit", 1e-3}};
      overridden = lenient != run_trial(client, world, id, m, named).failure.ta_reason;
    }
  }
  EXPECT_TRUE(overridden);
  EXPECT_GT(failed, 0);  // the straight line fails somewhere on this terrain
  EXPECT_EQ(explained, failed);
}

TEST_F(SimTrialOnT2, DryRunsCheckThePlanOnTheMapAndLeaveThePapersPlanAlone) {
  // What the dry runs drive on: the lidar map on the terrain's grid, close to the ground.
  ASSERT_TRUE(world.map_ground);
  ASSERT_EQ(world.map_ground->z.size(), world.terrain.z.size());
  double diff = 0;
  for (std::size_t k = 0; k < world.terrain.z.size(); ++k) diff += std::abs(world.map_ground->z[k] - world.terrain.z[k]);
  EXPECT_LT(diff / world.terrain.z.size(), 0.04);  // voxel centroids on 0.1 m voxels of rough ground
  EXPECT_NE(world.map_ground->z, world.terrain.z);  // rebuilt from the map, not copied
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
  // Shadows filled from their lowest rim: the same plan, dry-run on that heightmap.
  TrialRequest low;
  low.seed = 4;
  low.dry_run_hole_fill = HoleFill::Lowest;
  EXPECT_THROW(run_trial(client, world, id, 1, low), InputError) << "no dry runs to fill for";
  low.dry_run_plans = 1;
  TrialRequest mean = low;
  mean.dry_run_hole_fill = HoleFill::Mean;
  const TrialRecord a = run_trial(client, world, id, 1, mean), b = run_trial(client, world, id, 1, low);
  EXPECT_EQ(b.planned, a.planned);
  EXPECT_GE(b.dry_runs_passed, 0);
  EXPECT_LE(b.dry_runs_passed, 2);
}

TEST_F(SimTrialOnT2, CautiousReplansAskForTheStricterVehicleAndFallBackWhereItFindsNone) {
  const Mission& m = world.missions[0];
  TrialRequest husky;
  husky.server_profile = "husky";
  husky.seed = 3;
  VehicleModel impossible;  // TA passes nothing for it
  impossible.roll_limit = 1e-3, impossible.pitch_min = -1e-3, impossible.pitch_max = 1e-3,
  impossible.roughness_limit = 1e-3, impossible.ground_clearance = 1e-3;
  // The cautious request reaches the server with its limits.
  ASSERT_EQ(client.plan(id, m, husky).outcome, "SUCCESS");
  EXPECT_NE(client.plan(id, m, cautious_request(husky, impossible)).outcome, "SUCCESS");

  // Every dry run fails (no drive from rest covers 2.99 m in its first 3 s), so the second
  // plan is a replan after a failed dry run; a cautious ask that finds nothing leaves the
  // trial as it was: the same plans, the first driven.
  TrialRequest checked = husky;
  checked.dry_run_plans = 2;
  checked.dry_run_min_progress = 2.99;
  TrialRequest cautious = checked;
  cautious.dry_run_cautious_vehicle = impossible;
  const TrialRecord a = run_trial(client, world, id, 1, checked), b = run_trial(client, world, id, 1, cautious);
  EXPECT_EQ(a.plans, 2);
  EXPECT_EQ(a.dry_runs_passed, 0);
  EXPECT_EQ(b.plans, 2);
  EXPECT_EQ(b.driven_plan, a.driven_plan);
  EXPECT_FALSE(b.driven_cautious);
  EXPECT_EQ(b.planned, a.planned);
  EXPECT_EQ(b.outcome, a.outcome);
  EXPECT_NE(trial_json(b, false).find("\"driven_cautious\": false"), std::string::npos);
  TrialRequest paper;  // no dry runs: nothing to be cautious after
  paper.dry_run_cautious_vehicle = impossible;
  EXPECT_THROW(run_trial(client, world, id, 1, paper), InputError);
}

// Stall recoveries (drive_recoveries) act on the drive a trial judges, the straight line's
// too: a drive that never stalls is the same to the step, one that stalled backs out of it
// and tries again, and on T2's own surface (seed 0; its straight lines need no map) one
// straight line stuck without them reaches its goal.
TEST_F(SimTrialOnT2, StallRecoveriesBackTheJudgedDriveOutOfAStall) {
  const World seed0 = make_world(world_preset("T2", 30, 12), dir.file("cache"), nullptr, {false, true});
  int stalled = 0, rescued = 0;
  for (int m = 1; m <= 5; ++m) {
    TrialRequest paper, recovering;
    paper.straight_line = recovering.straight_line = true;
    recovering.drive.recovery.attempts = 2;
    const TrialRecord a = run_trial(client, seed0, "", m, paper), b = run_trial(client, seed0, "", m, recovering);
    EXPECT_EQ(a.recoveries, 0);
    if (a.outcome != "stuck") {  // no stall: nothing to recover from
      EXPECT_EQ(b.outcome, a.outcome) << m;
      EXPECT_EQ(b.recoveries, 0) << m;
      EXPECT_EQ(b.tpl, a.tpl) << m;
      continue;
    }
    ++stalled;
    EXPECT_GE(b.recoveries, 1) << m;
    EXPECT_GT(b.tpl, a.tpl) << m << ": it backed up and drove that ground again";
    if (b.outcome == "success") ++rescued;
    EXPECT_NE(trial_json(b, false).find("\"recoveries\": " + std::to_string(b.recoveries)), std::string::npos);
  }
  EXPECT_GE(stalled, 1);
  EXPECT_GE(rescued, 1);
  TrialRequest bad;
  bad.straight_line = true;
  bad.drive.recovery.attempts = DriveOptions::StallRecovery::kMaxAttempts + 1;
  EXPECT_THROW(run_trial(client, seed0, "", 1, bad), InputError);
}

// Live mapping: the Husky's scans update the trial's own copy of the map while it drives, and
// it plans again where the rest of its path fails TA on a new version; the map every other
// trial plans on stays as it was, and the copy is gone afterwards.
TEST_F(SimTrialOnT2, ALiveTrialMapsAsItDrivesOnItsOwnCopyOfTheMap) {
  auto stub = v1::PlanningService::NewStub(server.channel());
  const auto maps = [&] {
    grpc::ClientContext ctx;
    v1::ListMapsResponse r;
    EXPECT_TRUE(stub->ListMaps(&ctx, {}, &r).ok());
    return r;
  };
  int live_drives = 0;
  for (int m = 1; m <= 5 && live_drives < 2; ++m) {
    TrialRequest plain;
    plain.seed = 3;
    TrialRequest live = plain;
    live.live_scan_every = 3;
    const TrialRecord a = run_trial(client, world, id, m, plain), b = run_trial(client, world, id, m, live);
    EXPECT_EQ(a.live_updates, 0);
    EXPECT_EQ(a.live_map_version, 0u);
    ASSERT_EQ(a.planned.size(), b.planned.size()) << "the plan before the drive is the trial's own";
    for (std::size_t i = 0; i < a.planned.size(); ++i) EXPECT_EQ(a.planned[i], b.planned[i]);
    if (b.plan_outcome != "SUCCESS" || b.tpl < 4) continue;
    ++live_drives;
    // A scan every 3 m of the drive (the last one may fall after the goal is reached).
    EXPECT_GE(b.live_updates, static_cast<int>(b.tpl / 3) - 1) << "mission " << m;
    EXPECT_LE(b.live_updates, static_cast<int>(b.tpl / 3) + 1);
    EXPECT_EQ(b.live_map_version, 1u + b.live_updates);  // each scan one version of the copy
    EXPECT_GT(b.live_update_ms, 0);
    EXPECT_LE(b.live_replans, b.live_updates);
    EXPECT_LE(b.live_replans_driven, b.live_replans);
    EXPECT_NE(trial_json(b, false).find("\"live\": {\"updates\": " + std::to_string(b.live_updates)), std::string::npos);
    const v1::ListMapsResponse after = maps();
    ASSERT_EQ(after.maps_size(), 1) << "the trial's copy is deleted";
    EXPECT_EQ(after.maps(0).id(), id);
    EXPECT_EQ(after.maps(0).version(), 1u) << "the shared map is never updated";
  }
  EXPECT_EQ(live_drives, 2);
  TrialRequest bad;
  bad.live_scan_every = 0.5;
  try {
    run_trial(client, world, id, 1, bad);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "live_scan_every");
  }
}

TEST(SimWorld, SameSeedSameTerrainMapAndMissions) {
  test::TempDir a, b;
  const WorldSpec spec = world_preset("T2", 30, 10, 1);
  const World w1 = make_world(spec, a.file("cache")), w2 = make_world(spec, b.file("cache"));
  EXPECT_EQ(w1.terrain.z, w2.terrain.z);
  EXPECT_EQ(w1.map_key, w2.map_key);
  EXPECT_EQ(bytes_of(w1.map_path), bytes_of(w2.map_path));
  ASSERT_EQ(w1.missions.size(), w2.missions.size());
  for (std::size_t i = 0; i < w1.missions.size(); ++i) EXPECT_EQ(w1.missions[i].gx, w2.missions[i].gx);
  WorldSpec other = spec;
  other.terrain.seed += 1;
  EXPECT_NE(make_world(other, a.file("cache"), nullptr, {true, false}).map_key, w1.map_key);
}

}  // namespace
}  // namespace muons::sim
