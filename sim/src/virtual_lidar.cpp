// Embree is used here for the terrain mesh; the planner's own scene (disc points) is separate.
#include "virtual_lidar.hpp"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "muons/error.hpp"

namespace muons::sim {
namespace {

struct MeshScene {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  explicit MeshScene(const Heightmap& h) {
    device = rtcNewDevice(nullptr);
    if (!device) throw std::runtime_error("Embree: cannot create a device");
    scene = rtcNewScene(device);
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    const std::size_t nv = static_cast<std::size_t>(h.nx) * h.ny;
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv));
    for (int j = 0; j < h.ny; ++j)
      for (int i = 0; i < h.nx; ++i) {
        const std::size_t k = static_cast<std::size_t>(j) * h.nx + i;
        v[3 * k] = static_cast<float>(h.x(i));
        v[3 * k + 1] = static_cast<float>(h.y(j));
        v[3 * k + 2] = h.at(i, j);
      }
    const std::size_t nt = 2 * static_cast<std::size_t>(h.nx - 1) * (h.ny - 1);
    auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), nt));
    std::size_t n = 0;
    for (int j = 0; j + 1 < h.ny; ++j)
      for (int i = 0; i + 1 < h.nx; ++i) {
        const unsigned a = j * h.nx + i, b = a + 1, c = a + h.nx, d = c + 1;
        t[3 * n] = a, t[3 * n + 1] = b, t[3 * n + 2] = d, ++n;
        t[3 * n] = a, t[3 * n + 1] = d, t[3 * n + 2] = c, ++n;
      }
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(scene);
  }
  ~MeshScene() {
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
  }
};

}  // namespace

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

PointList scan_terrain(const Heightmap& h, const LidarMapOptions& o, LidarMapStats* stats) {
  const LidarModel& L = o.lidar;
  if (L.beams < 1 || L.beams > 1024) throw InputError("lidar.beams", "must be in [1, 1024]");
  if (L.columns < 1 || L.columns > 16384) throw InputError("lidar.columns", "must be in [1, 16384]");
  if (!(L.vertical_fov_deg > 0 && L.vertical_fov_deg < 180)) throw InputError("lidar.vertical_fov_deg", "must be in (0, 180)");
  if (!(L.max_range > L.min_range && L.min_range >= 0)) throw InputError("lidar.max_range", "must exceed min_range >= 0");
  if (!(o.sweep.line_spacing > 0)) throw InputError("sweep.line_spacing", "must be > 0");
  if (!(o.sweep.scan_spacing > 0)) throw InputError("sweep.scan_spacing", "must be > 0");
  if (!(o.voxel >= 0)) throw InputError("voxel", "must be >= 0");
  const auto t0 = std::chrono::steady_clock::now();
  MeshScene mesh(h);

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

  std::vector<Eigen::Vector3f> dirs;  // one revolution, beam-major
  for (int b = 0; b < L.beams; ++b) {
    const double el = (L.elevation_deg + (L.beams == 1 ? 0.0 : (-0.5 + static_cast<double>(b) / (L.beams - 1)) * L.vertical_fov_deg)) *
                      M_PI / 180;
    for (int c = 0; c < L.columns; ++c) {
      const double az = 2 * M_PI * c / L.columns;
      dirs.emplace_back(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    }
  }
  std::vector<PointList> hits(sensors.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, sensors.size()), [&](const tbb::blocked_range<std::size_t>& r) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (std::size_t s = r.begin(); s != r.end(); ++s) {
      const Eigen::Vector3d& o3 = sensors[s];
      for (const Eigen::Vector3f& d : dirs) {
        RTCRayHit rh;
        rh.ray.org_x = static_cast<float>(o3.x());
        rh.ray.org_y = static_cast<float>(o3.y());
        rh.ray.org_z = static_cast<float>(o3.z());
        rh.ray.dir_x = d.x();
        rh.ray.dir_y = d.y();
        rh.ray.dir_z = d.z();
        rh.ray.tnear = static_cast<float>(L.min_range);
        rh.ray.tfar = static_cast<float>(L.max_range);
        rh.ray.mask = 0xFFFFFFFFu;
        rh.ray.flags = 0;
        rh.ray.time = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(mesh.scene, &ctx, &rh);
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
        const float t = rh.ray.tfar;
        hits[s].emplace_back(rh.ray.org_x + t * d.x(), rh.ray.org_y + t * d.y(), rh.ray.org_z + t * d.z());
      }
    }
  });
  PointList all;
  for (const auto& v : hits) all.insert(all.end(), v.begin(), v.end());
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
