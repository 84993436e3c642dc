// Endpoints on multi-level maps and the goal tolerance. Paths are checked against the
// generator's geometry (which levels exist at each xy), not against TA itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "muons/error.hpp"
#include "muons/planner.hpp"
#include "muons/synthetic_terrain.hpp"
#include "test_maps.hpp"

namespace muons {
namespace {

// A bridge: a 8 x 4 m deck at z = 3 over flat ground (the ground continues under it), with
// a 15 m ramp (11 deg) at each end of the deck along x. The ramps are solid embankments.
constexpr double kDeckZ = 3.0, kDeckHalfX = 4.0, kDeckHalfY = 2.0, kRampLen = 15.0;

bool on_ramp_xy(double x, double y) {
  return std::abs(y) <= kDeckHalfY && std::abs(x) > kDeckHalfX && std::abs(x) < kDeckHalfX + kRampLen;
}
double ramp_z(double x) { return kDeckZ * (kDeckHalfX + kRampLen - std::abs(x)) / kRampLen; }

// Every surface level at (x, y), as generated.
std::vector<double> levels(double x, double y) {
  if (on_ramp_xy(x, y)) return {ramp_z(x)};
  if (std::abs(x) <= kDeckHalfX && std::abs(y) <= kDeckHalfY) return {0.0, kDeckZ};
  return {0.0};
}

std::shared_ptr<const TerrainMap> bridge_map() {
  static auto map = [] {
    PointList pts = synthetic::sample_heightfield(-30, -22, 30, 22, 0.1, [](double x, double y) {
      return on_ramp_xy(x, y) ? ramp_z(x) : 0.0;
    });
    PointList deck = synthetic::sample_heightfield(-kDeckHalfX, -kDeckHalfY, kDeckHalfX, kDeckHalfY, 0.1,
                                                   [](double, double) { return kDeckZ; }, 2);
    pts.insert(pts.end(), deck.begin(), deck.end());
    return TerrainMap::build(std::move(pts));
  }();
  return map;
}

PlanRequest request(PlanEndpoint s, PlanEndpoint g, const char* preset, uint64_t seed) {
  PlanRequest r;
  r.start = s;
  r.goal = g;
  r.params = *find_parameter_set(preset);
  r.seed = seed;
  return r;
}

// Walks every segment every 0.1 m on the generated levels, always taking the level nearest
// the height reached so far: no step may exceed `max_step`, and each segment must arrive on
// the level of the waypoint it ends at.
void expect_continuous(const std::vector<Pose>& path, double max_step = 0.25) {
  ASSERT_GE(path.size(), 2u);
  const auto nearest = [](const std::vector<double>& ls, double z) {
    double best = ls[0];
    for (double l : ls)
      if (std::abs(l - z) < std::abs(best - z)) best = l;
    return best;
  };
  double z = nearest(levels(path[0].x, path[0].y), path[0].z);
  EXPECT_NEAR(z, path[0].z, 0.15) << "start";
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const Pose &a = path[i], &b = path[i + 1];
    const int n = std::max(1, static_cast<int>(std::ceil(std::hypot(b.x - a.x, b.y - a.y) / 0.1)));
    for (int k = 1; k <= n; ++k) {
      const double t = static_cast<double>(k) / n;
      const double next = nearest(levels(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)), z);
      ASSERT_LE(std::abs(next - z), max_step) << "segment " << i << " jumps from z " << z << " to " << next;
      z = next;
    }
    EXPECT_NEAR(z, b.z, 0.15) << "segment " << i << " arrives on another level than waypoint " << i + 1;
  }
}

struct DeckCase {
  const char* name;
  PlanEndpoint start, goal;
  double start_level, goal_level;
};

void PrintTo(const DeckCase& c, std::ostream* os) { *os << c.name; }

class DeckTest : public ::testing::TestWithParam<DeckCase> {};

