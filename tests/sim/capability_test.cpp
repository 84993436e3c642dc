// What the simulated Husky can drive, measured by driving it, and the profile made from it.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "../planner/test_maps.hpp"
#include "capability.hpp"
#include "muons/vehicle_profile.hpp"

namespace muons::sim {
namespace {

const VehicleCapability& measured() {
  static const VehicleCapability c = measure_capability();
  return c;
}

// The planner's built-in "husky" profile holds these figures as constants: measuring again
// must give the same vehicle (else the constants in planner/src/vehicle_profile.cpp are stale).
TEST(Capability, TheBuiltInHuskyProfileIsTheMeasuredVehicle) {
  const VehicleModel m = measured_vehicle(measured(), 0.9);
  const VehicleModel& h = find_builtin_profile("husky")->vehicle;
  EXPECT_NEAR(h.roughness_limit, m.roughness_limit, 1e-9);
  EXPECT_NEAR(h.ground_clearance, m.ground_clearance, 1e-9);
  EXPECT_NEAR(h.roll_limit, m.roll_limit, 1e-9);
  EXPECT_NEAR(h.pitch_min, m.pitch_min, 1e-9);
  EXPECT_NEAR(h.pitch_max, m.pitch_max, 1e-9);
  EXPECT_EQ(h.length, m.length);
  EXPECT_EQ(h.width, m.width);
}

TEST(Capability, FiguresAreThoseOfASmallSkidSteerVehicle) {
  const VehicleCapability& c = measured();
  // Steps: more than a pebble, less than the tyre's diameter; a run-up never hurts.
  EXPECT_GT(c.step_from_rest, 0.05);
  EXPECT_LT(c.step_from_rest, 0.33);
  EXPECT_GE(c.step_at_speed, c.step_from_rest - 0.01);
  // A block between the tracks is cleared up to about the belly's height (0.16 m above the ground).
  EXPECT_GT(c.belly_bump, 0.08);
  EXPECT_LT(c.belly_bump, 0.25);
  // Slopes: tyres with mu = 1 climb to about atan(mu) = 45 deg and no further.
  EXPECT_GT(c.climb_deg, 25);
  EXPECT_LT(c.climb_deg, 50);
  EXPECT_GT(c.descent_deg, 25);
  // A series of bumps is harder than one (a tyre between two climbs out of a trench), and a
  // slope with bumps harder than a smooth one.
  EXPECT_GT(c.washboard, 0.03);
  EXPECT_LE(c.washboard, c.step_at_speed + 0.01);
  EXPECT_GT(c.rough_climb_deg, 10);
  EXPECT_LE(c.rough_climb_deg, c.climb_deg + 1);
  EXPECT_GT(c.side_slope_deg, 20);
  EXPECT_LT(c.side_slope_deg, 60);
}

TEST(Capability, MeasuredProfileIsTheCapabilityWithAMargin) {
  const VehicleCapability& c = measured();
  const VehicleModel v = measured_vehicle(c, 0.8);
  EXPECT_NEAR(v.roughness_limit, 0.8 * std::min(c.step_from_rest, c.belly_bump), 1e-12);
  EXPECT_NEAR(v.ground_clearance, 0.8 * c.belly_bump, 1e-12);
  const VehicleModel paper;
  EXPECT_NEAR(-v.pitch_min, std::min(-paper.pitch_min, 0.8 * c.climb_deg * M_PI / 180), 1e-12);
  EXPECT_NEAR(v.pitch_max, std::min(paper.pitch_max, 0.8 * c.descent_deg * M_PI / 180), 1e-12);
  EXPECT_NEAR(v.roll_limit, std::min(paper.roll_limit, 0.8 * c.side_slope_deg * M_PI / 180), 1e-12);
  EXPECT_EQ(v.length, VehicleModel{}.length);  // the footprint stays the Husky's
  EXPECT_EQ(v.rough_climb_base, 0);  // the rough-climb criterion only when asked for
  // With it, the steepest climb is the smooth ramp's on smooth ground and the washboard
  // ramp's over its bumps (0.8 x the washboard figure), each x the margin.
  const VehicleModel r = measured_vehicle(c, 0.8, true);
  EXPECT_NEAR(r.rough_climb_base, 0.8 * c.climb_deg * M_PI / 180, 1e-12);
  EXPECT_NEAR(r.rough_climb_base - r.rough_climb_loss * 0.8 * c.washboard, 0.8 * c.rough_climb_deg * M_PI / 180, 1e-12);
  EXPECT_NO_THROW(r.validate());
  const std::string table = capability_table(c, VehicleModel{}, v);
  EXPECT_NE(table.find("largest step, from rest"), std::string::npos);
  EXPECT_NE(table.find("0.190 m"), std::string::npos);  // the paper's roughness limit beside it
}

TEST(Capability, CachedOnceAndReadBack) {
  test::TempDir dir;
  const VehicleCapability a = cached_capability(dir.file("cache"));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.file("cache")), {}), 1);
  const VehicleCapability b = cached_capability(dir.file("cache"));
  EXPECT_DOUBLE_EQ(a.step_from_rest, b.step_from_rest);
  EXPECT_DOUBLE_EQ(a.side_slope_deg, b.side_slope_deg);
  EXPECT_NEAR(a.climb_deg, measured().climb_deg, 1e-9);  // the same measurement
}

TEST(Husky, PrintsNothingOfDartsOwn) {
  Heightmap flat;
  flat.nx = flat.ny = 101;
  flat.x0 = flat.y0 = -5;
  flat.z.assign(101 * 101, 0.0f);
  testing::internal::CaptureStdout();
  {
    Husky husky(flat);
    husky.place(0, 0, 0);
    for (int i = 0; i < 100; ++i) husky.step({1.0, 0.0});
  }
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
}

}  // namespace
}  // namespace muons::sim
