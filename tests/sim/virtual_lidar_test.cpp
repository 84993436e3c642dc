#include "virtual_lidar.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "fractal_terrain.hpp"
#include "muons/error.hpp"
#include "muons/terrain_assessor.hpp"
#include "test_heightmaps.hpp"

namespace muons::sim {
namespace {

Heightmap flat(double size) { return test::plane(size); }

// A 30 m square of a terrain class.
Heightmap small_terrain(const char* name) {
  TerrainSpec t = terrain_preset(name);
  t.size = 30;
  return generate_terrain(t);
}

TEST(VirtualLidar, ScansLieOnTheSurfaceAndAreVoxelFiltered) {
  const Heightmap h = small_terrain("T1");
  LidarMapOptions o;
  o.sweep.line_spacing = 6;
  o.sweep.scan_spacing = 4;
  LidarMapStats st;
  const PointList pts = scan_terrain(h, o, &st);
  EXPECT_GT(st.hits, st.points);  // the filter merged returns
  EXPECT_GT(st.points, 40000u);
  for (std::size_t i = 0; i < pts.size(); i += 37) {
    ASSERT_TRUE(h.contains(pts[i].x(), pts[i].y()));
    EXPECT_NEAR(pts[i].z(), h.height(pts[i].x(), pts[i].y()), 0.06);  // voxel centroids stay on the surface
  }
  // Dense enough for terrain assessment with the Husky's footprint.
  auto map = TerrainMap::build(PointList(pts));
  EXPECT_LT(map->stats().spacing, 0.17);
  EXPECT_NO_THROW(TerrainAssessor(map, VehicleModel{}));
  EXPECT_EQ(scan_terrain(h, o), pts);  // deterministic
}

TEST(VirtualLidar, TallObstaclesCastShadows) {
  Heightmap h = flat(40);
  // A 3 m high, 2 m thick wall across y in [-3, 3] at x = 4.
  for (int j = 0; j < h.ny; ++j)
    for (int i = 0; i < h.nx; ++i)
      if (h.x(i) > 3 && h.x(i) < 5 && std::abs(h.y(j)) < 3) h.at(i, j) = 3.0f;
  LidarMapOptions o;
  o.sweep.margin = 20;  // a single scan at the origin
  o.sweep.line_spacing = o.sweep.scan_spacing = 100;
  const PointList pts = scan_terrain(h, o);
  int behind = 0, beside = 0;
  for (const Point& p : pts) {
    if (p.x() > 6 && p.x() < 12 && std::abs(p.y()) < 1 && p.z() < 0.1f) ++behind;
    if (p.x() < -6 && p.x() > -12 && std::abs(p.y()) < 1 && p.z() < 0.1f) ++beside;  // same range, open view
  }
  EXPECT_EQ(behind, 0);  // in the wall's shadow
  EXPECT_GT(beside, 50);
}

// A vehicle's lidar, one scan at a time: the same rays and filter as a map's static station.
TEST(VirtualLidar, AScannerOnAVehicleSeesWhatAStationThereSees) {
  const Heightmap h = small_terrain("T2");
  LidarMapOptions o;
  o.lidar.mount_height = 0.7;
  o.stations = {{2.5, -1.5}};
  const LidarScanner scanner(h, o.lidar, o.voxel);
  Eigen::Vector3d sensor;
  const PointList scan = scanner.scan(2.5, -1.5, &sensor);
  EXPECT_EQ(scan, scan_terrain(h, o));
  EXPECT_GT(scan.size(), 1000u);
  EXPECT_NEAR(sensor.z(), h.height(2.5, -1.5) + 0.7, 1e-9);
  EXPECT_EQ(scanner.scan(2.5, -1.5), scan);  // deterministic
  try {
    scanner.scan(40, 0);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "sensor");
  }
  LidarModel low = o.lidar;
  low.mount_height = -1;
  EXPECT_THROW(LidarScanner(h, low, 0.1), InputError);
}

TEST(VirtualLidar, BadOptionsNameTheField) {
  LidarMapOptions o;
  o.lidar.beams = 0;
  try {
    scan_terrain(flat(10), o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "lidar.beams");
  }
}

}  // namespace
}  // namespace muons::sim
