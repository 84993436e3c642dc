// Keep-out zones (PlanRequest::keep_out): ground no pose of a path may reach into, whatever
// TA says of it.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "muons/error.hpp"
#include "muons/keep_out.hpp"
#include "muons/planner.hpp"
#include "muons/synthetic_terrain.hpp"

namespace muons {
namespace {

std::shared_ptr<const TerrainMap> flat_map(const Eigen::Vector3d& origin = Eigen::Vector3d::Zero()) {
  PointList pts = synthetic::sample_heightfield(-12, -6, 12, 6, 0.1, [](double, double) { return 0.0; });
  return TerrainMap::build(std::move(pts), {}, origin);
}

PlanRequest straight_across(uint64_t seed = 3) {
  PlanRequest r;
  r.start = {-9, 0};
  r.goal = {9, 0};
  r.params = *find_parameter_set("PS3");
  r.seed = seed;
  return r;
}

// Whether the vehicle's footprint reaches into `zone` anywhere along the path (every 5 cm,
// heading along each segment), in the path's own coordinates.
bool path_enters(const std::vector<Pose>& path, const KeepOutZone& zone, const VehicleModel& v) {
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const double dx = path[i + 1].x - path[i].x, dy = path[i + 1].y - path[i].y, yaw = std::atan2(dy, dx);
    const int n = std::max(1, static_cast<int>(std::ceil(std::hypot(dx, dy) / 0.05)));
    for (int k = 0; k <= n; ++k)
      if (footprint_in_zone(zone, path[i].x + dx * k / n, path[i].y + dy * k / n, yaw, v.length, v.width)) return true;
  }
  return false;
}

TEST(KeepOut, APathGoesAroundAZoneOnGroundTaPasses) {
  const auto map = flat_map();
  PlanRequest req = straight_across();
  const KeepOutZone zone{0, 0, 2.0};
  const PlanResult free = plan(map, req);
  ASSERT_EQ(free.outcome, PlanOutcome::Success) << free.message;
  ASSERT_TRUE(path_enters(free.waypoints, zone, req.vehicle)) << "on flat ground the path runs straight through it";

  req.keep_out = {zone};
  const PlanResult res = plan(map, req);
  ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  EXPECT_FALSE(path_enters(res.waypoints, zone, req.vehicle));
  EXPECT_GT(res.path_length, free.path_length + 0.5) << "a detour";
  // TA itself says why the zone's ground is refused.
  TerrainAssessor ta(map, req.vehicle);
  ta.keep_out({zone});
  EXPECT_EQ(ta.assess(0, 0, 0).reason, TaReason::KeepOut);
  EXPECT_EQ(ta.assess(0, 2.0 + req.vehicle.width / 2 - 0.05, 0).reason, TaReason::KeepOut) << "the footprint's side reaches in";
  EXPECT_TRUE(ta.assess(0, 2.0 + req.vehicle.width / 2 + 0.05, 0).traversable);
}

TEST(KeepOut, ZonesAcrossTheWholeMapLeaveNoPathAndSaySo) {
  const auto map = flat_map();
  PlanRequest req = straight_across();
  req.options.birrt_max_iterations = 3000;
  for (double y = -6; y <= 6; y += 1.0) req.keep_out.push_back({0, y, 0.8});
  const PlanResult res = plan(map, req);
  ASSERT_EQ(res.outcome, PlanOutcome::NoPath) << res.message;
  ASSERT_TRUE(res.frontier);
  ASSERT_FALSE(res.frontier->blocked_by.empty());
  EXPECT_EQ(res.frontier->blocked_by.front().first, "keep_out");
}

TEST(KeepOut, ZonesAreInTheMapFilesCoordinates) {
  const Eigen::Vector3d origin(500000, 4000000, 100);
  const auto map = flat_map(origin);
  PlanRequest req = straight_across();
  req.start.x += origin.x();
  req.start.y += origin.y();
  req.goal.x += origin.x();
  req.goal.y += origin.y();
  const KeepOutZone zone{origin.x(), origin.y(), 2.0};
  req.keep_out = {zone};
  const PlanResult res = plan(map, req);
  ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  EXPECT_FALSE(path_enters(res.waypoints, zone, req.vehicle));
  EXPECT_GT(std::abs(res.waypoints[res.waypoints.size() / 2].y - origin.y()), 1.0) << "the path bends around the zone";
}

TEST(KeepOut, AForgivenStartIsNotForgivenAZone) {
  const auto map = flat_map();
  PlanRequest req = straight_across();
  req.allow_untraversable_start = true;
  req.options.birrt_max_iterations = 3000;
  // Beside the start, not holding it: the start's own footprint reaches in.
  req.keep_out = {{-9, 0.6, 0.4}};
  const PlanResult res = plan(map, req);
  EXPECT_NE(res.outcome, PlanOutcome::Success) << "the vehicle may not stand in the zone, forgiven start or not";
  ASSERT_TRUE(res.start_assessment);
  EXPECT_EQ(res.start_assessment->reason, TaReason::KeepOut);
}

TEST(KeepOut, BadZonesAreRefusedNamingTheZone) {
  const auto map = flat_map();
  const auto field_of = [&](std::vector<KeepOutZone> zones) -> std::string {
    PlanRequest req = straight_across();
    req.keep_out = std::move(zones);
    try {
      plan(map, req);
    } catch (const InputError& e) {
      return e.what();
    }
    return "accepted";
  };
  EXPECT_EQ(field_of({{0, 0, 1}, {0, 0, 0}}).rfind("keep_out[1].radius", 0), 0u);
  EXPECT_EQ(field_of({{0, 0, -1}}).rfind("keep_out[0].radius", 0), 0u);
  EXPECT_EQ(field_of({{NAN, 0, 1}}).rfind("keep_out[0]", 0), 0u);
  EXPECT_EQ(field_of({{0, 0, 1e9}}).rfind("keep_out[0].radius", 0), 0u);
  const std::string start = field_of({{-9.5, 0, 1}});
  EXPECT_EQ(start.rfind("keep_out[0]", 0), 0u) << start;
  EXPECT_NE(start.find("holds the start"), std::string::npos) << start;
  EXPECT_NE(field_of({{9, 0.2, 1}}).find("holds the goal"), std::string::npos);
}

}  // namespace
}  // namespace muons
