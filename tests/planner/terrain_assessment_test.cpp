#include "muons/terrain_assessor.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "muons/error.hpp"
#include "muons/point_cloud_io.hpp"
#include "test_maps.hpp"

namespace muons {
namespace {

using synthetic::sample_heightfield;

TerrainAssessor assessor(std::shared_ptr<const TerrainMap> map) { return TerrainAssessor(std::move(map), VehicleModel{}); }

// Roll and pitch of a vehicle with heading yaw on the plane z = a x + b y, from the
// geometry of the plane's forward and lateral directions (independent of TA's formula).
void plane_truth(double a, double b, double yaw, double& roll, double& pitch) {
  const Eigen::Vector3d n = Eigen::Vector3d(-a, -b, 1).normalized();
  const Eigen::Vector3d f =
      Eigen::Vector3d(std::cos(yaw), std::sin(yaw), a * std::cos(yaw) + b * std::sin(yaw)).normalized();
  pitch = -std::asin(f.z());                          // REP-103: nose up is negative
  roll = std::asin(n.cross(f).z() / std::cos(pitch));  // body y = z x x; left side up is positive
}

TEST(TerrainAssessment, TiltedPlanesGiveRollAndPitchWithin1mrad) {
  const double slopes[][2] = {{0, 0}, {0.2, 0}, {0, 0.3}, {-0.25, 0.15}, {0.4, -0.2}, {0.05, 0.45}};
  for (const auto& s : slopes) {
    const double a = s[0], b = s[1];
    auto map = test::heightfield_map(-4, -4, 4, 4, [&](double x, double y) { return a * x + b * y + 1.0; });
    const TerrainAssessor ta = assessor(map);
    for (double yaw : {0.0, 0.7, 1.5708, 2.5, -2.0}) {
      double roll, pitch;
      plane_truth(a, b, yaw, roll, pitch);
      const Assessment r = ta.assess(0.3, -0.2, yaw);
      EXPECT_NEAR(r.pose.roll, roll, 1e-3) << "a=" << a << " b=" << b << " yaw=" << yaw;
      EXPECT_NEAR(r.pose.pitch, pitch, 1e-3) << "a=" << a << " b=" << b << " yaw=" << yaw;
      EXPECT_NEAR(r.pose.z, a * 0.3 - b * 0.2 + 1.0, 5e-3);
      EXPECT_LT(r.roughness, 0.01);
      EXPECT_GT(r.points, 40);
    }
  }
}

TEST(TerrainAssessment, RollAndPitchLimitsAndTheirSigns) {
  // 0.8 rise per metre along x (38.7 deg): too steep to climb (pitch < -0.61) but fine to
  // descend (pitch < 0.785); sideways it exceeds the roll limit.
  auto map = test::heightfield_map(-4, -4, 4, 4, [](double x, double) { return 0.8 * x; });
  const TerrainAssessor ta = assessor(map);
  const Assessment up = ta.assess(0, 0, 0.0), down = ta.assess(0, 0, M_PI), side = ta.assess(0, 0, M_PI / 2);
  EXPECT_EQ(up.reason, TaReason::Pitch);
  EXPECT_NEAR(up.pose.pitch, -std::atan(0.8), 1e-3);
  EXPECT_TRUE(down.traversable) << ta_reason_name(down.reason);
  EXPECT_NEAR(down.pose.pitch, std::atan(0.8), 1e-3);
  EXPECT_EQ(side.reason, TaReason::Roll);
  EXPECT_NEAR(std::abs(side.pose.roll), std::atan(0.8), 1e-3);
}

TEST(TerrainAssessment, AForgivenStartExcusesNoSteeperGround) {
  // Level for x < 0, then steepening (z = 0.255 x^2: 0.57 rad at x = 1.25, 0.80 at 2).
  auto map = test::heightfield_map(-3, -3, 4, 3, [](double x, double) { return x < 0 ? 0.0 : 0.255 * x * x; });
  const auto across = [&](const TerrainAssessor& ta, double x) { return ta.assess(x, 0, M_PI / 2); };
  {
    // A start at the foot: the slope within its forgiven radius is still too steep.
    TerrainAssessor ta = assessor(map);
    const Assessment foot = across(ta, 0.2);
    ASSERT_LT(std::abs(foot.pose.roll), 0.2);
    ta.forgive_footprint({0.2, 0, foot.pose.z}, 1.2, foot);
    const Assessment steep = across(ta, 1.3);
    EXPECT_EQ(steep.reason, TaReason::Roll);
    EXPECT_FALSE(steep.traversable);
  }
  {
    // A start on the slope (0.67 rad): ground as steep or less is forgiven, steeper is not.
    TerrainAssessor ta = assessor(map);
    const Assessment start = across(ta, 1.6);
    ASSERT_EQ(start.reason, TaReason::Roll);
    ta.forgive_footprint({1.6, 0, start.pose.z}, 1.2, start);
    const Assessment below = across(ta, 1.3), above = across(ta, 2.1);
    EXPECT_EQ(below.reason, TaReason::Roll);
    EXPECT_TRUE(below.traversable && below.forgiven);
    EXPECT_EQ(above.reason, TaReason::Roll);
    EXPECT_FALSE(above.traversable);
  }
  {
    // A start of unknown attitude forgives everything within the radius.
    TerrainAssessor ta = assessor(map);
    ta.forgive_footprint({1.6, 0, across(ta, 1.6).pose.z}, 1.2);
    EXPECT_TRUE(across(ta, 2.1).forgiven);
  }
}

TEST(TerrainAssessment, AHolesRimOnADtmGrowsThePatchInsteadOfReadingSparse) {
  // Level 2 m posts with a 5 m hole: the density reads the cells it cuts sparser than the
  // median, and a 3 x 2.7 m footprint there is judged on a patch grown to that spacing.
  PointList posts;
  for (const Point& p : synthetic::sample_heightfield(-40, -40, 40, 40, 2.0, [](double, double) { return 0.0; }, 1, 0.0))
    if (std::hypot(p.x() - 5, p.y() - 5) > 5) posts.push_back(p);
  const auto map = TerrainMap::build(std::move(posts));
  VehicleModel rover;
  rover.length = 3.0;
  rover.width = 2.7;
  const TerrainAssessor ta(map, rover);
  int rims = 0;
  for (double x = -15; x <= 25; x += 1)
    for (double y = -15; y <= 25; y += 1) {
      const double sp = map->spacing_at(x, y), gap = std::hypot(x - 5, y - 5) - 5;
      if (sp <= map->stats().spacing * 1.01 || gap < 4) continue;  // rims only, the footprint clear of the hole
      ++rims;
      const Assessment a = ta.assess(x, y, 0);
      EXPECT_TRUE(a.traversable) << x << ", " << y << " (spacing " << sp << "): " << ta_reason_name(a.reason);
    }
  EXPECT_GT(rims, 10);
}

TEST(TerrainAssessment, A25cmStepIsRoughA10cmStepIsNot) {
  for (double h : {0.25, 0.10}) {
    auto map = test::heightfield_map(-3, -3, 3, 3, [&](double x, double) { return x > 0 ? h : 0.0; });
    const Assessment r = assessor(map).assess(0, 0, 0.0);
    if (h > 0.19) {
      EXPECT_EQ(r.reason, TaReason::Rough) << ta_reason_name(r.reason);
      EXPECT_GT(r.roughness, 0.19);
    } else {
      EXPECT_TRUE(r.traversable) << ta_reason_name(r.reason) << " roughness " << r.roughness;
      EXPECT_LT(r.roughness, 0.19);
    }
  }
}

TEST(TerrainAssessment, HolesMapEdgesAndObstaclesAreUntraversable) {
  PointList pts = sample_heightfield(-5, -5, 5, 5, 0.1, [](double, double) { return 0.0; });
  // A 0.8 m square hole at (2, 0) and a 1.2 m tall post (0.2 m square) at (-2, 0).
  pts.erase(std::remove_if(pts.begin(), pts.end(),
                           [](const Point& p) { return std::abs(p.x() - 2) < 0.4f && std::abs(p.y()) < 0.4f; }),
            pts.end());
  for (const Point& p : sample_heightfield(-2.1, -0.1, -1.9, 0.1, 0.05, [](double, double) { return 1.2; }))
    pts.push_back(p);
  auto map = TerrainMap::build(pts);
  const TerrainAssessor ta = assessor(map);
  EXPECT_TRUE(ta.assess(0, 0, 0).traversable);
  EXPECT_EQ(ta.assess(2.0, 0.0, 0.3).reason, TaReason::Hole);  // no surface under the pose
  const Assessment part = ta.assess(2.0, 0.45, M_PI / 2);      // ground under it, hole under its rear
  EXPECT_EQ(part.reason, TaReason::Hole);
  EXPECT_GT(part.points, 20);
  EXPECT_EQ(ta.assess(4.8, 0, 0).reason, TaReason::Hole);  // half the footprint off the map edge
  EXPECT_EQ(ta.assess(-4.9, -4.9, 0.8).reason, TaReason::Hole);
  EXPECT_EQ(ta.assess(7, 0, 0).reason, TaReason::OffMap);
  EXPECT_EQ(ta.assess(-1.7, 0.1, 0, 0.5).reason, TaReason::Obstacle);  // the post inside the footprint
  EXPECT_TRUE(ta.assess(-1.0, 0.1, 0, 0.5).traversable);               // the post just behind it
  // Far beyond any map (a fuzzer's AssessTerrain pose): off the map, not an Embree abort.
  for (double far : {1e300, -1e300, 3e18, 1e17})
    EXPECT_EQ(ta.assess(far, 0, 0).reason, TaReason::OffMap) << far;
  EXPECT_EQ(ta.assess(0, 0, 0, 1e300).reason, TaReason::Hole);  // a ray from absurdly high: no surface
  EXPECT_FALSE(map->caster().surface_below(0, 0, 1, std::nan("")));
}

TEST(TerrainAssessment, EdgeCheckFindsWhatWaypointsMiss) {
  // A 0.3 m high, 0.3 m wide kerb across x = 0 between two flat waypoints.
  auto map = test::heightfield_map(-4, -3, 4, 3, [](double x, double) { return std::abs(x) < 0.15 ? 0.3 : 0.0; });
  const TerrainAssessor ta = assessor(map);
  const Pose a{-2, 0, 0, 0, 0, 0};
  EXPECT_TRUE(ta.assess(-2, 0, 0).traversable);
  EXPECT_TRUE(ta.assess(2, 0, 0).traversable);
  const EdgeCheck full = ta.check_edge(a, 2, 0, 0.25, true);
  EXPECT_FALSE(full.ok);
  EXPECT_EQ(full.failure.reason, TaReason::Rough);
  EXPECT_LT(std::abs(full.failure.pose.x), 1.0);
  EXPECT_GE(full.samples, 5);  // stops at the kerb, a quarter of the way in
  const EdgeCheck paper = ta.check_edge(a, 2, 0, 0.25, false);
  EXPECT_TRUE(paper.ok);
  EXPECT_EQ(paper.samples, 1);
  EXPECT_NEAR(paper.end_z, 0.0, 1e-3);
}

TEST(TerrainAssessment, PicksTheLevelOfAMultiLevelMap) {
  PointList pts = sample_heightfield(-10, -10, 10, 10, 0.1, [](double, double) { return 0.0; });
  PointList deck = sample_heightfield(-2, -10, 2, 10, 0.1, [](double, double) { return 3.0; }, 2);
  pts.insert(pts.end(), deck.begin(), deck.end());
  const TerrainAssessor ta = assessor(TerrainMap::build(pts));
  const Assessment on_deck = ta.assess(0, 0, M_PI / 2), under = ta.assess(0, 0, M_PI / 2, 1.0);
  EXPECT_TRUE(on_deck.traversable);
  EXPECT_NEAR(on_deck.pose.z, 3.0, 1e-3);
  EXPECT_TRUE(under.traversable) << ta_reason_name(under.reason);  // the deck is far above the body
  EXPECT_NEAR(under.pose.z, 0.0, 1e-3);
}

TEST(TerrainAssessment, RefusesMapsTooSparseForTheFootprint) {
  const std::string dir = MUONS_REALMAPS_DIR;
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no real maps at " << dir;
  // The ISPRS scan (0.15-0.5 points per m^2) would need a patch over twice the Husky's size.
  for (const char* name : {"isprs_samp52-utm.pcd"}) {
    auto map = TerrainMap::build(load_point_cloud(dir + "/" + name).points);
    try {
      assessor(map);
      ADD_FAILURE() << name << " should be refused";
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "map");
      EXPECT_NE(std::string(e.what()).find("too sparse"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("% of the map"), std::string::npos) << e.what();
    }
  }
  // New Mexico's airborne scan resolves a plane on 2.5 spacings, just under twice the
  // Husky's width: the Husky is judged on that patch, not on its footprint.
  auto nm = TerrainMap::build(load_point_cloud(dir + "/pdal_4_6_crop_newmexico.pcd").points);
  const TerrainAssessor husky(nm, VehicleModel{});
  EXPECT_NEAR(husky.patch_width(), 2.5 * nm->stats().spacing, 1e-9);
  EXPECT_GT(husky.patch_width(), VehicleModel{}.width);
  EXPECT_LE(husky.patch_width(), 2 * VehicleModel{}.width);
  // A vehicle large enough for the scan's density is judged on its footprint, and TA never
  // passes a patch with fewer points than the vehicle's minimum.
  EXPECT_GT(nm->stats().roughness_radius, 0.25f);  // widened to the map's density
  VehicleModel big;
  big.length = big.width = 1.6;
  const TerrainAssessor ta(nm, big);
  const Bounds& b = nm->bounds();
  int passed = 0;
  for (double x = b.min.x() + 2; x < b.max.x() - 2; x += 1.0)
    for (double y = b.min.y() + 2; y < b.max.y() - 2; y += 1.0) {
      const Assessment a = ta.assess(x, y, 0.4);
      if (!a.traversable) continue;
      ++passed;
      EXPECT_GE(a.points, big.min_patch_points);
    }
  EXPECT_GT(passed, 10);
}

TEST(TerrainAssessment, BadVehicleModelsNameTheField) {
  auto map = test::heightfield_map(-2, -2, 2, 2, [](double, double) { return 0.0; });
  const auto field_of = [&](VehicleModel v) {
    try {
      TerrainAssessor(map, v);
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string("none");
  };
  VehicleModel v;
  v.length = -1;
  EXPECT_EQ(field_of(v), "vehicle.length");
  v = {};
  v.roll_limit = NAN;
  EXPECT_EQ(field_of(v), "vehicle.roll_limit");
  v = {};
  v.pitch_min = 0.2;
  EXPECT_EQ(field_of(v), "vehicle.pitch_min");
  v = {};
  v.roughness_limit = 0;
  EXPECT_EQ(field_of(v), "vehicle.roughness_limit");
  v = {};
  v.width = 1.1e15;  // a fuzzer's footprint: refused, not a scan of the whole map per pose
  EXPECT_EQ(field_of(v), "vehicle.width");
  v = {};
  v.patch_band = 1e9;
  EXPECT_EQ(field_of(v), "vehicle.patch_band");
  v = {};
  v.slide_per_roll = -1;
  EXPECT_EQ(field_of(v), "vehicle.slide_per_roll");
  v.slide_per_roll = 25;
  EXPECT_EQ(field_of(v), "vehicle.slide_per_roll");
  EXPECT_EQ(field_of(VehicleModel{}), "none");
}

// Body clearance: a block under the belly that the paper's roughness limit lets pass is
// refused once ground_clearance is set; the same block under a tyre (which the tyre climbs,
// tilting the chassis) is not; and bad wheel layouts are errors naming the field.
TEST(TerrainAssessment, ClearanceCatchesGroundUnderTheBelly) {
  const auto block_at = [](double bx, double by) {
    return test::heightfield_map(-4, -4, 4, 4, [=](double x, double y) {
      return (std::abs(x - bx) <= 0.1 && std::abs(y - by) <= 0.1) ? 0.12 : 0.0;
    }, 0.05);
  };
  VehicleModel paper, checked;
  checked.ground_clearance = 0.09;
  auto belly = block_at(0, 0);
  const Assessment p = TerrainAssessor(belly, paper).assess(0, 0, 0);
  EXPECT_TRUE(p.traversable) << ta_reason_name(p.reason) << " " << p.roughness;  // roughness < 0.19
  const Assessment c = TerrainAssessor(belly, checked).assess(0, 0, 0);
  EXPECT_EQ(c.reason, TaReason::Clearance);
  // A lower block clears the belly.
  auto low = test::heightfield_map(-4, -4, 4, 4, [](double x, double y) {
    return (std::abs(x) <= 0.1 && std::abs(y) <= 0.1) ? 0.05 : 0.0;
  }, 0.05);
  EXPECT_TRUE(TerrainAssessor(low, checked).assess(0, 0, 0).traversable);
  // Under the front-left tyre (wheelbase 0.512, track 0.5708): the tyre climbs it.
  auto tyre = block_at(0.256, 0.285);
  const Assessment t = TerrainAssessor(tyre, checked).assess(0, 0, 0);
  EXPECT_TRUE(t.traversable) << ta_reason_name(t.reason);
  // Flat ground passes, off by default costs nothing.
  auto flat = test::heightfield_map(-4, -4, 4, 4, [](double, double) { return 0.0; }, 0.05);
  EXPECT_TRUE(TerrainAssessor(flat, checked).assess(0.5, 0.5, 1.0).traversable);
  VehicleModel bad = checked;
  bad.wheelbase = 2.0;
  try {
    TerrainAssessor(flat, bad);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "vehicle.wheelbase");
  }
  bad = paper;
  bad.ground_clearance = -0.1;
  EXPECT_THROW(TerrainAssessor(flat, bad), InputError);
}

TEST(TerrainAssessment, TrackingMarginChecksTheGroundBesideTheFootprint) {
  // A 0.25 m step 0.65 m to the left of the path and a 1 m post 0.6 m to the right: beyond
  // the footprint (0.34 m) and the 0.25 m reach of its points' roughness, inside a 0.3 m margin.
  auto map = test::heightfield_map(-4, -4, 4, 4, [](double x, double y) {
    if (x < 0 && y > 0.62) return 0.25;
    if (x > 2 && x < 2.2 && y < -0.58 && y > -0.67) return 1.0;
    return 0.0;
  }, 0.05);
  VehicleModel plain, tracked;
  tracked.tracking_margin = 0.3;
  const TerrainAssessor p(map, plain), t(map, tracked);
  const Assessment beside_step = p.assess(-1.5, 0, 0.0);
  EXPECT_TRUE(beside_step.traversable) << ta_reason_name(beside_step.reason);
  EXPECT_LT(beside_step.roughness, 0.05);
  const Assessment corridor_step = t.assess(-1.5, 0, 0.0);
  EXPECT_EQ(corridor_step.reason, TaReason::Rough) << ta_reason_name(corridor_step.reason);
  EXPECT_GT(corridor_step.roughness, 0.19);  // reported as found, beside the footprint
  // Roll, pitch and the patch are the footprint's own: the step does not tilt the fit.
  EXPECT_NEAR(corridor_step.pose.roll, beside_step.pose.roll, 1e-9);
  EXPECT_EQ(corridor_step.points, beside_step.points);
  EXPECT_TRUE(p.assess(2.1, 0, 0.0).traversable);
  EXPECT_EQ(t.assess(2.1, 0, 0.0).reason, TaReason::Obstacle);
  // Facing along y the same step lies ahead, beyond the footprint's length: the margin is lateral.
  const Assessment ahead = t.assess(-1.5, -0.35, M_PI / 2);
  EXPECT_TRUE(ahead.traversable) << ta_reason_name(ahead.reason) << " " << ahead.roughness;
  // Far from both the margin changes nothing.
  EXPECT_TRUE(t.assess(1.0, -2.0, 0.3).traversable);
  VehicleModel bad;
  bad.tracking_margin = -0.1;
  try {
    TerrainAssessor(map, bad);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "vehicle.tracking_margin");
  }
}

TEST(TerrainAssessment, DriftMarginKeepsPosesAwayFromADrop) {
  // A 1 m drop at y = 0.6 m: the footprint (0.34 m each side) on the line y = 0 and the 0.25 m
  // reach of its points' roughness stay on the level, but the vehicle drifted 0.4 m left would
  // hang over the edge.
  auto map = test::heightfield_map(-4, -4, 4, 4, [](double, double y) { return y > 0.6 ? -1.0 : 0.0; }, 0.05);
  VehicleModel plain, drifting;
  drifting.drift_margin = 0.4;
  const TerrainAssessor p(map, plain), d(map, drifting);
  const Assessment on_line = p.assess(0, 0, 0.0);
  ASSERT_TRUE(on_line.traversable) << ta_reason_name(on_line.reason);
  EXPECT_FALSE(on_line.beside);
  const Assessment drifted = d.assess(0, 0, 0.0);
  EXPECT_FALSE(drifted.traversable);
  EXPECT_TRUE(drifted.beside);
  EXPECT_NE(drifted.reason, TaReason::Traversable);
  EXPECT_NEAR(drifted.pose.roll, on_line.pose.roll, 1e-12);  // the pose is the footprint's own
  EXPECT_NEAR(drifted.pose.z, on_line.pose.z, 1e-12);
  // Facing along y the drift is along x, on level ground; away from the bank nothing changes.
  EXPECT_TRUE(d.assess(0, -0.2, M_PI / 2).traversable);
  EXPECT_TRUE(d.assess(0, -1.5, 0.0).traversable);
  // Both sides count: with the bank on the right (facing -x) the same pose fails too.
  EXPECT_FALSE(d.assess(0, 0, M_PI).traversable);
  VehicleModel bad;
  bad.drift_margin = -0.1;
  try {
    TerrainAssessor(map, bad);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "vehicle.drift_margin");
  }
}