TEST_P(DeckTest, PathsStayOnDrivableSurfaceAndEndOnTheRightLevel) {
  const DeckCase& c = GetParam();
  auto map = bridge_map();
  const TerrainAssessor ta(map, VehicleModel{});
  int planned = 0;
  for (const char* preset : {"PS3", "PS13", "PS5"})
    for (uint64_t seed : {1u, 2u, 3u}) {
      SCOPED_TRACE(std::string(c.name) + " " + preset + " seed " + std::to_string(seed));
      const PlanResult res = plan(map, request(c.start, c.goal, preset, seed));
      ASSERT_EQ(res.outcome, PlanOutcome::Success) << plan_outcome_name(res.outcome) << ": " << res.message;
      ++planned;
      EXPECT_NEAR(res.waypoints.front().z, c.start_level, 0.1);
      EXPECT_NEAR(res.waypoints.back().z, c.goal_level, 0.1);
      EXPECT_NEAR(res.waypoints.back().x, c.goal.x, 1e-6);
      EXPECT_NEAR(res.waypoints.back().y, c.goal.y, 1e-6);
      expect_continuous(res.waypoints);
      EXPECT_EQ(first_invalid_segment(ta, res.waypoints, 0.25), -1);
    }
  EXPECT_EQ(planned, 9);
}

INSTANTIATE_TEST_SUITE_P(
    Bridge, DeckTest,
    ::testing::Values(
        // onto the deck from the ground 15 m away: up a ramp, not straight up
        DeckCase{"onto", {0, -15, std::nullopt, std::nullopt}, {0, 0, kDeckZ, std::nullopt}, 0.0, kDeckZ},
        // off the deck onto the ground: down a ramp, not off the edge
        DeckCase{"off", {0, 0, kDeckZ, std::nullopt}, {0, -15, std::nullopt, std::nullopt}, kDeckZ, 0.0},
        // to the ground under the deck
        DeckCase{"under", {0, -15, std::nullopt, std::nullopt}, {1, 0, 0.0, std::nullopt}, 0.0, 0.0},
        // from ramp to ramp over the deck
        DeckCase{"over", {-16, 0, std::nullopt, std::nullopt}, {16, 0, std::nullopt, std::nullopt}, ramp_z(16),
                 ramp_z(16)}),
    [](const ::testing::TestParamInfo<DeckCase>& i) { return std::string(i.param.name); });

// The level-aware edge check itself: the ground under the deck does not reach the deck.
TEST(LevelCheck, EdgeMustArriveOnTheEndpointsLevel) {
  auto map = bridge_map();
  const TerrainAssessor ta(map, VehicleModel{});
  const Pose ground{0, -5, 0, 0, 0, M_PI / 2};
  EXPECT_TRUE(ta.check_edge(ground, 0, 0, 0.25, true, 0.0).ok);
  const EdgeCheck up = ta.check_edge(ground, 0, 0, 0.25, true, kDeckZ);
  EXPECT_FALSE(up.ok);
  EXPECT_EQ(up.failure.reason, TaReason::LevelChange);
  // Paper mode assesses b alone, found within the climb the vehicle could make from a: from
  // the ground under the deck that is the ground, not the deck.
  const Pose under{0, -1.5, 0, 0, 0, M_PI / 2};
  EXPECT_FALSE(ta.check_edge(under, 0, 0, 0.25, false, kDeckZ).ok);
  EXPECT_TRUE(ta.check_edge(under, 0, 0, 0.25, false, 0.0).ok);
}

// Flat 30 x 20 m ground at z = 0 with a 0.5 m block (a rock) and a 1.5 m round hole in the scan.
constexpr double kRockX = 8, kRockY = 0, kHoleX = 8, kHoleY = 6;
std::shared_ptr<const TerrainMap> tolerance_map() {
  static auto map = [] {
    PointList pts = synthetic::sample_heightfield(-15, -10, 15, 10, 0.1, [](double x, double y) {
      return (std::abs(x - kRockX) < 0.2 && std::abs(y - kRockY) < 0.2) ? 0.5 : 0.0;
    });
    PointList kept;
    for (const Point& p : pts)
      if (std::hypot(p.x() - kHoleX, p.y() - kHoleY) > 1.5) kept.push_back(p);
    return TerrainMap::build(std::move(kept));
  }();
  return map;
}

