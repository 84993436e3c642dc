#pragma once
// Point-cloud maps of a terrain as a robot's lidar would make them: a spinning 64-beam
// sensor (Ouster OS1-64-like by default) pushbroomed along parallel sweep lines, each ray
// cast against the terrain's triangle mesh (TerrainRayCaster: Embree, then an exact walk, so
// the map is bit-identical on every machine), and the hits voxel-filtered to consistent sampling. Occlusion shadows and range-dependent density are
// what the sensor gives, not a resampled grid. Static stations instead (a terrestrial laser
// scanner on a tripod, unfiltered) give a real TLS scan's 1/r^2 falloff and long shadows.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "heightmap.hpp"
#include "muons/geometry.hpp"

namespace muons::sim {

struct LidarModel {
  int beams = 64;
  double vertical_fov_deg = 33.2;  // centred on elevation_deg (OS1-64 Gen 2: on the horizon)
  double elevation_deg = 0;
  int columns = 1024;              // per revolution
  double max_range = 30;           // m; the OS1-64 reaches 120 m, but beyond 30 m its rings are too sparse to map with
  double min_range = 0.5;          // m; closer returns (the vehicle itself) are dropped
  double mount_height = 2.0;       // m above the ground: a mapping mast
};

struct SweepPlan {
  double line_spacing = 4;   // m between sweep lines (lines run along x)
  double scan_spacing = 1;   // m between scans along a line
  double margin = 2;         // m kept from the map's edge
};

struct LidarMapOptions {
  LidarModel lidar;
  SweepPlan sweep;
  double voxel = 0.1;  // m; 0 disables the filter
  // Static scanner positions (xy; the sensor stands lidar.mount_height above the ground):
  // when given, these replace the sweep.
  std::vector<Eigen::Vector2d> stations;
  // Embree's device configuration (e.g. "threads=1,max_isa=sse2"). The map does not depend on
  // it (nor on the thread count or the CPU): tests compare maps made with different ones.
  std::string embree_config;
};

// A terrestrial laser scanner on a tripod, 1.6 m up: 0.05 deg steps from 45 deg below the
// horizon to the horizon, 0.3 deg in azimuth, 30 m range (about a million points per
// station). With voxel 0, density falls with the square of the range as in a real TLS scan:
// ~0.01 m spacing at 2 m, ~0.15 m at 20 m.
LidarModel tls_scanner();

struct LidarMapStats {
  std::size_t scans = 0, rays = 0, hits = 0, points = 0;
  double ms = 0;
};

// Throws InputError naming the field on bad options.
PointList scan_terrain(const Heightmap& h, const LidarMapOptions& options, LidarMapStats* stats = nullptr);

// Scans one at a time, from where a vehicle carrying the lidar is (a live trial's Husky): the
// terrain's ray caster is built once, the rays and the voxel filter are scan_terrain's.
class LidarScanner {
 public:
  // Throws InputError naming the field on a bad lidar model or voxel.
  LidarScanner(const Heightmap& h, const LidarModel& lidar, double voxel, const std::string& embree_config = "");
  ~LidarScanner();
  LidarScanner(const LidarScanner&) = delete;
  LidarScanner& operator=(const LidarScanner&) = delete;
  // The scan from lidar.mount_height above the ground at (x, y), voxel-filtered; `sensor` (if
  // given) gets where the sensor was. InputError("sensor", ...) off the terrain.
  PointList scan(double x, double y, Eigen::Vector3d* sensor = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Centroid of the points in each occupied voxel of the given size (as PCL's VoxelGrid), in a
// fixed order of summation.
PointList voxel_filter(const PointList& points, double voxel);

}  // namespace muons::sim
