// Anytime refinement: with a time budget the path keeps getting shorter; without one the
// plan is the paper's three phases, unchanged.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>
#include <vector>

#include "muons/error.hpp"
#include "muons/planner.hpp"
#include "muons/vehicle_profile.hpp"
#include "test_maps.hpp"

namespace muons {
namespace {

// Flat ground crossed at x = 0 by a 1 m wall 0.5 m thick with one 3 m gap, 6 < y < 9.
constexpr double kGapLo = 6, kGapHi = 9, kHalfThick = 0.25;
std::shared_ptr<const TerrainMap> wall_gap_map() {
  static auto map = test::heightfield_map(-30, -20, 30, 20, [](double x, double y) {
    return (std::abs(x) < kHalfThick && !(y > kGapLo && y < kGapHi)) ? 1.0 : 0.0;
  });
  return map;
}
const Eigen::Vector2d kStart(-25, -5), kGoal(25, -5);

// No path is shorter than the one that takes the gap's nearer corner on both faces of the
// wall as a point would (the vehicle needs more room, so the true optimum is a little longer).
double lower_bound() {
  const Eigen::Vector2d in(-kHalfThick, kGapLo), out(kHalfThick, kGapLo);
  return (in - kStart).norm() + (out - in).norm() + (kGoal - out).norm();
}

PlanRequest wall_request(uint64_t seed, double budget) {
  PlanRequest r;
  r.start = {kStart.x(), kStart.y()};
  r.goal = {kGoal.x(), kGoal.y()};
  r.params = *find_parameter_set("PS3");
  r.seed = seed;
  r.options.time_budget_s = budget;
  return r;
}

// The quality is asserted on a work bound (about a second's refinement on an idle core), so a
// loaded machine cannot fail it; what the clock is asserted for is that it ends the plan on time.
TEST(Anytime, ASecondsRefinementOnAWallWithAGapComesWithinThreePercentOfTheShortestPath) {
  auto map = wall_gap_map();
  const TerrainAssessor ta(map, VehicleModel{});
  for (uint64_t seed : {1u, 2u, 3u, 4u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const PlanResult paper = plan(map, wall_request(seed, 0));
    PlanRequest r = wall_request(seed, 0);
    r.options.refine_evaluations = 400000;
    const PlanResult res = plan(map, r);
    ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
    EXPECT_EQ(first_invalid_segment(ta, res.waypoints, 0.25), -1);
    ASSERT_EQ(res.phases.size(), 4u);
    EXPECT_EQ(res.phases[3].name, "refine");
    std::printf("seed %d: paper %.2f m, refined %.2f m in %.0f ms, bound %.2f m (%.1f %%)\n",
                static_cast<int>(seed), paper.path_length, res.path_length, res.time_ms, lower_bound(),
                100 * (res.path_length / lower_bound() - 1));
    EXPECT_LE(res.path_length, 1.03 * lower_bound());
  }
}

TEST(Anytime, ATimeBudgetEndsThePlanOnTimeWithAPathNoLongerThanThePapers) {
  auto map = wall_gap_map();
  const PlanResult paper = plan(map, wall_request(1, 0));
  const PlanResult res = plan(map, wall_request(1, 1.0));
  ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  ASSERT_EQ(res.phases.size(), 4u);
  EXPECT_EQ(res.phases[3].exit, "budget");
  EXPECT_LE(res.path_length, paper.path_length + 1e-6);
  EXPECT_EQ(first_invalid_segment(TerrainAssessor(map, VehicleModel{}), res.waypoints, 0.25), -1);
  EXPECT_LT(res.time_ms, 1050);
}

// Bounded by work, not the clock, so that a loaded machine cannot cut a budget short.
TEST(Anytime, MoreBudgetNeverGivesALongerPath) {
  auto map = wall_gap_map();
  for (uint64_t seed : {5u, 6u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    double previous = plan(map, wall_request(seed, 0)).path_length;
    for (int64_t budget : {20000, 40000, 80000}) {
      PlanRequest r = wall_request(seed, 0);
      r.options.refine_evaluations = budget;
      const PlanResult res = plan(map, r);
      ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
      EXPECT_LE(res.path_length, previous + 1e-6) << "budget " << budget;
      previous = res.path_length;
    }
  }
}

// The paper's phases run exactly as without a budget; the refinement only comes after them.
TEST(Anytime, ABudgetLeavesThePapersPhasesAsTheyWere) {
  auto map = wall_gap_map();
  const PlanResult paper = plan(map, wall_request(7, 0));
  const PlanResult res = plan(map, wall_request(7, 1.0));  // the phases take ~35 ms idle
  ASSERT_EQ(paper.phases.size(), 3u);
  ASSERT_EQ(res.phases.size(), 4u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(res.phases[i].name, paper.phases[i].name);
    EXPECT_EQ(res.phases[i].iterations, paper.phases[i].iterations);
    EXPECT_EQ(res.phases[i].vertices, paper.phases[i].vertices);
    EXPECT_DOUBLE_EQ(res.phases[i].path_length, paper.phases[i].path_length);
    EXPECT_EQ(res.phases[i].ta_evaluations, paper.phases[i].ta_evaluations);
  }
  EXPECT_LT(res.path_length, paper.path_length);
  EXPECT_EQ(res.phases[3].name, "refine");
  EXPECT_GT(res.phases[3].iterations, 0);
}

TEST(Anytime, EachImprovementIsReportedShorterThanTheLastAndTheResultIsTheLast) {
  auto map = wall_gap_map();
  std::vector<PathImprovement> seen;
  PlanControl control;
  control.on_improvement = [&](const PathImprovement& i) { seen.push_back(i); };
  PlanRequest r = wall_request(8, 0);
  r.options.refine_evaluations = 100000;
  const PlanResult res = plan(map, r, control);
  ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  ASSERT_GE(seen.size(), 4u);  // bi-rrt, rrt*, lto, and at least one refinement
  EXPECT_EQ(seen[0].phase, "bi-rrt");
  EXPECT_EQ(seen[1].phase, "rrt*");
  EXPECT_EQ(seen[2].phase, "lto");
  const TerrainAssessor ta(map, VehicleModel{});
  for (std::size_t k = 3; k < seen.size(); ++k) {
    EXPECT_EQ(seen[k].phase, "refine");
    EXPECT_LT(seen[k].path_length, seen[k - 1].path_length);
    EXPECT_GE(seen[k].time_ms, seen[k - 1].time_ms);
    EXPECT_EQ(first_invalid_segment(ta, seen[k].waypoints, 0.25), -1) << "improvement " << k;
  }
  EXPECT_DOUBLE_EQ(seen.back().path_length, res.path_length);
  ASSERT_EQ(seen.back().waypoints.size(), res.waypoints.size());
  EXPECT_DOUBLE_EQ(seen.back().waypoints.back().x, res.waypoints.back().x);
}

// Shortcuts hug obstacles as closely as TA allows; what is returned must still pass the check
// piece by piece, as any client would check it (a long edge's samples are not its pieces').
// The mission is one of the OMPL benchmark's where a refined path once failed that way.
TEST(Anytime, RefinedPathsOnRoughTerrainPassTheCheckPieceByPiece) {
  synthetic::RoughTerrainOptions opt;
  opt.size = 100;
  opt.seed = 1;
  const auto map = TerrainMap::build(synthetic::rough_terrain(opt));
  const TerrainAssessor ta(map, VehicleModel{});
  PlanRequest req;
  req.start = {33.096106, -1.939600};
  req.goal = {-1.897076, -2.630404};
  req.params = *find_parameter_set("PS3");
  for (uint64_t seed : {1013u, 1u, 2u}) {
    req.seed = seed;
    req.options.refine_evaluations = 0;
    const PlanResult paper = plan(map, req);
    ASSERT_EQ(paper.outcome, PlanOutcome::Success) << "seed " << seed << ": " << paper.message;
    req.options.refine_evaluations = 200000;  // by work: the phases alone take ~0.4 s here
    const PlanResult res = plan(map, req);
    ASSERT_EQ(res.outcome, PlanOutcome::Success) << "seed " << seed << ": " << res.message;
    EXPECT_EQ(first_invalid_segment(ta, res.waypoints, 0.25), -1) << "seed " << seed;
    EXPECT_LE(res.path_length, paper.path_length + 1e-6) << "seed " << seed;
  }
}

// The heading changes along a path, summed (rad).
double turning(const std::vector<Pose>& path) {
  double t = 0;
  for (std::size_t i = 1; i + 1 < path.size(); ++i) {
    const double h1 = std::atan2(path[i].y - path[i - 1].y, path[i].x - path[i - 1].x);
    const double h2 = std::atan2(path[i + 1].y - path[i].y, path[i + 1].x - path[i].x);
    t += std::abs(std::remainder(h2 - h1, 2 * M_PI));
  }
  return t;
}

// Two 1 m walls, x = -1 and x = 1, from the map's edge to y = 6, with gaps 2 m wide: y in
// (-6, -4) in the first, (-2, 0) in the second. Through the gaps (an S-bend in the channel
// between the walls) is the shorter way from (-25, -5) to (25, -5); round the walls' end is
// about 2 m longer but turns 2 rad less.
std::shared_ptr<const TerrainMap> s_bend_map() {
  static auto map = test::heightfield_map(-30, -20, 30, 20, [](double x, double y) {
    const bool wall1 = std::abs(x + 1) < kHalfThick && y < 6 && !(y > -6 && y < -4);
    const bool wall2 = std::abs(x - 1) < kHalfThick && y < 6 && !(y > -2 && y < 0);
    return wall1 || wall2 ? 1.0 : 0.0;
  });
  return map;
}

// A tracker cuts corners: with a turn cost the refinement keeps fewer and gentler turns, for
// some length. The three phases stay the paper's.
TEST(Anytime, ATurnCostTakesTheLongerWayThatTurnsLess) {
  auto map = s_bend_map();
  const TerrainAssessor ta(map, VehicleModel{});
  const auto round_the_end = [](const PlanResult& p) {
    return std::any_of(p.waypoints.begin(), p.waypoints.end(), [](const Pose& q) { return q.y > 6; });
  };
  const auto cost = [](const PlanResult& p) { return p.path_length + 4 * turning(p.waypoints); };
  int through_the_bend = 0;
  // The phases go round the end; the shortening alone finds the bend for some seeds. Bounded
  // by work (about a second's), so that a loaded machine finds what an idle one does.
  for (uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    PlanRequest r = wall_request(seed, 0);
    r.options.refine_evaluations = 200000;
    const PlanResult shortest = plan(map, r);
    r.options.w_turn = 4;
    const PlanResult smooth = plan(map, r);
    ASSERT_EQ(shortest.outcome, PlanOutcome::Success) << shortest.message;
    ASSERT_EQ(smooth.outcome, PlanOutcome::Success) << smooth.message;
    for (int i = 0; i < 3; ++i) EXPECT_EQ(smooth.phases[i].iterations, shortest.phases[i].iterations);
    std::printf("seed %d: shortest %.2f m turning %.2f rad; turn cost 4 m/rad: %.2f m turning %.2f rad\n",
                static_cast<int>(seed), shortest.path_length, turning(shortest.waypoints), smooth.path_length,
                turning(smooth.waypoints));
    EXPECT_TRUE(round_the_end(smooth));
    EXPECT_LT(cost(smooth), cost(shortest) + 0.3);
    EXPECT_EQ(first_invalid_segment(ta, smooth.waypoints, 0.25), -1);
    if (round_the_end(shortest)) continue;
    ++through_the_bend;  // the shorter way: the turn cost gave up length for less turning
    EXPECT_GT(smooth.path_length, shortest.path_length + 1);
    EXPECT_LT(turning(smooth.waypoints), turning(shortest.waypoints) - 0.8);
  }
  EXPECT_GE(through_the_bend, 1);
  PlanRequest bad = wall_request(1, 0);
  for (double w : {-0.5, 101.0, std::nan("")}) {
    bad.options.w_turn = w;
    try {
      plan(map, bad);
      ADD_FAILURE() << "no error for " << w;
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "options.w_turn");
    }
  }
}

// A smooth mound 2 m high (slopes up to 0.49 rad: TA passes all of it) on the straight
// line between start and goal. Shortening alone crosses it; a terrain cost goes round.
std::shared_ptr<const TerrainMap> mound_map() {
  static auto map = test::heightfield_map(-30, -20, 30, 20, [](double x, double y) {
    return 2.0 * std::exp(-(x * x + y * y) / (2 * 2.5 * 2.5));
  });
  return map;
}

// Length and mean TA cost along a path, as the refinement weighs them (every 0.25 m).
struct TerrainCost {
  double length = 0, mean = 0;
};
TerrainCost terrain_cost(const TerrainAssessor& ta, const std::vector<Pose>& path) {
  TerrainCost c;
  double weighted = 0;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const EdgeCheck e = ta.check_edge(path[i], path[i + 1].x, path[i + 1].y, 0.25);
    EXPECT_TRUE(e.ok) << "edge " << i;
    const double len = std::hypot(path[i + 1].x - path[i].x, path[i + 1].y - path[i].y);
    weighted += e.ta_cost * len;
    c.length += len;
  }
  c.mean = c.length > 0 ? weighted / c.length : 0;
  return c;
}

TEST(Anytime, ATerrainCostKeepsThePathOffGroundTaOnlyJustPasses) {
  auto map = mound_map();
  const TerrainAssessor ta(map, VehicleModel{});
  const PlanRequest base = [] {
    PlanRequest r;
    r.start = {-25, 0};
    r.goal = {25, 0};
    r.params = *find_parameter_set("PS3");
    r.options.refine_evaluations = 100000;
    return r;
  }();
  const double w = 3;
  for (uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    PlanRequest r = base;
    r.seed = seed;
    const PlanResult shortest = plan(map, r);
    r.options.w_terrain = w;
    const PlanResult gentle = plan(map, r);
    ASSERT_EQ(shortest.outcome, PlanOutcome::Success) << shortest.message;
    ASSERT_EQ(gentle.outcome, PlanOutcome::Success) << gentle.message;
    for (int i = 0; i < 3; ++i) EXPECT_EQ(gentle.phases[i].iterations, shortest.phases[i].iterations);
    EXPECT_EQ(first_invalid_segment(ta, gentle.waypoints, 0.25), -1);
    const TerrainCost s = terrain_cost(ta, shortest.waypoints), g = terrain_cost(ta, gentle.waypoints);
    const double nearest = [&] {
      double d = 1e9;
      for (const Pose& p : gentle.waypoints) d = std::min(d, std::hypot(p.x, p.y));
      return d;
    }();
    std::printf("seed %d: shortest %.2f m at mean TA cost %.3f; terrain cost %g: %.2f m at %.3f, %.1f m from the top\n",
                static_cast<int>(seed), s.length, s.mean, w, g.length, g.mean, nearest);
    EXPECT_LT(g.mean, 0.5 * s.mean);                                  // off the slopes
    EXPECT_LT(g.length * (1 + w * g.mean), s.length * (1 + w * s.mean));  // and cheaper
    EXPECT_GT(g.length, s.length);                                   // for some length
    EXPECT_GT(nearest, 5.0);                                         // round the mound, not over it
  }
  PlanRequest bad = base;
  for (double v : {-0.5, 101.0, std::nan("")}) {
    bad.options.w_terrain = v;
    try {
      plan(map, bad);
      ADD_FAILURE() << "no error for " << v;
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "options.w_terrain");
    }
  }
}

// Improvements, like the result, are in the map file's frame when the map keeps a local origin.
TEST(Anytime, ImprovementsAreInTheMapFilesFrame) {
  const Eigen::Vector3d origin(512000, 5376000, 300);
  auto points = synthetic::sample_heightfield(-30, -20, 30, 20, 0.1, [](double x, double y) {
    return (std::abs(x) < kHalfThick && !(y > kGapLo && y < kGapHi)) ? 1.0 : 0.0;
  });
  auto map = TerrainMap::build(std::move(points), {}, origin);
  // Refined by work, not time: a time budget under a loaded machine can end during LTO.
  PlanRequest req = wall_request(10, 0);
  req.options.refine_evaluations = 20000;
  req.start = {kStart.x() + origin.x(), kStart.y() + origin.y()};
  req.goal = {kGoal.x() + origin.x(), kGoal.y() + origin.y()};
  std::vector<PathImprovement> seen;
  PlanControl control;
  control.on_improvement = [&](const PathImprovement& i) { seen.push_back(i); };
  const PlanResult res = plan(map, req, control);
  ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  ASSERT_FALSE(seen.empty());
  for (const auto& i : seen) {
    EXPECT_NEAR(i.waypoints.front().x, req.start.x, 1e-6);
    EXPECT_NEAR(i.waypoints.back().y, req.goal.y, 1e-6);
    EXPECT_NEAR(i.waypoints.front().z, origin.z(), 0.05);
  }
}

// A refinement time runs after the three phases however long they took: it never turns a
// plan into timed_out, and leaves the paper's phases as they were.
TEST(Anytime, ARefinementTimeComesAfterThePhasesAndNeverCutsOneShort) {
  auto map = wall_gap_map();
  const PlanResult paper = plan(map, wall_request(11, 0));
  ASSERT_EQ(paper.outcome, PlanOutcome::Success) << paper.message;
  PlanRequest tiny = wall_request(11, 0);
  tiny.options.refine_time_s = 1e-6;  // far shorter than any phase: a budget this short would time out
  const PlanResult t = plan(map, tiny);
  ASSERT_EQ(t.outcome, PlanOutcome::Success) << t.message;
  ASSERT_EQ(t.phases.size(), 4u);
  EXPECT_EQ(t.phases[3].name, "refine");
  EXPECT_EQ(t.phases[3].exit, "budget");
  PlanRequest as_budget = tiny;
  as_budget.options.refine_time_s = 0;
  as_budget.options.time_budget_s = 1e-6;
  EXPECT_EQ(plan(map, as_budget).outcome, PlanOutcome::TimedOut);

  PlanRequest r = wall_request(11, 0);
  r.options.refine_time_s = 0.5;
  const PlanResult res = plan(map, r);
  ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  ASSERT_EQ(res.phases.size(), 4u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(res.phases[i].iterations, paper.phases[i].iterations);
    EXPECT_DOUBLE_EQ(res.phases[i].path_length, paper.phases[i].path_length);
  }
  EXPECT_LT(res.path_length, paper.path_length);
  EXPECT_EQ(first_invalid_segment(TerrainAssessor(map, VehicleModel{}), res.waypoints, 0.25), -1);
  EXPECT_LE(res.phases[3].time_ms, 500 + 100);
  // With a budget as well, whichever ends first ends the refinement: a budget well short of
  // the refinement time and well beyond what the phases took (4 x, for a machine whose load
  // grows between the two plans).
  const double phases_ms = res.time_ms - res.phases[3].time_ms;
  r.options.refine_time_s = 30;
  const double budget_ms = 4 * phases_ms + 300;
  r.options.time_budget_s = budget_ms / 1000;
  const PlanResult both = plan(map, r);
  ASSERT_EQ(both.outcome, PlanOutcome::Success) << both.message;
  EXPECT_EQ(both.phases[3].exit, "budget");
  EXPECT_LT(both.time_ms, budget_ms + 100);
  r.options.refine_time_s = -1;
  try {
    plan(map, r);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "options.refine_time_s");
  }
}

