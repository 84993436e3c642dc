#include "muons/planner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "muons/error.hpp"
#include "muons/plan_json.hpp"
#include "test_maps.hpp"

namespace muons {
namespace {

// Flat ground with a 6 m Gaussian hill (sigma 3 m) at the origin: between 1.6 and 4.8 m
// from its top the slope exceeds 42 deg, beyond both the descent limit and any heading that
// keeps climb and roll within their limits, so a path must go around it.
std::shared_ptr<const TerrainMap> hill_map() {
  static auto map = test::heightfield_map(-20, -12, 20, 12, [](double x, double y) {
    return 6.0 * std::exp(-(x * x + y * y) / (2 * 9.0));
  });
  return map;
}

// A 1.2 m wall along x = 0; gap_lo < y < gap_hi is open (no gap when gap_lo >= gap_hi).
std::shared_ptr<const TerrainMap> wall_map(double gap_lo, double gap_hi) {
  return test::heightfield_map(-12, -10, 12, 10, [=](double x, double y) {
    return (std::abs(x) < 0.25 && !(y > gap_lo && y < gap_hi)) ? 1.2 : 0.0;
  });
}

PlanRequest request(double sx, double sy, double gx, double gy, const char* preset = "PS3", uint64_t seed = 1) {
  PlanRequest r;
  r.start = {sx, sy};
  r.goal = {gx, gy};
  r.params = *find_parameter_set(preset);
  r.seed = seed;
  return r;
}

// Every waypoint passes TA at its reported heading and every segment the edge check.
void expect_valid(const std::shared_ptr<const TerrainMap>& map, const PlanResult& res) {
  const TerrainAssessor ta(map, VehicleModel{});
  for (std::size_t i = 0; i < res.waypoints.size(); ++i) {
    const Pose& w = res.waypoints[i];
    const Assessment a = ta.assess(w.x, w.y, w.yaw, w.z + 0.5);
    EXPECT_TRUE(a.traversable) << "waypoint " << i << ": " << ta_reason_name(a.reason);
    EXPECT_NEAR(a.pose.roll, w.roll, 1e-6);
    EXPECT_NEAR(a.pose.pitch, w.pitch, 1e-6);
  }
  EXPECT_EQ(first_invalid_segment(ta, res.waypoints, 0.25), -1);
}

double min_distance_to_origin(const std::vector<Pose>& path) {
  double best = 1e9;
  for (std::size_t i = 0; i + 1 < path.size(); ++i)
    for (int k = 0; k <= 20; ++k) {
      const double t = k / 20.0;
      best = std::min(best, std::hypot(path[i].x + t * (path[i + 1].x - path[i].x),
                                       path[i].y + t * (path[i + 1].y - path[i].y)));
    }
  return best;
}

TEST(Planner, RoutesAroundAHillThatViolatesPitch) {
  auto map = hill_map();
  for (const char* preset : {"PS3", "PS13", "PS18", "DoPC"}) {
    const PlanResult res = plan(map, request(-15, 0, 15, 0, preset, 3));
    ASSERT_EQ(res.outcome, PlanOutcome::Success) << preset << ": " << res.message;
    ASSERT_GE(res.waypoints.size(), 3u);
    EXPECT_NEAR(res.waypoints.front().x, -15, 1e-9);
    EXPECT_NEAR(res.waypoints.back().x, 15, 1e-9);
    EXPECT_GT(min_distance_to_origin(res.waypoints), 4.0) << preset;  // stays off the steep flanks
    EXPECT_GT(res.path_length, 30.0);
    EXPECT_LT(res.path_length, 45.0) << preset;
    ASSERT_EQ(res.phases.size(), 3u);
    EXPECT_EQ(res.phases[0].exit, "joined");
    // RRT* shortens what Bi-RRT found.
    EXPECT_LE(res.phases[1].path_length, res.phases[0].path_length + 1e-9) << preset;
    expect_valid(map, res);
  }
}

TEST(Planner, ThreadsTheGapInAWall) {
  auto map = wall_map(2.0, 4.5);
  const PlanResult res = plan(map, request(-8, -3, 8, -3));
  ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  expect_valid(map, res);
  bool crossed = false;
  for (std::size_t i = 0; i + 1 < res.waypoints.size(); ++i) {
    const Pose &a = res.waypoints[i], &b = res.waypoints[i + 1];
    if ((a.x < 0) != (b.x < 0)) {
      const double y = a.y + (b.y - a.y) * (0 - a.x) / (b.x - a.x);
      EXPECT_GT(y, 2.0);
      EXPECT_LT(y, 4.5);
      crossed = true;
    }
  }
  EXPECT_TRUE(crossed);
}

TEST(Planner, ReportsNoPathInBoundedTimeWhenARidgeBlocksTheWay) {
  auto map = wall_map(0, 0);
  PlanRequest req = request(-8, 0, 8, 0);
  const auto t0 = std::chrono::steady_clock::now();
  const PlanResult res = plan(map, req);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(res.outcome, PlanOutcome::NoPath) << res.message;
  EXPECT_TRUE(res.waypoints.empty());
  ASSERT_EQ(res.phases.size(), 1u);
  EXPECT_EQ(res.phases[0].iterations, req.options.birrt_max_iterations);
  EXPECT_LT(s, 30.0);
  // Why: the start's tree stopped at the wall (x = -0.25 is its face; a footprint reaches
  // half a vehicle length from its centre), the goal's tree on the other side, and the wall
  // is what blocked them most often.
  ASSERT_TRUE(res.frontier);
  const SearchFrontier& f = *res.frontier;
  EXPECT_LT(f.nearest_to_goal.x, -0.25);
  EXPECT_GT(f.nearest_to_goal.x, -2.0);
  EXPECT_NEAR(f.distance_to_goal, std::hypot(8 - f.nearest_to_goal.x, f.nearest_to_goal.y), 1e-9);
  EXPECT_GT(f.nearest_to_start.x, 0.25);
  EXPECT_LT(f.nearest_to_start.x, 2.0);
  EXPECT_GT(f.gap, 0.5);  // the wall and a footprint's half-length either side of it
  EXPECT_LT(f.gap, 4.0);
  // Where they came nearest: a vertex of each tree, one on either side of the wall, gap apart.
  EXPECT_LT(f.gap_start.x, -0.25);
  EXPECT_GT(f.gap_goal.x, 0.25);
  EXPECT_NEAR(std::hypot(f.gap_goal.x - f.gap_start.x, f.gap_goal.y - f.gap_start.y), f.gap, 1e-9);
  EXPECT_NE(res.message.find("of each other (at "), std::string::npos) << res.message;
  EXPECT_GT(f.start_tree_vertices, 10);
  EXPECT_GT(f.goal_tree_vertices, 10);
  ASSERT_FALSE(f.blocked_by.empty());
  EXPECT_EQ(f.blocked_by[0].first, "obstacle") << res.message;
  for (std::size_t i = 1; i < f.blocked_by.size(); ++i) EXPECT_LE(f.blocked_by[i].second, f.blocked_by[i - 1].second);
  EXPECT_NE(res.message.find("blocked by obstacle"), std::string::npos) << res.message;
  // A plan that finds its path says nothing of a frontier.
  EXPECT_FALSE(plan(wall_map(2.0, 4.5), request(-8, -3, 8, -3)).frontier);
}

// The cap is for a map the size of the study's (100 m x 100 m) and a Husky-sized footprint;
// with birrt_scale_with_map a map holding more footprints gets proportionally more.
TEST(Planner, TheBiRrtCapGrowsWithMapsThatHoldMoreFootprints) {
  PlanOptions o;
  o.birrt_max_iterations = 2000;
  const VehicleModel husky, rover = [] {
    VehicleModel v;
    v.length = 3.0;
    v.width = 2.7;
    return v;
  }();
  const auto square = [](float side) { return Bounds{{0, 0, 0}, {side, side, 1}}; };
  EXPECT_EQ(o.birrt_cap(square(1000), husky), 2000);  // the paper's: fixed
  o.birrt_scale_with_map = true;
  EXPECT_EQ(o.birrt_cap(square(100), husky), 2000);
  EXPECT_EQ(o.birrt_cap(square(40), husky), 2000);     // never fewer
  EXPECT_EQ(o.birrt_cap(Bounds{{0, 0, 0}, {200, 100, 1}}, husky), 4000);
  EXPECT_EQ(o.birrt_cap(square(300), husky), 18000);
  // A rover's footprint is 12 Husky footprints: a 300 m map holds fewer of them than 100 m
  // holds Husky footprints.
  EXPECT_EQ(o.birrt_cap(square(300), rover), 2000);
  EXPECT_EQ(o.birrt_cap(square(1000), rover), static_cast<int>(std::round(2000 * 100 * (0.99 * 0.68) / (3.0 * 2.7))));
  o.birrt_max_iterations = 200000;
  EXPECT_EQ(o.birrt_cap(square(1000), husky), PlanOptions::kMaxBirrtIterations);

  // In a plan: a 140 x 80 m map cut by a wall reports the grown cap.
  auto map = test::heightfield_map(
      -70, -40, 70, 40, [](double x, double) { return std::abs(x) < 0.6 ? 1.2 : 0.0; }, 0.25);
  PlanRequest req = request(-8, 0, 8, 0);
  req.options.birrt_max_iterations = 2000;
  req.options.birrt_scale_with_map = true;
  const Bounds& b = map->bounds();
  const int grown = static_cast<int>(std::round(2000 * (b.max.x() - b.min.x()) * (b.max.y() - b.min.y()) / 1e4));
  ASSERT_GT(grown, 2000);
  const PlanResult res = plan(map, req);
  EXPECT_EQ(res.outcome, PlanOutcome::NoPath) << res.message;
  ASSERT_EQ(res.phases.size(), 1u);
  EXPECT_EQ(res.phases[0].iterations, grown);
  EXPECT_NE(res.message.find("within " + std::to_string(grown) + " iterations"), std::string::npos) << res.message;
}

// A field strewn with rocks (0.4 m, on a jittered 1.7 m lattice): short edges find their way
// between them, but an edge as long as PS14's 2.83 m step rarely misses them all.
double rock_field(double x, double y) {
  constexpr double kLattice = 1.7;
  double h = 0;
  const int ci = static_cast<int>(std::floor(x / kLattice)), cj = static_cast<int>(std::floor(y / kLattice));
  for (int i = ci - 1; i <= ci + 1; ++i)
    for (int j = cj - 1; j <= cj + 1; ++j) {
      const uint32_t hsh = static_cast<uint32_t>(i * 73856093) ^ static_cast<uint32_t>(j * 19349663);
      const double rx = kLattice * (i + (hsh % 1000) / 1000.0), ry = kLattice * (j + ((hsh / 1000) % 1000) / 1000.0);
      if (std::hypot(x - rx, y - ry) < 0.2) h = 0.4;
    }
  if (std::hypot(x + 11, y + 5) < 1.5 || std::hypot(x - 11, y - 5) < 1.5) h = 0;  // the endpoints' ground
  return h;
}

TEST(Planner, PartialExtensionsGrowTheTreesThroughClutterInFewerIterations) {
  static auto map = test::heightfield_map(-14, -8, 14, 8, rock_field);
  int paper_iterations = 0, partial_iterations = 0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    PlanRequest req = request(-11, -5, 11, 5, "PS14", seed);  // r_exp^bi-rrt 2.83 m
    const PlanResult paper = plan(map, req);
    ASSERT_EQ(paper.outcome, PlanOutcome::Success) << "seed " << seed << ": " << paper.message;
    paper_iterations += paper.phases[0].iterations;
    req.options.partial_extensions = true;
    const PlanResult res = plan(map, req);
    ASSERT_EQ(res.outcome, PlanOutcome::Success) << "seed " << seed << ": " << res.message;
    expect_valid(map, res);
    partial_iterations += res.phases[0].iterations;
  }
  // The paper's Bi-RRT needs ~1,700 iterations here; keeping blocked extensions' beginnings
  // about half as many.
  EXPECT_LT(partial_iterations, 0.7 * paper_iterations) << partial_iterations << " against " << paper_iterations;
}

TEST(Planner, SameSeedSamePath) {
  auto map = hill_map();
  const PlanResult a = plan(map, request(-15, 2, 15, -1, "PS13", 42));
  const PlanResult b = plan(map, request(-15, 2, 15, -1, "PS13", 42));
  const PlanResult c = plan(map, request(-15, 2, 15, -1, "PS13", 43));
  ASSERT_EQ(a.outcome, PlanOutcome::Success);
  ASSERT_EQ(a.waypoints.size(), b.waypoints.size());
  for (std::size_t i = 0; i < a.waypoints.size(); ++i) {
    EXPECT_EQ(a.waypoints[i].x, b.waypoints[i].x);
    EXPECT_EQ(a.waypoints[i].y, b.waypoints[i].y);
    EXPECT_EQ(a.waypoints[i].z, b.waypoints[i].z);
  }
  bool differs = a.waypoints.size() != c.waypoints.size();
  for (std::size_t i = 0; !differs && i < a.waypoints.size(); ++i) differs = a.waypoints[i].y != c.waypoints[i].y;
  EXPECT_TRUE(differs) << "a different seed should explore differently";
}

TEST(Planner, ConcurrentPlansOnOneMapMatchSequentialOnes) {
  auto map = hill_map();
  const PlanResult reference = plan(map, request(-15, 3, 15, -2, "DoPC", 9));
  ASSERT_EQ(reference.outcome, PlanOutcome::Success);
  std::vector<PlanResult> results(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) threads.emplace_back([&, t] { results[t] = plan(map, request(-15, 3, 15, -2, "DoPC", 9)); });
  for (auto& th : threads) th.join();
  for (const PlanResult& r : results) {
    ASSERT_EQ(r.waypoints.size(), reference.waypoints.size());
    for (std::size_t i = 0; i < r.waypoints.size(); ++i) {
      EXPECT_EQ(r.waypoints[i].x, reference.waypoints[i].x);
      EXPECT_EQ(r.waypoints[i].y, reference.waypoints[i].y);
    }
  }
}

TEST(Planner, CancellationStopsWithin50ms) {
  auto map = wall_map(0, 0);  // no path: the planner would run to its iteration cap
  PlanRequest req = request(-8, 0, 8, 0, "PS18");
  req.options.birrt_max_iterations = 100000000;
  std::atomic<bool> cancel{false};
  std::chrono::steady_clock::time_point cancelled_at;
  std::thread canceller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    cancelled_at = std::chrono::steady_clock::now();
    cancel = true;
  });
  const PlanResult res = plan(map, req, &cancel);
  const auto returned_at = std::chrono::steady_clock::now();
  canceller.join();
  EXPECT_EQ(res.outcome, PlanOutcome::Cancelled);
  const double latency_ms = std::chrono::duration<double, std::milli>(returned_at - cancelled_at).count();
  EXPECT_LT(latency_ms, 50.0);
}