TEST(GoalTolerance, RoughGoalGivesWayToTheNearestTraversablePose) {
  auto map = tolerance_map();
  const TerrainAssessor ta(map, VehicleModel{});
  PlanRequest req = request({-10, 0}, {kRockX, kRockY}, "PS3", 4);
  EXPECT_EQ(plan(map, req).outcome, PlanOutcome::GoalUntraversable);
  req.goal_tolerance = 2.0;
  const PlanResult res = plan(map, req);
  ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  ASSERT_TRUE(res.goal_substitute && res.goal_assessment);
  EXPECT_FALSE(res.goal_assessment->traversable);
  EXPECT_NE(res.goal_assessment->reason, TaReason::Traversable);
  const double off = std::hypot(res.goal_substitute->x - kRockX, res.goal_substitute->y - kRockY);
  EXPECT_GT(off, 0.3);  // clear of the rock: the footprint's half length at least
  EXPECT_LE(off, 2.0 + 1e-9);
  EXPECT_LT(res.goal_substitute->x, kRockX);  // on the side towards the start (nearest first, then facing it)
  EXPECT_NEAR(res.waypoints.back().x, res.goal_substitute->x, 1e-9);
  EXPECT_NEAR(res.waypoints.back().y, res.goal_substitute->y, 1e-9);
  EXPECT_TRUE(ta.assess(res.goal_substitute->x, res.goal_substitute->y, 0).traversable);
  EXPECT_EQ(first_invalid_segment(ta, res.waypoints, 0.25), -1);
  EXPECT_NE(res.message.find("nearest traversable"), std::string::npos) << res.message;
}

TEST(GoalTolerance, HoleGoalAndNothingWithinTolerance) {
  auto map = tolerance_map();
  PlanRequest req = request({-10, 6}, {kHoleX, kHoleY}, "PS3", 5);
  req.goal_tolerance = 1.0;  // the hole is 1.5 m in radius: no pose within 1 m has ground under all of it
  const PlanResult none = plan(map, req);
  EXPECT_EQ(none.outcome, PlanOutcome::GoalUntraversable);
  ASSERT_TRUE(none.goal_assessment);
  EXPECT_EQ(none.goal_assessment->reason, TaReason::Hole);
  EXPECT_NE(none.message.find("within 1.00 m"), std::string::npos) << none.message;
  req.goal_tolerance = 3.0;
  const PlanResult res = plan(map, req);
  ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  ASSERT_TRUE(res.goal_substitute);
  const double off = std::hypot(res.goal_substitute->x - kHoleX, res.goal_substitute->y - kHoleY);
  EXPECT_GT(off, 1.5);
  EXPECT_LE(off, 3.0 + 1e-9);
  EXPECT_NEAR(res.waypoints.back().z, 0.0, 0.05);
}

TEST(GoalTolerance, SubstituteStaysOnTheGoalsLevel) {
  // A goal on the deck too close to its edge: the nearest pose that passes is on the deck,
  // not on the ground 3 m below just beside it.
  auto map = bridge_map();
  PlanRequest req = request({-16, 0}, {0, 1.9, kDeckZ, std::nullopt}, "PS3", 6);
  EXPECT_EQ(plan(map, req).outcome, PlanOutcome::GoalUntraversable);
  req.goal_tolerance = 3.0;
  const PlanResult res = plan(map, req);
  ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  ASSERT_TRUE(res.goal_substitute);
  EXPECT_NEAR(res.goal_substitute->z, kDeckZ, 0.05);
  EXPECT_LT(std::abs(res.goal_substitute->y), kDeckHalfY);
  expect_continuous(res.waypoints);
}

