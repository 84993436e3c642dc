// Stray returns (dust, rain, multipath, a bird) injected into a flat field: removed at ingest,
// so TA and plans see the ground; what the filter must keep (sparse ground, small objects,
// a bridge deck) stays.
#include <gtest/gtest.h>

#include <cmath>

#include "muons/planner.hpp"
#include "muons/random.hpp"
#include "test_maps.hpp"

namespace muons {
namespace {

// A flat 40 x 40 m field at 0.1 m (160 k points) with n strays 0.3-1.5 m above it (and,
// with below, as many 0.3-1.0 m under it), seeded.
PointList noisy_field(int n, bool below = false, uint64_t seed = 5) {
  PointList pts = synthetic::sample_heightfield(-20, -20, 20, 20, 0.1, [](double, double) { return 0.0; });
  Rng rng(seed);
  for (int i = 0; i < n; ++i)
    pts.emplace_back(rng.uniform(-19, 19), rng.uniform(-19, 19), rng.uniform(0.3, 1.5));
  for (int i = 0; below && i < n; ++i)
    pts.emplace_back(rng.uniform(-19, 19), rng.uniform(-19, 19), -rng.uniform(0.3, 1.0));
  return pts;
}

PlanRequest straight(double sx, double gx) {
  PlanRequest r;
  r.start = {sx, 0};
  r.goal = {gx, 0};
  r.params = *find_parameter_set("PS3");
  r.seed = 3;
  return r;
}

double max_detour(const PlanResult& r) {
  double worst = 0;
  for (const Pose& w : r.waypoints) worst = std::max(worst, std::abs(w.y));
  return worst;
}

TEST(Outliers, StrayReturnsAreRemovedAndPlansGoStraight) {
  const PlanResult field_plan = plan(TerrainMap::build(noisy_field(0)), straight(-18, 18));
  ASSERT_EQ(field_plan.outcome, PlanOutcome::Success);
  for (int n : {200, 2000}) {
    const PointList pts = noisy_field(n, true);
    MapOptions keep;
    keep.remove_outliers = false;
    const auto raw = TerrainMap::build(PointList(pts), keep);
    const auto clean = TerrainMap::build(PointList(pts));
    // Every stray and no ground point: the field has 160,801 points.
    EXPECT_EQ(clean->stats().outliers_removed, static_cast<std::size_t>(2 * n)) << n;
    EXPECT_EQ(clean->stats().points, 160801u);
    EXPECT_EQ(raw->stats().outliers_removed, 0u);
    // Plans as on the field without strays.
    const PlanResult through_clean = plan(clean, straight(-18, 18));
    ASSERT_EQ(through_clean.outcome, PlanOutcome::Success) << n << ": " << through_clean.message;
    EXPECT_NEAR(max_detour(through_clean), max_detour(field_plan), 0.05) << n;
    EXPECT_NEAR(through_clean.path_length, field_plan.path_length, 0.01 * field_plan.path_length) << n;
    // Without the filter the same strays are obstacles and roughness (the reported bug).
    const TerrainAssessor ta(raw, VehicleModel{});
    int refused = 0;
    for (double x = -18; x <= 18; x += 0.5) refused += !ta.assess(x, 0, 0).traversable;
    EXPECT_GT(refused, 0) << n << ": the strays no longer matter, the test shows nothing";
  }
}

TEST(Outliers, SparseGroundSmallObjectsAndDecksStay) {
  // A field 1 m apart (sparse, like an airborne scan), a 0.3 m rock of 20 points at 0.1 m on
  // the dense part, and a deck 3 m above the dense part's ground.
  PointList pts = synthetic::sample_heightfield(0, 0, 30, 30, 1.0, [](double, double) { return 0.0; }, 1, 0.0);
  const std::size_t sparse = pts.size();
  const PointList dense = synthetic::sample_heightfield(-20, -10, 0, 10, 0.1, [](double, double) { return 0.0; });
  pts.insert(pts.end(), dense.begin(), dense.end());
  for (double x = -0.2; x <= 0.2; x += 0.1)
    for (double y = -0.15; y <= 0.16; y += 0.1) pts.emplace_back(-10 + x, y, 0.3);
  for (double x = -15; x <= -5; x += 0.1)
    for (double y = -2; y <= 2; y += 0.1) pts.emplace_back(x, y, 3.0);
  const std::size_t total = pts.size();
  const auto map = TerrainMap::build(std::move(pts));
  EXPECT_EQ(map->stats().outliers_removed, 0u) << "of " << sparse << " sparse and " << total << " points";
}

}  // namespace
}  // namespace muons
