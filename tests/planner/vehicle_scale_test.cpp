// One TA for any vehicle and map: a 3.0 x 2.7 m rover profile, named and nothing else, plans
// on regular 0.5, 1 and 2 m DTM grids of fractal terrain with holes, and a 0.5 m robot on a terrestrial-scan-like map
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
#include "../support/vehicle_scenarios.hpp"

namespace muons {
namespace {

using namespace test;

class RoverOnDtm : public ::testing::TestWithParam<double> {};

TEST_P(RoverOnDtm, PlansNinetyPercentOfGentlePairsAndNeverCrossesWhatTheTruthForbids) {
  const double post = GetParam();
  Scenario s;
  s.map = TerrainMap::build(rover_dtm(s, post));
  const VehicleProfile r = rover();
  const TerrainAssessor ta(s.map, r.vehicle);
  std::printf("%.1f m posts: patch %.2f x %.2f m\n", post, ta.patch_length(), ta.patch_width());
  EXPECT_GE(ta.patch_length(), r.vehicle.length);
  const int n = 10;
  // The truth is judged over the footprint itself; a coarse DTM cannot resolve slopes finer
  // than its posts, so the bound loosens with them.
  const int planned = plan_and_check(s, r.vehicle, in_process(s.map, r), n, 40, 0.05 + 0.05 * post, 2 * post);
  std::printf("%.1f m posts: %d of %d gentle pairs planned\n", post, planned, n);
  EXPECT_GE(planned, 9);
}

// 1 and 2 m posts plan since roughness on sparse maps is the step to a post's direct
// neighbours above a smooth surface (not a plane over 2.5 posts), and a footprint's patch grows
// with the local spacing at hole rims (docs/VEHICLES.md).
INSTANTIATE_TEST_SUITE_P(Grids, RoverOnDtm, ::testing::Values(0.5, 1.0, 2.0));

// A terrestrial scan (2 cm near the scanner, sparser with distance) and a 0.5 x 0.4 m robot.
TEST(SmallRobot, PlansOnATerrestrialScanLikeMap) {
  Scenario s;
  s.map = TerrainMap::build(terrestrial_scan(s));
  const VehicleProfile robot = small_robot();
  std::printf("scan: %zu points, spacing %.3f m at the scanner, %.3f m at 10 m\n", s.map->points().size(),
              s.map->spacing_at(0.5, 0.5), s.map->spacing_at(10, 0));
  const int planned = plan_and_check(s, robot.vehicle, in_process(s.map, robot), 10, 12, 0.08, 2 * 0.1);
  std::printf("small robot: %d of 10 gentle pairs planned\n", planned);
  EXPECT_GE(planned, 9);
}

}  // namespace
}  // namespace muons
