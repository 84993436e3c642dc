// Dry runs: the lidar map as a heightmap, the Husky and its weaker twin driving a plan on it,
// and which plan a trial drives.
#include "dry_run.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "muons/error.hpp"
#include "test_heightmaps.hpp"
#include "trial.hpp"

namespace muons::sim {
namespace {

Heightmap grid(double size, float fill) {
  Heightmap h;
  h.resolution = 0.1;
  h.nx = h.ny = static_cast<int>(std::round(size / h.resolution)) + 1;
  h.x0 = h.y0 = -size / 2;
  h.z.assign(static_cast<std::size_t>(h.nx) * h.ny, fill);
  return h;
}

double plane_z(double x, double y) { return 0.2 * x - 0.1 * y + 3.0; }

// A 1 m deep trench 0.45–1.2 m to the left (side 1) or right (−1) of a path starting at
// (−6, 0) along x: the path's own start clears it, a start 0.3 m towards it drops in.
Heightmap trench_beside_start(double side) {
  Heightmap h = grid(20, 0);
  for (int j = 0; j < h.ny; ++j)
    for (int i = 0; i < h.nx; ++i)
      if (h.x(i) > -7 && h.x(i) < -3 && side * h.y(j) > 0.45 && side * h.y(j) < 1.2) h.at(i, j) = -1.0f;
  return h;
}

// `h` with a 0.5 m wall across it at x > 0, which no Husky climbs.
Heightmap walled(Heightmap h) {
  for (int j = 0; j < h.ny; ++j)
    for (int i = 0; i < h.nx; ++i)
      if (h.x(i) > 0) h.at(i, j) = 0.5f;
  return h;
}

constexpr double kRampDeg = 44, kRampRun = 2;  // a climb near the Husky's 45 degrees: it slows

TEST(DryRun, MapHeightmapIsTheMapsSurfaceWithHolesFilled) {
  PointList pts;
  for (double x = -5; x <= 5; x += 0.05)
    for (double y = -5; y <= 5; y += 0.05)
      if (std::hypot(x - 1, y - 1) > 0.6) pts.emplace_back(x, y, plane_z(x, y));  // a shadow at (1, 1)
  const auto map = TerrainMap::build(pts);
  const Heightmap h = map_heightmap(*map, grid(10, 99.0f));  // the grid's own heights must not show
  double worst_seen = 0, worst_hole = 0;
  for (int j = 0; j < h.ny; ++j)
    for (int i = 0; i < h.nx; ++i) {
      const double err = std::abs(h.at(i, j) - plane_z(h.x(i), h.y(j)));
      double& worst = std::hypot(h.x(i) - 1, h.y(j) - 1) > 0.7 ? worst_seen : worst_hole;
      worst = std::max(worst, err);
    }
  EXPECT_LT(worst_seen, 0.02);  // the mean of the points within half a cell
  EXPECT_LT(worst_hole, 0.15);  // grown in from the rim: no step, no 99 m spike
  PointList far;
  for (double x = 100; x < 102; x += 0.05) far.emplace_back(x, 0, 0);
  EXPECT_THROW(map_heightmap(*TerrainMap::build(far), grid(10, 0)), InputError);
}

TEST(DryRun, AShadowFilledFromItsLowestRimLiesBelowTheMeanFill) {
  // A step up of 0.3 m at x = 0 with a shadow one cell wide along its foot (the cells at
  // x = 0, |y| < 2 have no points): the mean fill bridges it halfway up the step, the lowest
  // fill leaves it at the foot's height, and the cells the map saw are alike.
  PointList pts;
  for (int a = -80; a <= 80; ++a)
    for (int b = -80; b <= 80; ++b) {
      const double x = a * 0.05, y = b * 0.05;
      if (std::abs(x) > 0.075 || std::abs(y) > 2) pts.emplace_back(x, y, x > 0 ? 0.3 : 0.0);
    }
  const auto map = TerrainMap::build(pts);
  const Heightmap mean = map_heightmap(*map, grid(8, 99.0f));
  const Heightmap low = map_heightmap(*map, grid(8, 99.0f), HoleFill::Lowest);
  const int foot = low.nx / 2;  // x = 0
  ASSERT_NEAR(low.x(foot), 0, 1e-9);
  for (int j = 0; j < low.ny; ++j) {
    if (std::abs(low.y(j)) < 1.9) {
      EXPECT_NEAR(mean.at(foot, j), 0.15, 1e-6) << low.y(j);  // three neighbours at 0, three at 0.3
      EXPECT_NEAR(low.at(foot, j), 0.0, 1e-6) << low.y(j);
    }
    for (int i = 0; i < low.nx; ++i) {
      EXPECT_LE(low.at(i, j), mean.at(i, j) + 1e-6);  // never above the mean fill
      if (i != foot) {
        EXPECT_EQ(low.at(i, j), mean.at(i, j));  // seen cells alike
      }
    }
  }
  EXPECT_EQ(parse_hole_fill("mean", "f"), HoleFill::Mean);
  EXPECT_EQ(parse_hole_fill("lowest", "f"), HoleFill::Lowest);
  EXPECT_THROW(parse_hole_fill("min", "dry_run_hole_fill"), InputError);
  EXPECT_EQ(TrialRequest{}.dry_run_hole_fill, HoleFill::Mean);  // today's fill by default
}

TEST(DryRun, PassesOpenGroundAndStopsAtAWall) {
  Heightmap h = grid(20, 0);
  const std::vector<Eigen::Vector2d> path{{-6, 0}, {6, 0}};
  const std::vector<HuskyParams> vehicles = dry_run_vehicles();
  ASSERT_EQ(vehicles.size(), 2u);
  EXPECT_DOUBLE_EQ(vehicles[0].friction, HuskyParams{}.friction);  // the study's Husky first
  EXPECT_LT(vehicles[1].friction, vehicles[0].friction);           // then its weaker twin
  EXPECT_EQ(dry_run(h, path, vehicles, {}), 2);
  h = walled(h);  // a 0.5 m wall across the path
  Eigen::Vector2d stopped(99, 99);
  EXPECT_EQ(dry_run(h, path, vehicles, {}, {}, 0, &stopped), 0);
  EXPECT_GT(stopped.x(), -1.5) << "where the Husky stopped: at the wall";
  EXPECT_LT(stopped.x(), 0.3);
  EXPECT_LT(std::abs(stopped.y()), 0.3);
  // In order, stopping at the first that fails: a Husky without torque never reaches the rest.
  HuskyParams stalled;
  stalled.wheel_torque_limit = 0;
  EXPECT_EQ(dry_run(grid(20, 0), path, {stalled, HuskyParams{}}, {}), 0);
  EXPECT_EQ(dry_run(grid(20, 0), path, {HuskyParams{}, stalled}, {}), 1);
}

// A 1 m deep trench 0.45 m beside the path's start: the plan's own start clears it, a start 0.3 m
// towards it drops the wheels in. The offset dry runs drive from either side.
// Dry runs make no stall recoveries, whatever the drive options say: where the judged drive
// backs out of a stall at a 20 cm step and reaches the goal, its dry run fails.
TEST(DryRun, NeverBacksOutOfAStall) {
  const Heightmap step = test::step_up(0.20);
  DriveOptions recovering;
  recovering.recovery.attempts = 2;
  int rescued = 0;
  for (double from = -0.60; from < -0.495; from += 0.01) {
    const std::vector<Eigen::Vector2d> path{{from, 0}, {6, 0}};
    const DriveResult judged = drive_plan(step, HuskyParams{}, path, recovering);
    if (judged.outcome != DriveOutcome::Success || judged.recoveries == 0) continue;
    ++rescued;
    EXPECT_EQ(dry_run(step, path, {HuskyParams{}}, recovering), 0) << from;
    EXPECT_EQ(dry_run_every_drive({&step}, path, {HuskyParams{}}, recovering), 0) << from;
  }
  EXPECT_GE(rescued, 1) << "no drive at the step backed out of a stall";
}

TEST(DryRun, StartOffsetsFindAPlanWhoseDriveTurnsOnWhereItStarts) {
  const std::vector<Eigen::Vector2d> path{{-6, 0}, {6, 0}};
  EXPECT_TRUE(offset_start(path, 0.3)[0].isApprox(Eigen::Vector2d(-6, 0.3)));  // left of the heading
  EXPECT_TRUE(offset_start(path, -0.3)[0].isApprox(Eigen::Vector2d(-6, -0.3)));
  EXPECT_TRUE(offset_start(path, 0.3)[1].isApprox(path[1]));
  const std::vector<HuskyParams> vehicles = dry_run_vehicles();
  EXPECT_EQ(dry_run(grid(20, 0), path, vehicles, {}, {0.3}), 4);  // both vehicles, then both sides
  EXPECT_EQ(dry_run(trench_beside_start(1), path, vehicles, {}), 2);          // without offsets it passes
  EXPECT_EQ(dry_run(trench_beside_start(1), path, vehicles, {}, {0.3}), 2);   // the left start drops in
  EXPECT_EQ(dry_run(trench_beside_start(-1), path, vehicles, {}, {0.3}), 3);  // the right one, after the left
  TrialRequest r;
  r.dry_run_start_offsets = {0.02, 0.05};
  EXPECT_EQ(r.dry_runs(), 6);
  for (const std::vector<double>& bad : {std::vector<double>{0}, {-0.02}, {0.6}, {std::nan("")}})
    EXPECT_THROW(TrialRequest::validate_start_offsets(bad, "dry_run_start_offsets"), InputError);
}

// How near a drive came to stalling: on open ground the Husky covers about its speed x 3 s
// in every 3 s; up a ramp near its limit it slows. A dry run with a least progress between
// the two passes the first and refuses the second, which a stall (0.25 m in 10 s) would not.
TEST(DryRun, AMinimumProgressRefusesAPlanOnWhichTheHuskyCrawls) {
  const std::vector<Eigen::Vector2d> path{{-6, 0}, {6, 0}};
  const DriveResult open = drive_plan(grid(20, 0), HuskyParams{}, path, {});
  ASSERT_EQ(open.outcome, DriveOutcome::Success);
  EXPECT_GT(open.least_progress, 2.5);
  EXPECT_LE(open.least_progress, 3.05);
  Heightmap ramp = grid(20, 0);
  for (int j = 0; j < ramp.ny; ++j)
    for (int i = 0; i < ramp.nx; ++i)
      ramp.at(i, j) = static_cast<float>(std::tan(kRampDeg * M_PI / 180) * std::clamp(ramp.x(i) + 1, 0.0, kRampRun));
  const DriveResult climb = drive_plan(ramp, HuskyParams{}, path, {});
  ASSERT_EQ(climb.outcome, DriveOutcome::Success);  // a stall never happens
  EXPECT_LT(climb.least_progress, open.least_progress - 0.5);
  const std::vector<HuskyParams> vehicles = dry_run_vehicles();
  const double between = 0.5 * (climb.least_progress + open.least_progress);
  EXPECT_EQ(dry_run(grid(20, 0), path, vehicles, {}, {}, between), 2);
  EXPECT_EQ(dry_run(ramp, path, {HuskyParams{}}, {}, {}, 0), 1);
  EXPECT_EQ(dry_run(ramp, path, {HuskyParams{}}, {}, {}, between), 0);
  EXPECT_EQ(dry_run(grid(20, 0), path, vehicles, {}, {}, open.least_progress + 0.01), 0);
  TrialRequest r;
  for (double ok : {0.0, 1.0, 2.9}) EXPECT_NO_THROW(r.validate_min_progress(ok, "dry_run_min_progress"));
  for (double bad : {-0.1, 3.0, std::nan("")}) EXPECT_THROW(r.validate_min_progress(bad, "dry_run_min_progress"), InputError);
}

// The map is the ground blurred (voxel filter, cell means); sharpening undoes a [1 2 1] / 4
// blur to first order: a blurred bump gets its height back, a plane keeps its own.
TEST(DryRun, SharpeningUndoesTheMapsBlurAndKeepsAPlane) {
  Heightmap bump = grid(4, 0), plane = grid(4, 0);
  for (int j = 0; j < bump.ny; ++j)
    for (int i = 0; i < bump.nx; ++i) {
      bump.at(i, j) = static_cast<float>(0.2 * std::exp(-(bump.x(i) * bump.x(i) + bump.y(j) * bump.y(j)) / (2 * 0.15 * 0.15)));
      plane.at(i, j) = static_cast<float>(plane_z(plane.x(i), plane.y(j)));
    }
  Heightmap blurred = bump;  // the bump through one [1 2 1] / 4 pass along x, then along y
  for (int pass = 0; pass < 2; ++pass) {
    const Heightmap in = blurred;
    for (int j = 1; j + 1 < in.ny; ++j)
      for (int i = 1; i + 1 < in.nx; ++i)
        blurred.at(i, j) = pass == 0 ? 0.25f * in.at(i - 1, j) + 0.5f * in.at(i, j) + 0.25f * in.at(i + 1, j)
                                     : 0.25f * in.at(i, j - 1) + 0.5f * in.at(i, j) + 0.25f * in.at(i, j + 1);
  }
  const auto peak_error = [&](const Heightmap& h) { return std::abs(h.at(h.nx / 2, h.ny / 2) - bump.at(bump.nx / 2, bump.ny / 2)); };
  const Heightmap sharp = sharpened(blurred, 1);
  EXPECT_GT(peak_error(blurred), 0.03);                     // the blur took a sixth of the bump's 0.2 m
  EXPECT_LT(peak_error(sharp), 0.4 * peak_error(blurred));  // sharpened: most of it is back
  EXPECT_GT(sharp.at(sharp.nx / 2, sharp.ny / 2), blurred.at(blurred.nx / 2, blurred.ny / 2));
  const Heightmap kept = sharpened(plane, 1);
  for (int j = 1; j + 1 < plane.ny; ++j)
    for (int i = 1; i + 1 < plane.nx; ++i) ASSERT_NEAR(kept.at(i, j), plane.at(i, j), 1e-5);
  EXPECT_EQ(sharpened(blurred, 0).z, blurred.z);
  for (double ok : {0.0, 1.0, 2.0}) EXPECT_NO_THROW(TrialRequest::validate_sharpen(ok, "dry_run_sharpen"));
  for (double bad : {-0.5, 2.5, std::nan("")}) EXPECT_THROW(TrialRequest::validate_sharpen(bad, "dry_run_sharpen"), InputError);
}

// With the sharpened heightmap a plan's dry runs run twice, the second ground only after the
// first passed in full: a wall on the second stops them half way, one on the first at once.
TEST(DryRun, SecondGroundIsDrivenOnlyAfterTheFirstPassedInFull) {
  const std::vector<Eigen::Vector2d> path{{-6, 0}, {6, 0}};
  const Heightmap open = grid(20, 0);
  const Heightmap wall = walled(grid(20, 0));
  const std::vector<HuskyParams> vehicles = dry_run_vehicles();
  EXPECT_EQ(dry_run({&open, &open}, path, vehicles, {}, {0.02}), 8);
  EXPECT_EQ(dry_run({&open, &wall}, path, vehicles, {}, {0.02}), 4);
  EXPECT_EQ(dry_run({&wall, &open}, path, vehicles, {}, {0.02}), 0);
  TrialRequest r;
  r.dry_run_start_offsets = {0.02, 0.05};
  r.dry_run_sharpen = 1;
  EXPECT_EQ(r.dry_runs(), 12);  // what a plan passing both grounds counts
}

// Every drive made: a failure no longer hides the drives after it, on its ground or the next,
// and the spot reported is where the first failure stopped.
TEST(DryRun, EveryDriveCountsThePassesAfterAFailure) {
  const std::vector<Eigen::Vector2d> path{{-6, 0}, {6, 0}};
  const Heightmap open = grid(20, 0);
  const Heightmap wall = walled(grid(20, 0));
  HuskyParams stalled;
  stalled.wheel_torque_limit = 0;
  const std::vector<HuskyParams> stall_first{stalled, HuskyParams{}};
  EXPECT_EQ(dry_run({&open}, path, stall_first, {}), 0);
  EXPECT_EQ(dry_run_every_drive({&open}, path, stall_first, {}), 1);  // the nominal Husky after it
  const std::vector<HuskyParams> vehicles = dry_run_vehicles();
  Eigen::Vector2d stopped(99, 99);
  EXPECT_EQ(dry_run_every_drive({&open, &open}, path, vehicles, {}, {0.02}, 0, &stopped), 8);
  EXPECT_DOUBLE_EQ(stopped.x(), 99) << "no failure, no spot";
  EXPECT_EQ(dry_run({&wall, &open}, path, vehicles, {}, {0.02}), 0);
  EXPECT_EQ(dry_run_every_drive({&wall, &open}, path, vehicles, {}, {0.02}, 0, &stopped), 4);  // the open ground's
  EXPECT_LT(stopped.x(), 0.3) << "the first failure's spot: at the wall";
  EXPECT_GT(stopped.x(), -1.5);
  // A trench beside the start: the left start drops in alone, and the right one still counts.
  const Heightmap trench = trench_beside_start(1);
  EXPECT_EQ(dry_run({&trench}, path, vehicles, {}, {0.3}), 2);
  EXPECT_EQ(dry_run_every_drive({&trench}, path, vehicles, {}, {0.3}), 3);
  TrialRequest r;
  EXPECT_FALSE(r.dry_run_every_drive);  // today's dry runs by default
}

PlanningClient::Plan plan_of(const std::string& outcome, double x, double ms) {
  PlanningClient::Plan p;
  p.outcome = outcome;
  p.planning_ms = ms;
  p.wall_ms = ms + 1;
  if (outcome == "SUCCESS") p.waypoints = {{0, 0, 0}, {x, 1, 0}};
  return p;
}

TEST(DryRun, TrialDrivesTheFirstPlanThatPassesOrTheOneThatPassedMost) {
  int asked = 0, dry = 0;
  // No dry runs: the paper's trial, one plan, never dry-run.
  PlanChoice c = choose_plan(0, 2, [&](int k) { ++asked; return plan_of("SUCCESS", k, 10); },
                             [&](const std::vector<Eigen::Vector2d>&) { ++dry; return 0; });
  EXPECT_EQ(asked, 1);
  EXPECT_EQ(dry, 0);
  EXPECT_EQ(c.plans, 1);
  EXPECT_EQ(c.driven_plan, 1);
  EXPECT_EQ(c.dry_runs_passed, -1);
  ASSERT_TRUE(c.driven);
  EXPECT_DOUBLE_EQ(c.path.back().x(), 0);

  // The plan's path x says how many dry runs it passes.
  const auto passes = [](const std::vector<Eigen::Vector2d>& xy) { return static_cast<int>(xy.back().x()) % 10; };
  const std::vector<int> first_fails{0, 2, 2};
  c = choose_plan(3, 2, [&](int k) { return plan_of("SUCCESS", first_fails[k], 10); }, passes);
  EXPECT_EQ(c.plans, 2);  // stops at the first that passes both
  EXPECT_EQ(c.driven_plan, 2);
  EXPECT_EQ(c.dry_runs_passed, 2);
  EXPECT_DOUBLE_EQ(c.pt_ms, 20);
  EXPECT_DOUBLE_EQ(c.wall_ms, 22);

  const std::vector<int> none_pass{1, 0, 1};
  c = choose_plan(3, 2, [&](int k) { return plan_of("SUCCESS", none_pass[k], 5); }, passes);
  EXPECT_EQ(c.plans, 3);
  EXPECT_EQ(c.driven_plan, 1);  // the first of those that passed most
  EXPECT_EQ(c.dry_runs_passed, 1);
  EXPECT_DOUBLE_EQ(c.pt_ms, 15);

  c = choose_plan(3, 2, [&](int k) { return k == 0 ? plan_of("NO_PATH", 0, 7) : plan_of("SUCCESS", 2, 3); }, passes);
  EXPECT_EQ(c.driven_plan, 2);  // a failed plan is skipped
  EXPECT_DOUBLE_EQ(c.pt_ms, 10);
  c = choose_plan(2, 2, [&](int k) { return plan_of(k == 0 ? "NO_PATH" : "TIMED_OUT", 0, 1); }, passes);
  EXPECT_FALSE(c.driven);
  ASSERT_TRUE(c.first_failed);
  EXPECT_EQ(c.first_failed->outcome, "NO_PATH");
  EXPECT_EQ(c.plans, 2);
}

TEST(DryRun, ACautiousReplanIsAskedFirstAndTheSlotsOwnWhereItFindsNone) {
  std::vector<bool> asked;
  const auto ask = [&](const std::string& cautious_outcome) {
    return [&asked, cautious_outcome](bool cautious) {
      asked.push_back(cautious);
      return cautious ? plan_of(cautious_outcome, 5, 30) : plan_of("SUCCESS", 7, 4);
    };
  };
  PlanningClient::Plan p = cautious_first(ask("SUCCESS"));
  EXPECT_EQ(asked, std::vector<bool>{true});  // the cautious plan, the own never asked
  EXPECT_TRUE(p.cautious);
  EXPECT_DOUBLE_EQ(p.waypoints.back().x(), 5);
  EXPECT_DOUBLE_EQ(p.planning_ms, 30);
  asked.clear();
  p = cautious_first(ask("NO_PATH"));
  EXPECT_EQ(asked, (std::vector<bool>{true, false}));
  EXPECT_FALSE(p.cautious);
  EXPECT_EQ(p.outcome, "SUCCESS");
  EXPECT_DOUBLE_EQ(p.waypoints.back().x(), 7);
  EXPECT_DOUBLE_EQ(p.planning_ms, 34);  // both asks' time
  EXPECT_DOUBLE_EQ(p.wall_ms, 36);

  // The cautious request: the vehicle's four limits and clearance, no capability search.
  VehicleModel strict;
  strict.roll_limit = 0.3, strict.pitch_min = -0.2, strict.pitch_max = 0.25, strict.roughness_limit = 0.05,
  strict.ground_clearance = 0.07;
  TrialRequest named;
  named.server_profile = "husky";
  named.vehicle_fields = {{"ta_cost_limit", 0.9}};
  const TrialRequest c = cautious_request(named, strict);
  EXPECT_TRUE(c.no_capability_search);
  EXPECT_EQ(c.server_profile, "husky");
  EXPECT_FALSE(c.vehicle);
  const std::vector<std::pair<std::string, double>> fields{{"ta_cost_limit", 0.9},  {"roll_limit", 0.3},
                                                           {"pitch_min", -0.2},      {"pitch_max", 0.25},
                                                           {"roughness_limit", 0.05}, {"ground_clearance", 0.07}};
  EXPECT_EQ(c.vehicle_fields, fields);
  TrialRequest own;
  own.vehicle = VehicleModel{};
  own.vehicle->drift_margin = 0.1;
  const TrialRequest d = cautious_request(own, strict);
  ASSERT_TRUE(d.vehicle);
  EXPECT_DOUBLE_EQ(d.vehicle->roll_limit, 0.3);
  EXPECT_DOUBLE_EQ(d.vehicle->pitch_min, -0.2);
  EXPECT_DOUBLE_EQ(d.vehicle->pitch_max, 0.25);
  EXPECT_DOUBLE_EQ(d.vehicle->roughness_limit, 0.05);
  EXPECT_DOUBLE_EQ(d.vehicle->ground_clearance, 0.07);
  EXPECT_DOUBLE_EQ(d.vehicle->drift_margin, 0.1);  // the rest of its vehicle kept
  EXPECT_TRUE(d.vehicle_fields.empty());

  EXPECT_THROW(TrialRequest::validate_cautious_margin(1.2, "dry_run_cautious_margin"), InputError);
  EXPECT_THROW(TrialRequest::validate_cautious_margin(-0.1, "dry_run_cautious_margin"), InputError);
  EXPECT_THROW(TrialRequest::validate_cautious_margin(NAN, "dry_run_cautious_margin"), InputError);
  EXPECT_NO_THROW(TrialRequest::validate_cautious_margin(0, "dry_run_cautious_margin"));
  EXPECT_NO_THROW(TrialRequest::validate_cautious_margin(0.8, "dry_run_cautious_margin"));
  EXPECT_FALSE(TrialRequest{}.dry_run_cautious_vehicle);  // off by default
}

TEST(DryRun, AFailedDryRunKeepsTheNextPlansOutOfWhereItStopped) {
  Mission m;
  m.sx = -10, m.sy = 0, m.gx = 10, m.gy = 0;
  const auto zone = dry_run_keep_out_zone({2, 1}, m, 1.5);
  ASSERT_TRUE(zone);
  EXPECT_DOUBLE_EQ(zone->x, 2);
  EXPECT_DOUBLE_EQ(zone->y, 1);
  EXPECT_DOUBLE_EQ(zone->radius, 1.5);
  EXPECT_FALSE(dry_run_keep_out_zone({2, 1}, m, 0)) << "radius 0: no zones";
  // Near the start or the goal a zone would leave the plan nowhere to start or end.
  EXPECT_FALSE(dry_run_keep_out_zone({-8, 0.5}, m, 1.5));
  EXPECT_FALSE(dry_run_keep_out_zone({8.2, 0}, m, 1.5));
  EXPECT_TRUE(dry_run_keep_out_zone({7.5, 0}, m, 1.5));
  EXPECT_THROW(TrialRequest::validate_keep_out(6, "dry_run_keep_out"), InputError);
  EXPECT_THROW(TrialRequest::validate_keep_out(-0.1, "dry_run_keep_out"), InputError);
}

}  // namespace
}  // namespace muons::sim