// A goal that passes TA inside a pen: walls of 0.3 m bumps around a clean 1.6 x 1.1 m floor,
// 0.1 m thick across y and 0.5 m along x. Every edge into it fails TA (its ring). A vertex
// outside can come within 1.12 m of it beyond a thin wall (|y| >= 1.12: the footprint's half
// width past it), no nearer than 1.77 m beyond a thick one. The ground rises 0.2 m per m
// along y, so a vertex within 1.5 m lies higher or lower than the goal by more than a step.
constexpr double kPenX = 8, kPenHalfX = 0.8, kPenHalfY = 0.55, kPenSlope = 0.2;
std::shared_ptr<const TerrainMap> pen_map() {
  static auto map = [] {
    return TerrainMap::build(synthetic::sample_heightfield(-15, -10, 15, 10, 0.1, [](double x, double y) {
      const double dx = std::abs(x - kPenX), dy = std::abs(y);
      const bool inside_outer = dx < kPenHalfX + 0.5 && dy < kPenHalfY + 0.1;
      const bool inside_floor = dx < kPenHalfX && dy < kPenHalfY;
      return kPenSlope * y + (inside_outer && !inside_floor ? 0.3 : 0.0);
    }));
  }();
  return map;
}

TEST(GoalTolerance, AGoalNoEdgeCanEnterEndsAtTheStartTreesNearestVertexWithinIt) {
  auto map = pen_map();
  const TerrainAssessor ta(map, VehicleModel{});
  ASSERT_TRUE(ta.assess(kPenX, 0, 0).traversable) << "the goal itself passes: its ring is what blocks it";
  ASSERT_FALSE(ta.assess(kPenX, kPenHalfY + 0.05, kPenSlope * (kPenHalfY + 0.05)).traversable) << "the wall fails";
  PlanRequest req = request({-10, 0}, {kPenX, 0}, "PS3", 6);
  req.options.birrt_max_iterations = 12000;  // enough for 9 of seeds 1-10 to come within 1.5 m
  const PlanResult none = plan(map, req);
  ASSERT_EQ(none.outcome, PlanOutcome::NoPath) << none.message;
  ASSERT_TRUE(none.frontier);
  EXPECT_GT(none.frontier->distance_to_goal, 1.0);  // nothing passes within a metre of it
  EXPECT_LT(none.frontier->distance_to_goal, 1.5) << "the start's tree came up to the pen";

  req.goal_tolerance = 1.0;  // too little: the wall and a footprint lie between
  EXPECT_EQ(plan(map, req).outcome, PlanOutcome::NoPath);

  req.goal_tolerance = 1.5;
  const PlanResult res = plan(map, req);
  ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  ASSERT_TRUE(res.goal_substitute);
  EXPECT_FALSE(res.frontier) << "a path was found: the frontier is for searches without one";
  const double off = std::hypot(res.goal_substitute->x - kPenX, res.goal_substitute->y);
  EXPECT_LE(off, 1.5 + 1e-9);
  EXPECT_GE(off, none.frontier->distance_to_goal - 1e-9) << "no nearer vertex than the search reached";
  EXPECT_NEAR(res.waypoints.back().x, res.goal_substitute->x, 1e-9);
  EXPECT_NEAR(res.waypoints.back().y, res.goal_substitute->y, 1e-9);
  EXPECT_GT(std::abs(res.goal_substitute->z - 0.0), VehicleModel{}.roughness_limit) << "on the slope, above a step";
  EXPECT_EQ(first_invalid_segment(ta, res.waypoints, 0.25), -1);
  EXPECT_NE(res.message.find("did not meet"), std::string::npos) << res.message;
  EXPECT_NE(res.message.find("goal_tolerance 1.50 m"), std::string::npos) << res.message;
  ASSERT_FALSE(res.phases.empty());
  EXPECT_EQ(res.phases[0].exit, "near_goal");

  // Wherever the trees meet the tolerance changes nothing: the same seed, the same path.
  PlanRequest open = request({-10, 0}, {0, 5}, "PS3", 6);
  const PlanResult plain = plan(map, open);
  open.goal_tolerance = 1.5;
  const PlanResult tolerant = plan(map, open);
  ASSERT_EQ(plain.outcome, PlanOutcome::Success);
  ASSERT_EQ(plain.waypoints.size(), tolerant.waypoints.size());
  for (std::size_t i = 0; i < plain.waypoints.size(); ++i) EXPECT_EQ(plain.waypoints[i].x, tolerant.waypoints[i].x);
  EXPECT_FALSE(tolerant.goal_substitute);
}