TEST(Planner, DeadlineStopsWithin50ms) {
  auto map = wall_map(0, 0);
  PlanRequest req = request(-8, 0, 8, 0, "PS18");
  req.options.birrt_max_iterations = 100000000;
  req.options.time_budget_s = 0.2;
  const PlanResult res = plan(map, req);
  EXPECT_EQ(res.outcome, PlanOutcome::TimedOut);
  EXPECT_GE(res.time_ms, 200.0);
  EXPECT_LT(res.time_ms, 250.0);
}

TEST(Planner, DeadlineInALaterPhaseKeepsTheBestPathSoFar) {
  auto map = hill_map();
  PlanRequest req = request(-15, 0, 15, 0, "PS18", 3);
  req.params.n_max_avg = 1e9;  // RRT* never converges: only the deadline ends it
  req.options.rrtstar_max_iterations = 100000000;
  req.options.time_budget_s = 0.3;
  const PlanResult res = plan(map, req);
  ASSERT_EQ(res.outcome, PlanOutcome::TimedOut) << res.message;
  EXPECT_LT(res.time_ms, 350.0);
  ASSERT_GE(res.waypoints.size(), 2u);
  ASSERT_EQ(res.phases.size(), 2u);
  EXPECT_EQ(res.phases[1].exit, "stopped");
  expect_valid(map, res);
}

