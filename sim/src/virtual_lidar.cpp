#include "virtual_lidar.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "muons/error.hpp"
#include "terrain_ray_caster.hpp"

namespace muons::sim {
LidarModel tls_scanner() {
  LidarModel m;
  m.beams = 900;  // 0.05 deg steps over 45 deg
  m.vertical_fov_deg = 45;
  m.elevation_deg = -22.5;  // from 45 deg down to the horizon
  m.columns = 1200;         // 0.3 deg
  m.max_range = 30;
  m.min_range = 1.0;
  m.mount_height = 1.6;
  return m;
}

namespace {

void validate(const LidarModel& L, double voxel) {
  if (L.beams < 1 || L.beams > 1024) throw InputError("lidar.beams", "must be in [1, 1024]");
  if (L.columns < 1 || L.columns > 16384) throw InputError("lidar.columns", "must be in [1, 16384]");
  if (!(L.vertical_fov_deg > 0 && L.vertical_fov_deg < 180)) throw InputError("lidar.vertical_fov_deg", "must be in (0, 180)");
  if (!(L.max_range > L.min_range && L.min_range >= 0)) throw InputError("lidar.max_range", "must exceed min_range >= 0");
  if (!(L.mount_height >= 0) || !std::isfinite(L.mount_height)) throw InputError("lidar.mount_height", "must be a finite number >= 0");
  if (!(voxel >= 0)) throw InputError("voxel", "must be >= 0");
}

// One revolution's ray directions, beam-major.
std::vector<Eigen::Vector3d> beam_directions(const LidarModel& L) {
  std::vector<Eigen::Vector3d> dirs;
  for (int b = 0; b < L.beams; ++b) {
    const double el = (L.elevation_deg + (L.beams == 1 ? 0.0 : (-0.5 + static_cast<double>(b) / (L.beams - 1)) * L.vertical_fov_deg)) *
                      M_PI / 180;
    for (int c = 0; c < L.columns; ++c) {
      const double az = 2 * M_PI * c / L.columns;
      dirs.emplace_back(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    }
  }
  return dirs;
}

// The hits of one revolution from `sensor`, in ray order.
PointList revolution(const TerrainRayCaster& caster, const Eigen::Vector3d& sensor, const std::vector<Eigen::Vector3d>& dirs,
                     const LidarModel& L) {
  PointList hits;
  for (const Eigen::Vector3d& d : dirs)
    if (const auto t = caster.first_hit(sensor, d, L.min_range, L.max_range)) hits.push_back((sensor + *t * d).cast<float>());
  return hits;
}

}  // namespace

struct LidarScanner::Impl {
  const Heightmap& h;
  LidarModel lidar;
  double voxel;
  TerrainRayCaster caster;
  std::vector<Eigen::Vector3d> dirs;
  Impl(const Heightmap& hm, const LidarModel& l, double v, const std::string& config)
      : h(hm), lidar(l), voxel(v), caster(hm, config), dirs(beam_directions(l)) {}
};

LidarScanner::LidarScanner(const Heightmap& h, const LidarModel& lidar, double voxel, const std::string& embree_config) {
  validate(lidar, voxel);
  impl_ = std::make_unique<Impl>(h, lidar, voxel, embree_config);
}

LidarScanner::~LidarScanner() = default;

PointList LidarScanner::scan(double x, double y, Eigen::Vector3d* sensor) const {
  const Impl& m = *impl_;
  if (!m.h.contains(x, y)) throw InputError("sensor", "must lie on the terrain");
  const Eigen::Vector3d at(x, y, m.h.height(x, y) + m.lidar.mount_height);
  if (sensor) *sensor = at;
  PointList hits = revolution(m.caster, at, m.dirs, m.lidar);
  return m.voxel > 0 ? voxel_filter(hits, m.voxel) : hits;
}

PointList scan_terrain(const Heightmap& h, const LidarMapOptions& o, LidarMapStats* stats) {
  const LidarModel& L = o.lidar;
  validate(L, o.voxel);
  if (!(o.sweep.line_spacing > 0)) throw InputError("sweep.line_spacing", "must be > 0");
  if (!(o.sweep.scan_spacing > 0)) throw InputError("sweep.scan_spacing", "must be > 0");
  const auto t0 = std::chrono::steady_clock::now();
  const TerrainRayCaster caster(h, o.embree_config);

  // Sensor positions: the static stations, or lines along x, spaced in y, scans spaced along each line.
  std::vector<Eigen::Vector3d> sensors;
  for (std::size_t i = 0; i < o.stations.size(); ++i) {
    const Eigen::Vector2d& s = o.stations[i];
    if (!h.contains(s.x(), s.y())) throw InputError("stations[" + std::to_string(i) + "]", "must lie on the terrain");
    sensors.emplace_back(s.x(), s.y(), h.height(s.x(), s.y()) + L.mount_height);
  }
  const double x0 = h.x0 + o.sweep.margin, x1 = h.x0 + h.width() - o.sweep.margin;
  const double y0 = h.y0 + o.sweep.margin, y1 = h.y0 + h.depth() - o.sweep.margin;
  for (double y = y0; o.stations.empty() && y <= y1 + 1e-9; y += o.sweep.line_spacing)
    for (double x = x0; x <= x1 + 1e-9; x += o.sweep.scan_spacing)
      sensors.emplace_back(x, y, h.height(x, y) + L.mount_height);

  const std::vector<Eigen::Vector3d> dirs = beam_directions(L);
  // Each scan's hits in ray order, scans in order: the map does not depend on the threads.
  std::vector<PointList> hits(sensors.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, sensors.size()), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t s = r.begin(); s != r.end(); ++s) hits[s] = revolution(caster, sensors[s], dirs, L);
  });
  PointList all;
  for (const auto& v : hits) all.insert(all.end(), v.begin(), v.end());
  if (all.empty()) {  // else TA's ingest would refuse a map of no points, naming neither
    char what[160];
    std::snprintf(what, sizeof what, "no beam of the %zu scans hit the %.1f x %.1f m terrain: it is smaller than the lidar's nearest return",
                  sensors.size(), h.width(), h.depth());
    throw InputError("terrain.size", what);
  }
  LidarMapStats st;
  st.scans = sensors.size();
  st.rays = sensors.size() * dirs.size();
  st.hits = all.size();
  PointList out = o.voxel > 0 ? voxel_filter(all, o.voxel) : std::move(all);
  st.points = out.size();
  st.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (stats) *stats = st;
  return out;
}

}  // namespace muons::sim
