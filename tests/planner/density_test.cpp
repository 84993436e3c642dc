// Local density: the spacing of regular grids of posts is their post spacing, maps whose
// density varies get the local one, and a rover plans on a 1 m DTM.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "muons/planner.hpp"
#include "test_maps.hpp"

namespace muons {
namespace {

double swell(double x, double y) { return 0.8 * std::sin(0.1 * x) * std::cos(0.08 * y); }  // slopes under 5 deg

TEST(Density, RegularGridsGiveTheirPostSpacing) {
  for (double post : {0.1, 0.25, 0.5, 1.0, 2.0}) {
    const double half = std::max(20.0, 30 * post);
    auto map = TerrainMap::build(synthetic::sample_heightfield(-half, -half, half, half, post, swell, 1, 0.0));
    EXPECT_NEAR(map->stats().spacing, post, 0.01 * post) << post;
    EXPECT_NEAR(map->spacing_at(0.3 * half, -0.2 * half), post, 0.01 * post) << post;
  }
}

TEST(Density, EachPartOfAMapHasItsOwnSpacing) {
  // 0.05 m posts for x < 0, 0.2 m for x > 0: a sixteenfold change in density.
  PointList pts = synthetic::sample_heightfield(-20, -10, 0, 10, 0.05, swell, 1, 0.0);
  const PointList sparse = synthetic::sample_heightfield(0.2, -10, 20, 10, 0.2, swell, 2, 0.0);
  pts.insert(pts.end(), sparse.begin(), sparse.end());
  auto map = TerrainMap::build(std::move(pts));
  EXPECT_NEAR(map->spacing_at(-10, 0), 0.05, 0.005);
  EXPECT_NEAR(map->spacing_at(10, 0), 0.2, 0.02);
  // The Husky is assessed on both halves: the sparse one is not a hole.
  const TerrainAssessor ta(map, VehicleModel{});
  EXPECT_TRUE(ta.assess(-10, 2, 0.4).traversable) << ta_reason_name(ta.assess(-10, 2, 0.4).reason);
  EXPECT_TRUE(ta.assess(10, 2, 0.4).traversable) << ta_reason_name(ta.assess(10, 2, 0.4).reason);
  PlanRequest req;
  req.params = *find_parameter_set("PS3");
  req.start = {-17, -5};
  req.goal = {17, 5};
  const PlanResult res = plan(map, req);
  EXPECT_EQ(res.outcome, PlanOutcome::Success) << res.message;
}

// A rover on a DTM of 1 m posts, with TA's defaults: the patch's least points follow the
// density (a 3 x 2.7 m footprint holds 6-12 posts, where a fixed 8 made it a hole).
TEST(Density, ARoverPlansOnAOneMetreDtm) {
  for (double post : {1.0}) {
    SCOPED_TRACE("posts " + std::to_string(post) + " m");
    auto map = TerrainMap::build(synthetic::sample_heightfield(-40, -40, 40, 40, post, swell, 1, 0.0));
    EXPECT_NEAR(map->stats().spacing, post, 0.01 * post);
    VehicleModel rover;  // 3.0 x 2.7 m, limits scaled with its size
    rover.length = 3.0;
    rover.width = 2.7;
    rover.roughness_limit = 0.19 * 3.0;
    rover.body_height = 1.5;
    rover.patch_band = 2.0;
    const TerrainAssessor ta(map, rover);
    EXPECT_DOUBLE_EQ(ta.patch_length(), std::max(3.0, 2.5 * post));
    EXPECT_DOUBLE_EQ(ta.patch_width(), std::max(2.7, 2.5 * post));
    int planned = 0;
    for (int k = 0; k < 10; ++k) {
      const double a = 0.6 * k;
      PlanRequest req;
      req.vehicle = rover;
      req.params = *find_parameter_set("PS3");
      req.seed = static_cast<uint64_t>(k);
      req.start = {25 * std::cos(a), 25 * std::sin(a)};
      req.goal = {-25 * std::cos(a + 0.3), -25 * std::sin(a + 0.3)};
      const PlanResult res = plan(map, req);
      planned += res.outcome == PlanOutcome::Success;
      EXPECT_EQ(res.outcome, PlanOutcome::Success) << k << ": " << res.message;
    }
    EXPECT_EQ(planned, 10);
  }
  // On 2 m posts the patch grows to 2.5 posts across (5 x 5 m) instead of the map being
  // refused as too sparse for the footprint. (Plans there are not yet reliable: the surface
  // under a pose is not found between posts that far apart; docs/VEHICLES.md.)
  VehicleModel rover;
  rover.length = 3.0;
  rover.width = 2.7;
  const TerrainAssessor coarse(TerrainMap::build(synthetic::sample_heightfield(-40, -40, 40, 40, 2.0, swell, 1, 0.0)),
                               rover);
  EXPECT_DOUBLE_EQ(coarse.patch_length(), 5.0);
  EXPECT_DOUBLE_EQ(coarse.patch_width(), 5.0);
  // The Husky on a lidar-like map keeps its own footprint as the patch.
  auto fine = TerrainMap::build(synthetic::sample_heightfield(-10, -10, 10, 10, 0.1, swell));
  const TerrainAssessor husky(fine, VehicleModel{});
  EXPECT_DOUBLE_EQ(husky.patch_length(), VehicleModel{}.length);
  EXPECT_DOUBLE_EQ(husky.patch_width(), VehicleModel{}.width);
}

}  // namespace
}  // namespace muons