TEST(Planner, UntraversableOrOffMapEndpointsAreOutcomes) {
  auto map = hill_map();
  PlanResult r = plan(map, request(3, 0, 15, 0));  // on the steepest flank, facing down it
  EXPECT_EQ(r.outcome, PlanOutcome::StartUntraversable);
  EXPECT_NE(r.message.find("pitch"), std::string::npos) << r.message;
  ASSERT_TRUE(r.start_assessment);
  EXPECT_EQ(r.start_assessment->reason, TaReason::Pitch);
  // The nearest pose on the start's level that passes, with the start's heading: down the
  // flank, where it is gentler, within 3 m; said in the message too.
  ASSERT_TRUE(r.nearest_passing) << r.message;
  const double moved = std::hypot(r.nearest_passing->x - 3, r.nearest_passing->y);
  EXPECT_GT(moved, 0.05);
  EXPECT_LE(moved, PlanResult::kNearestPassingRadius + 1e-9);
  const TerrainAssessor ta(map, VehicleModel{});
  EXPECT_TRUE(ta.assess(r.nearest_passing->x, r.nearest_passing->y, 0.0).traversable);
  EXPECT_NE(r.message.find("the nearest pose that passes is"), std::string::npos) << r.message;
  EXPECT_EQ(plan(map, request(-15, 0, 0, 3)).outcome, PlanOutcome::GoalUntraversable);
  EXPECT_EQ(plan(map, request(-30, 0, 15, 0)).outcome, PlanOutcome::StartOffMap);
  EXPECT_EQ(plan(map, request(-15, 0, 15, 40)).outcome, PlanOutcome::GoalOffMap);
  EXPECT_EQ(plan(map, request(-15, 0, 19.9, 0)).outcome, PlanOutcome::GoalUntraversable);  // at the map edge
}