// A work bound ends the refinement after a number of TA evaluations, not at a time: the same
// path on an idle machine and on one whose cores are all busy, where a time bound ends earlier
// in the work. A bound it never reaches leaves the converged refinement as it was.
TEST(Anytime, ARefinementWorkBoundGivesTheSamePathUnderAnyLoad) {
  auto map = wall_gap_map();
  PlanRequest r = wall_request(12, 0);
  constexpr int64_t kBound = 30000;
  r.options.refine_evaluations = kBound;
  const PlanResult idle = plan(map, r);
  ASSERT_EQ(idle.outcome, PlanOutcome::Success) << idle.message;
  ASSERT_EQ(idle.phases.size(), 4u);
  const PhaseStats& refine = idle.phases[3];
  EXPECT_EQ(refine.exit, "work");
  std::printf("work bound %lld: %llu TA evaluations in %.0f ms, %.2f m\n", static_cast<long long>(kBound),
              static_cast<unsigned long long>(refine.ta_evaluations), refine.time_ms, idle.path_length);
  EXPECT_GE(refine.ta_evaluations, static_cast<uint64_t>(kBound));
  EXPECT_LE(refine.ta_evaluations, static_cast<uint64_t>(kBound) + 2000);  // one shortcut's samples past it
  EXPECT_LT(idle.path_length, idle.phases[2].path_length);

  std::atomic<bool> done{false};
  std::vector<std::thread> hogs;
  for (unsigned i = 0; i < std::max(2u, std::thread::hardware_concurrency()); ++i)
    hogs.emplace_back([&done] {
      volatile double x = 1;
      while (!done.load(std::memory_order_relaxed)) x = x * 1.0000001 + 1e-9;
    });
  const PlanResult busy = plan(map, r);
  done = true;
  for (auto& h : hogs) h.join();
  ASSERT_EQ(busy.waypoints.size(), idle.waypoints.size());
  for (std::size_t i = 0; i < idle.waypoints.size(); ++i) {
    EXPECT_EQ(busy.waypoints[i].x, idle.waypoints[i].x) << i;
    EXPECT_EQ(busy.waypoints[i].y, idle.waypoints[i].y) << i;
    EXPECT_EQ(busy.waypoints[i].z, idle.waypoints[i].z) << i;
  }
  EXPECT_EQ(busy.ta_evaluations, idle.ta_evaluations);

  // Unreached, the bound changes nothing: the refinement converges to the path a long
  // refinement time converges to.
  r.options.refine_evaluations = PlanOptions::kMaxRefineEvaluations;
  const PlanResult by_work = plan(map, r);
  r.options.refine_evaluations = 0;
  r.options.refine_time_s = 60;
  const PlanResult by_time = plan(map, r);
  ASSERT_EQ(by_work.phases.size(), 4u);
  ASSERT_EQ(by_time.phases.size(), 4u);
  EXPECT_EQ(by_work.phases[3].exit, "converged");
  EXPECT_EQ(by_time.phases[3].exit, "converged");
  EXPECT_EQ(by_work.path_length, by_time.path_length);
  EXPECT_EQ(by_work.ta_evaluations, by_time.ta_evaluations);
  EXPECT_LE(by_work.path_length, idle.path_length);

  // Paper mode never refines; a bound out of range names the field.
  r.options.refine_time_s = 0;
  r.options.refine_evaluations = kBound;
  r.options.check_edges = false;
  EXPECT_EQ(plan(map, r).phases.size(), 3u);
  for (int64_t bad : {int64_t{-1}, PlanOptions::kMaxRefineEvaluations + 1}) {
    r.options.refine_evaluations = bad;
    try {
      plan(map, r);
      ADD_FAILURE() << "no error for " << bad;
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "options.refine_evaluations");
    }
  }
}