TEST(GoalTolerance, BadToleranceIsAnInputError) {
  PlanRequest req = request({-10, 0}, {5, 0}, "PS3", 1);
  req.goal_tolerance = -1;
  try {
    plan(tolerance_map(), req);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "goal_tolerance");
  }
  req.goal_tolerance = std::nan("");
  EXPECT_THROW(plan(tolerance_map(), req), InputError);
}

TEST(StartFootprint, UntraversableStartIsRefusedUnlessAllowed) {
  auto map = tolerance_map();
  const TerrainAssessor ta(map, VehicleModel{});
  PlanRequest req = request({kRockX, kRockY}, {-10, 0}, "PS3", 7);
  const PlanResult refused = plan(map, req);
  EXPECT_EQ(refused.outcome, PlanOutcome::StartUntraversable);
  EXPECT_FALSE(refused.start_forgiven);
  req.allow_untraversable_start = true;
  const PlanResult res = plan(map, req);
  ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  EXPECT_TRUE(res.start_forgiven);
  ASSERT_TRUE(res.start_assessment);
  EXPECT_FALSE(res.start_assessment->traversable);
  // Beyond the start's own footprint every waypoint passes TA without forgiveness.
  const double reach = std::hypot(VehicleModel{}.length, VehicleModel{}.width);
  for (const Pose& w : res.waypoints) {
    if (std::hypot(w.x - kRockX, w.y - kRockY) > reach + 0.5) {
      EXPECT_TRUE(ta.assess(w.x, w.y, w.yaw).traversable) << w.x << ", " << w.y;
    }
  }
}

TEST(StartFootprint, AStartOverAHoleInTheScanBeginsAtTheNearestSurface) {
  // Flat ground with no points within 0.2 m of the start: the lidar's blind spot under the robot.
  PointList pts = synthetic::sample_heightfield(-12, -6, 12, 6, 0.1, [](double, double) { return 0.0; });
  pts.erase(std::remove_if(pts.begin(), pts.end(), [](const Point& p) { return std::hypot(p.x() + 8, p.y()) < 0.2; }),
            pts.end());
  const auto map = TerrainMap::build(std::move(pts));
  PlanRequest req = request({-8, 0}, {8, 0}, "PS3", 7);
  const PlanResult refused = plan(map, req);
  EXPECT_EQ(refused.outcome, PlanOutcome::StartUntraversable);
  ASSERT_TRUE(refused.start_assessment);
  EXPECT_EQ(refused.start_assessment->reason, TaReason::Hole);
  req.allow_untraversable_start = true;
  const PlanResult res = plan(map, req);
  ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  EXPECT_TRUE(res.start_forgiven);
  EXPECT_NE(res.message.find("the path begins at the nearest surface"), std::string::npos) << res.message;
  const double first = std::hypot(res.waypoints.front().x + 8, res.waypoints.front().y);
  EXPECT_GT(first, 0.1);  // outside the hole,
  EXPECT_LT(first, 0.35);  // at its edge
  EXPECT_NEAR(res.waypoints.back().x, 8, 1e-9);
}

}  // namespace
}  // namespace muons