TEST(Planner, BadRequestsNameTheField) {
  auto map = hill_map();
  const auto field_of = [&](PlanRequest r) {
    try {
      plan(map, r);
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string("none");
  };
  PlanRequest r = request(-15, 0, 15, 0);
  r.params.alpha = 2;
  EXPECT_EQ(field_of(r), "alpha");
  r = request(-15, 0, 15, 0);
  r.params.delta_min = r.params.delta_max * 2;
  EXPECT_EQ(field_of(r), "delta_min");
  r = request(NAN, 0, 15, 0);
  EXPECT_EQ(field_of(r), "start");
  r = request(-15, 0, 15, 0);
  r.goal.yaw = INFINITY;
  EXPECT_EQ(field_of(r), "goal.yaw");
  r = request(-15, 0, 15, 0);
  r.options.edge_spacing = 0;
  EXPECT_EQ(field_of(r), "options.edge_spacing");
  r = request(-15, 0, 15, 0);
  r.vehicle.width = 0;
  EXPECT_EQ(field_of(r), "vehicle.width");
}

// Kerbs 0.3 m high and 0.2 m wide across the map, each open at alternate ends: a slalom.
std::shared_ptr<const TerrainMap> kerb_map() {
  static auto map = test::heightfield_map(-18, -8, 18, 8, [](double x, double y) {
    for (int i = -3; i <= 3; ++i) {
      const double kx = 4.0 * i;
      const bool open = (i % 2 == 0) ? y > 4.5 : y < -4.5;
      if (std::abs(x - kx) < 0.1 && !open) return 0.3;
    }
    return 0.0;
  });
  return map;
}

TEST(Planner, EdgeChecksKeepPathsOffTerrainBetweenWaypoints) {
  auto map = kerb_map();
  const TerrainAssessor ta(map, VehicleModel{});
  int paper_crossings = 0;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    PlanRequest req = request(-16, 0, 16, 0, "PS14", seed);  // PS14: the longest Bi-RRT steps
    const PlanResult checked = plan(map, req);
    ASSERT_EQ(checked.outcome, PlanOutcome::Success) << "seed " << seed << ": " << checked.message;
    expect_valid(map, checked);
    ASSERT_TRUE(checked.path_terrain);
    EXPECT_EQ(checked.path_terrain->failing_edges, 0);
    req.options.check_edges = false;
    const PlanResult paper = plan(map, req);
    if (paper.outcome == PlanOutcome::Success && first_invalid_segment(ta, paper.waypoints, 0.25) >= 0) {
      ++paper_crossings;
      ASSERT_TRUE(paper.path_terrain);
      const PathTerrain& t = *paper.path_terrain;
      EXPECT_GE(t.failing_edges, 1) << "seed " << seed << ": the path's TA must see the crossing";
      // Each failing edge is counted under the reason it failed for, most frequent first.
      int counted = 0;
      for (std::size_t i = 0; i < t.failing_by.size(); ++i) {
        EXPECT_NE(t.failing_by[i].first, "traversable");
        if (i > 0) {
          EXPECT_LE(t.failing_by[i].second, t.failing_by[i - 1].second);
        }
        counted += t.failing_by[i].second;
      }
      EXPECT_EQ(counted, t.failing_edges);
      EXPECT_EQ(t.failing_beside, 0);  // no drift margin: every failure is the pose's own
    }
  }
  EXPECT_GE(paper_crossings, 2) << "waypoint-only checks should let edges cross kerbs";
}