TEST(TerrainAssessment, SlideKeepsTiltedPosesAwayFromADropDownhill) {
  // A 0.2 rad side slope falling towards +y, cut by a 1 m drop at y = 0.75 m: facing +x the
  // ground falls to the left. Without a slide the footprint on y = 0 passes (0.34 m to its
  // side and the 0.25 m reach of its points' roughness stay short of the edge).
  const double tan_slope = std::tan(0.2);
  auto map = test::heightfield_map(-4, -4, 4, 4, [&](double, double y) { return -tan_slope * y - (y > 0.75 ? 1.0 : 0.0); }, 0.05);
  VehicleModel plain, sliding;
  sliding.slide_per_roll = 3.0;  // 0.2 rad: 0.6 m downhill, over the edge
  const TerrainAssessor p(map, plain), s(map, sliding);
  const Assessment on_line = p.assess(0, 0, 0.0);
  ASSERT_TRUE(on_line.traversable) << ta_reason_name(on_line.reason);
  EXPECT_NEAR(std::abs(on_line.pose.roll), 0.2, 0.02);
  const Assessment slid = s.assess(0, 0, 0.0);
  EXPECT_FALSE(slid.traversable);
  EXPECT_TRUE(slid.beside);
  EXPECT_NEAR(slid.pose.roll, on_line.pose.roll, 1e-12);  // the pose is the footprint's own
  // Facing -x the downhill side is the right: the same pose fails.
  EXPECT_FALSE(s.assess(0, 0, M_PI).traversable);
  // Only downhill counts: with the drop uphill (a mirror map, falling away from it) it passes,
  // where a drift margin of the same 0.6 m would fail it.
  auto uphill = test::heightfield_map(-4, -4, 4, 4, [&](double, double y) { return tan_slope * y - (y > 0.75 ? 1.0 : 0.0); }, 0.05);
  VehicleModel drifting;
  drifting.drift_margin = 0.6;
  EXPECT_TRUE(TerrainAssessor(uphill, sliding).assess(0, 0, 0.0).traversable);
  EXPECT_FALSE(TerrainAssessor(uphill, drifting).assess(0, 0, 0.0).traversable);
  // On level ground nothing slides: the drop 0.6 m away leaves the pose alone.
  auto level = test::heightfield_map(-4, -4, 4, 4, [](double, double y) { return y > 0.6 ? -1.0 : 0.0; }, 0.05);
  EXPECT_TRUE(TerrainAssessor(level, sliding).assess(0, 0, 0.0).traversable);
}

}  // namespace
}  // namespace muons
