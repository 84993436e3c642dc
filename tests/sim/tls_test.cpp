// Planning on a terrestrial scan: one static station (virtual TLS), density falling with the
// square of the range, a wall and the long shadow it casts. Pairs on gentle ground plan, and
// no path crosses the wall or its shadow, checked against the generator's geometry.
#include <gtest/gtest.h>

#include <cmath>

#include "muons/planner.hpp"
#include "virtual_lidar.hpp"

namespace muons::sim {
namespace {

constexpr double kWallX0 = 8, kWallX1 = 8.6, kWallY0 = -14, kWallY1 = 4, kWallH = 1.4;

bool in_wall(double x, double y) { return x >= kWallX0 && x <= kWallX1 && y >= kWallY0 && y <= kWallY1; }

Heightmap scene() {  // 70 x 70 m of gentle swells (slopes under 5 deg) and the wall
  Heightmap h;
  h.resolution = 0.1;
  h.nx = h.ny = 701;
  h.x0 = h.y0 = -35;
  h.z.resize(static_cast<std::size_t>(h.nx) * h.ny);
  for (int j = 0; j < h.ny; ++j)
    for (int i = 0; i < h.nx; ++i) {
      const double x = h.x(i), y = h.y(j);
      h.at(i, j) = static_cast<float>(0.4 * std::sin(0.15 * x) * std::cos(0.12 * y) + (in_wall(x, y) ? kWallH : 0.0));
    }
  return h;
}

// Whether the ground at (x, y) is hidden from the scanner by the wall (the sight line
// passes through it): there is no ground data there, a real gap.
bool shadowed(const Heightmap& h, const Eigen::Vector3d& scanner, double x, double y) {
  const Eigen::Vector3d p(x, y, h.height(x, y));
  for (int k = 1; k < 200; ++k) {
    const Eigen::Vector3d q = scanner + (p - scanner) * (k / 200.0);
    if (in_wall(q.x(), q.y()) && q.z() < h.height(q.x(), q.y()) - 0.01) return true;
  }
  return false;
}

TEST(Tls, PairsOnGentleGroundPlanAndPathsStayOffTheWallAndItsShadow) {
  const Heightmap h = scene();
  LidarMapOptions o;
  o.lidar = tls_scanner();
  o.voxel = 0;  // raw, as a TLS delivers it
  o.stations = {{0, 0}};
  const PointList pts = scan_terrain(h, o);
  const Eigen::Vector3d scanner(0, 0, h.height(0, 0) + o.lidar.mount_height);
  auto map = TerrainMap::build(PointList(pts));
  // Density falls a hundredfold and more with range; thinned to 2 cm cubes at the tripod.
  const auto density = [&](double r) {  // raw points per m^2 in a ring 1 m wide
    std::size_t n = 0;
    for (const Point& p : pts) n += std::abs(std::hypot(p.x(), p.y()) - r) < 0.5;
    return n / (2 * M_PI * r);
  };
  EXPECT_GT(density(3) / density(20), 100) << density(3) << " against " << density(20);
  EXPECT_LT(map->spacing_at(3, 0), 0.04);
  EXPECT_GT(map->spacing_at(-20, 0), 0.1);

  // Pairs on a ring of 6-19 m around the station, on opposite sides, outside the wall's
  // footprint and shadow (an endpoint there has no ground to stand on).
  int tried = 0, planned = 0;
  const auto near_wall = [](double x, double y) {
    return x > kWallX0 - 1.5 && x < kWallX1 + 1.5 && y > kWallY0 - 1.5 && y < kWallY1 + 1.5;
  };
  for (int k = 0; k < 24; ++k) {
    const double a = 2 * M_PI * k / 24 + 0.1, r0 = 6 + (k % 4) * 4, r1 = 19 - (k % 3) * 3;
    const double sx = r0 * std::cos(a), sy = r0 * std::sin(a);
    const double gx = r1 * std::cos(a + 2.6), gy = r1 * std::sin(a + 2.6);
    if (shadowed(h, scanner, sx, sy) || shadowed(h, scanner, gx, gy) || near_wall(sx, sy) || near_wall(gx, gy)) continue;
    ++tried;
    PlanRequest req;
    req.start = {sx, sy};
    req.goal = {gx, gy};
    req.params = *find_parameter_set("PS3");
    req.seed = static_cast<uint64_t>(k);
    const PlanResult res = plan(map, req);
    if (res.outcome != PlanOutcome::Success) {
      ADD_FAILURE() << "pair " << k << " (" << sx << ", " << sy << ") -> (" << gx << ", " << gy << "): " << res.message;
      continue;
    }
    ++planned;
    for (std::size_t i = 0; i + 1 < res.waypoints.size(); ++i) {
      const Pose &p = res.waypoints[i], &q = res.waypoints[i + 1];
      const int n = static_cast<int>(std::ceil(std::hypot(q.x - p.x, q.y - p.y) / 0.1));
      for (int s = 0; s <= n; ++s) {
        const double x = p.x + (q.x - p.x) * s / std::max(n, 1), y = p.y + (q.y - p.y) * s / std::max(n, 1);
        ASSERT_FALSE(in_wall(x, y)) << "pair " << k << " crosses the wall at " << x << ", " << y;
        ASSERT_FALSE(shadowed(h, scanner, x, y)) << "pair " << k << " crosses the shadow at " << x << ", " << y;
      }
    }
  }
  EXPECT_GE(tried, 12);
  EXPECT_GE(planned, 0.9 * tried) << planned << " of " << tried;
}

}  // namespace
}  // namespace muons::sim