// The path's TA (PlanResult::path_terrain) measures the ground the path drives: across a
// plane tilted 0.2 rad sideways a path heading along the contour has roll 0.2 at every sample.
TEST(Planner, ThePathsTerrainSaysHowNearTheLimitsItDrives) {
  constexpr double kTilt = 0.2;
  auto map = test::heightfield_map(-12, -6, 12, 6, [](double, double y) { return std::tan(kTilt) * y; });
  const PlanResult res = plan(map, request(-8, 0, 8, 0));
  ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  ASSERT_TRUE(res.path_terrain);
  const PathTerrain& t = *res.path_terrain;
  const VehicleModel v;
  // Every edge_spacing m of a path at least as long as its 16 m straight line, both ends.
  EXPECT_GE(t.samples, static_cast<int>(res.path_length / 0.25));
  EXPECT_LE(t.samples, static_cast<int>(res.path_length / 0.25) + 2 * static_cast<int>(res.waypoints.size()));
  EXPECT_EQ(t.failing_edges, 0);
  // A heading psi off the contour turns roll into pitch (roll ~ tilt cos psi, pitch ~ tilt
  // sin psi), and near the contour that costs more: the contour's cost is the least a sample
  // may have, and paths keep near the line.
  const double contour = kTilt / v.roll_limit / 3;
  EXPECT_GE(t.mean_ta_cost, 0.99 * contour);
  EXPECT_GE(t.max_ta_cost, t.mean_ta_cost);
  EXPECT_LE(t.max_ta_cost, 1.2 * contour);
  const Pose& h = t.hardest.pose;
  EXPECT_NEAR(std::abs(h.roll), kTilt * std::abs(std::cos(h.yaw)), 0.005);
  EXPECT_NEAR(std::abs(h.pitch), kTilt * std::abs(std::sin(h.yaw)), 0.005);
  EXPECT_LT(t.hardest.roughness, 0.01);
  // On level ground nothing is near a limit.
  const PlanResult flat = plan(test::heightfield_map(-12, -6, 12, 6, [](double, double) { return 0.0; }),
                               request(-8, 0, 8, 0));
  ASSERT_TRUE(flat.path_terrain);
  EXPECT_LT(flat.path_terrain->max_ta_cost, 0.01);
}

