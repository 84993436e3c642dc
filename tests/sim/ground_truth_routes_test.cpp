#include "ground_truth_routes.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "muons/error.hpp"
#include "test_heightmaps.hpp"

namespace muons::sim {
namespace {

Heightmap flat(double size) { return test::plane(size); }

// A 1 m high wall across x = 0 (|y| beyond gap / 2 when a gap is given).
Heightmap walled(double gap) {
  Heightmap h = flat(30);
  for (int j = 0; j < h.ny; ++j)
    for (int i = 0; i < h.nx; ++i)
      if (std::abs(h.x(i)) < 0.5 && std::abs(h.y(j)) >= gap / 2) h.at(i, j) = 1.0f;
  return h;
}

TEST(GroundTruthRoutes, OpenGroundJoinsAtAboutTheStraightLine) {
  const Heightmap h = flat(30);
  const GroundTruthRoutes r(h, VehicleModel{});
  EXPECT_GT(r.drivable_share(), 0.8);
  const auto straight = r.shortest_length(-10, 0, 10, 0);
  ASSERT_TRUE(straight);
  EXPECT_NEAR(*straight, 20.0, 1e-9);
  const auto diagonal = r.shortest_length(-10, -7.3, 9.1, 8.2);  // off the lattice's directions
  ASSERT_TRUE(diagonal);
  const double euclid = std::hypot(19.1, 15.5);
  EXPECT_GE(*diagonal, euclid - 0.75);
  EXPECT_LT(*diagonal, 1.04 * euclid);
}

TEST(GroundTruthRoutes, AWallIsGoneRoundThroughItsGapOrNotAtAll) {
  const auto gap = GroundTruthRoutes(walled(3.0), VehicleModel{}).shortest_length(-10, 8, 10, 8);
  ASSERT_TRUE(gap);
  EXPECT_GT(*gap, 2 * std::hypot(10.0, 8.0) - 1.0);  // down to the gap at y = 0 and back up
  EXPECT_LT(*gap, 2 * std::hypot(10.0, 8.0) + 2.0);
  EXPECT_FALSE(GroundTruthRoutes(walled(0.5), VehicleModel{}).shortest_length(-10, 8, 10, 8));  // narrower than the Husky
  EXPECT_FALSE(GroundTruthRoutes(walled(0.0), VehicleModel{}).shortest_length(-10, 0, 10, 0));
}

TEST(GroundTruthRoutes, PosesObeyTheVehiclesLimits) {
  // A 25 deg ramp along x: driven up or down (pitch inside the limits), not across it when
  // the roll limit is 20 deg; and not up at all when the climbing limit is 20 deg.
  const Heightmap h = test::plane(20, std::tan(25 * M_PI / 180));
  VehicleModel v;
  v.roll_limit = 20 * M_PI / 180;
  const GroundTruthRoutes r(h, v);
  EXPECT_TRUE(r.pose_drivable(0, 0, 0));
  EXPECT_TRUE(r.pose_drivable(0, 0, M_PI));
  EXPECT_FALSE(r.pose_drivable(0, 0, M_PI / 2));
  v.roll_limit = 0.523;
  v.pitch_min = -20 * M_PI / 180;
  const GroundTruthRoutes climb(h, v);
  EXPECT_FALSE(climb.pose_drivable(0, 0, 0));    // facing +x is uphill: pitch -25 deg
  EXPECT_TRUE(climb.pose_drivable(0, 0, M_PI));  // downhill
  // A 0.3 m step is rougher than the Husky's 0.19 m; off the terrain nothing is drivable.
  Heightmap step = flat(20);
  for (int j = 0; j < step.ny; ++j)
    for (int i = 0; i < step.nx; ++i) step.at(i, j) = step.x(i) > 0 ? 0.3f : 0.0f;
  const GroundTruthRoutes s(step, VehicleModel{});
  EXPECT_FALSE(s.pose_drivable(0, 0, 0));
  EXPECT_TRUE(s.pose_drivable(-3, 0, 0));
  EXPECT_FALSE(s.pose_drivable(-9.9, 0, 0));
  // A mission may not start or end where the vehicle cannot stand, though the lattice node
  // nearest that place is clear: with the step at x = 0.7 m (rough from 0.45 m on), the node
  // x = 0 is clear facing along y (half-width 0.34 m), x = 0.24 m is not in any heading.
  Heightmap step2 = flat(20);
  for (int j = 0; j < step2.ny; ++j)
    for (int i = 0; i < step2.nx; ++i) step2.at(i, j) = step2.x(i) > 0.7 ? 0.3f : 0.0f;
  const GroundTruthRoutes s2(step2, VehicleModel{});
  EXPECT_TRUE(s2.pose_drivable(0, 1, M_PI / 2));
  EXPECT_TRUE(s2.shortest_length(-8, 1, -0.2, 1));
  EXPECT_FALSE(s2.shortest_length(-8, 1, 0.24, 1));
  EXPECT_FALSE(s2.shortest_length(0.24, 1, -8, 1));
}

TEST(GroundTruthRoutes, BadOptionsNameTheField) {
  GroundTruthOptions o;
  o.lattice = 0;
  try {
    GroundTruthRoutes(flat(10), VehicleModel{}, o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "lattice");
  }
}

}  // namespace
}  // namespace muons::sim