// A goal at the start, on ground that fails TA (the husky profile forgives the start and
// ends within its goal tolerance), is a route of one corner: nothing to shorten or nudge, so
// the refinement ends at once (the request fuzzer found it dividing by zero there).
TEST(Anytime, AGoalAtAForgivenStartIsRefinedToItselfAtOnce) {
  auto map = wall_gap_map();
  PlanRequest r = wall_request(4, 0);
  find_builtin_profile("husky")->apply_to(r);
  ASSERT_GT(r.options.refine_evaluations, 0);
  r.start = {0, -5};  // on the wall
  r.goal = r.start;
  const PlanResult res = plan(map, r);
  ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  EXPECT_TRUE(res.start_forgiven);
  ASSERT_FALSE(res.waypoints.empty());
  for (const auto& w : res.waypoints) {
    EXPECT_DOUBLE_EQ(w.x, 0);
    EXPECT_DOUBLE_EQ(w.y, -5);
  }
  EXPECT_EQ(res.path_length, 0.0);
}

TEST(Anytime, NoRefinementWithoutABudgetOrInPaperModeAndACancelKeepsTheBestPath) {
  auto map = wall_gap_map();
  // A caller's deadline alone (an RPC's) bounds planning but does not start a refinement.
  PlanControl deadline_only;
  deadline_only.deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  const PlanResult a = plan(map, wall_request(9, 0), deadline_only);
  ASSERT_EQ(a.outcome, PlanOutcome::Success);
  EXPECT_EQ(a.phases.size(), 3u);
  EXPECT_LT(a.time_ms, 5000);
  // The paper's waypoint-only check cannot vouch for shortcuts: no refinement.
  PlanRequest paper = wall_request(9, 5.0);
  paper.options.check_edges = false;
  EXPECT_EQ(plan(map, paper).phases.size(), 3u);
  // Cancelled while refining: the outcome says so and the waypoints are the best path found.
  std::atomic<bool> cancel{false};
  PlanControl control;
  control.cancel = &cancel;
  control.on_improvement = [&](const PathImprovement& i) {
    if (i.phase == "refine") cancel = true;
  };
  const PlanResult c = plan(map, wall_request(9, 5.0), control);
  EXPECT_EQ(c.outcome, PlanOutcome::Cancelled);
  EXPECT_LT(c.time_ms, 2000);
  ASSERT_GE(c.waypoints.size(), 2u);
  EXPECT_EQ(first_invalid_segment(TerrainAssessor(map, VehicleModel{}), c.waypoints, 0.25), -1);
}

}  // namespace
}  // namespace muons