// assess_path checks any path as plans are checked, in the map file's coordinates: the same
// figures as the plan's own path_terrain, on a map far from the origin too.
TEST(Planner, AGivenPathIsAssessedAsThePlansOwn) {
  const Eigen::Vector3d origin(431000, 4512000, 1200);
  constexpr double kTilt = 0.2;
  auto points = synthetic::sample_heightfield(-12, -6, 12, 6, 0.1, [](double, double y) { return std::tan(kTilt) * y; }, 1);
  auto map = TerrainMap::build(std::move(points), {}, origin);
  PlanRequest req = request(origin.x() - 8, origin.y(), origin.x() + 8, origin.y());
  const PlanResult res = plan(map, req);
  ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  const TerrainAssessor ta(map, req.vehicle);
  const PathTerrain again = assess_path(ta, res.waypoints, req.options.edge_spacing);
  EXPECT_EQ(again.samples, res.path_terrain->samples);
  EXPECT_EQ(again.failing_edges, 0);
  EXPECT_NEAR(again.max_ta_cost, res.path_terrain->max_ta_cost, 1e-9);
  EXPECT_NEAR(again.hardest.pose.x, res.path_terrain->hardest.pose.x, 1e-6);
  EXPECT_NEAR(again.hardest.pose.z, origin.z(), 2.0);
  // A path read from JSON without z (a bare array): the top surface under each waypoint.
  const std::vector<NamedPath> read = read_paths_json(
      "[[430992, 4512000], [431004, 4512000], [431030, 4512000]]", "hand.json");
  ASSERT_EQ(read.size(), 1u);
  EXPECT_TRUE(std::isnan(read[0].waypoints[0].z));
  const PathTerrain hand = assess_path(ta, read[0].waypoints, 0.25);
  EXPECT_EQ(hand.failing_edges, 1) << "the last edge runs off the map";
  ASSERT_EQ(hand.failing_by.size(), 1u);
  EXPECT_EQ(hand.failing_by[0], std::make_pair(std::string("hole"), 1));  // the footprint overhangs the edge
  EXPECT_TRUE(again.failing_by.empty());
  // Along the map's edge, 1 m inside it, the vehicle passes; displaced 1.5 m outwards (a
  // drift margin) it is off the map: each edge fails beside the pose, not at it.
  VehicleModel drifting = req.vehicle;
  drifting.drift_margin = 1.5;
  const TerrainAssessor beside(map, drifting);
  const std::vector<NamedPath> along = read_paths_json("[[430994, 4512005], [430998, 4512005], [431002, 4512005]]", "along.json");
  const PathTerrain plain = assess_path(ta, along[0].waypoints, 0.25);
  EXPECT_EQ(plain.failing_edges, 0);
  const PathTerrain drifted = assess_path(beside, along[0].waypoints, 0.25);
  EXPECT_EQ(drifted.failing_edges, 2);
  EXPECT_EQ(drifted.failing_beside, 2);
  int counted = 0;
  for (const auto& [reason, n] : drifted.failing_by) counted += n;
  EXPECT_EQ(counted, 2);
  EXPECT_GE(hand.samples, static_cast<int>(12 / 0.25));
  EXPECT_NEAR(std::abs(hand.hardest.pose.roll), kTilt, 0.01);  // along the contour
  EXPECT_THROW(assess_path(ta, read[0].waypoints, 0), InputError);
  EXPECT_THROW(read_paths_json("[[1, 2, 3, 4]]", "four.json"), InputError);
}

}  // namespace
}  // namespace muons
