// muons-bench-lidar: what bit-identical lidar maps cost. The same rays (the virtual lidar's
// revolutions from scan positions over a terrain) cast by TerrainRayCaster (Embree on a lifted
// mesh, then the exact walk in double) and by Embree alone on the mesh (the float cast maps
// were made with before), side by side on one thread each; how far their hits differ.
#include <embree3/rtcore.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>
#include <vector>

#include "missions.hpp"
#include "cli_args.hpp"
#include "fractal_terrain.hpp"
#include "terrain_ray_caster.hpp"
#include "virtual_lidar.hpp"

namespace {

using namespace muons;
using namespace muons::sim;
using Clock = std::chrono::steady_clock;

// The peer: Embree's float answer on the real mesh.
struct FloatCast {
  RTCDevice device = rtcNewDevice(nullptr);
  RTCScene scene = rtcNewScene(device);
  explicit FloatCast(const Heightmap& h) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, h.z.size()));
    for (int j = 0; j < h.ny; ++j)
      for (int i = 0; i < h.nx; ++i) {
        float* p = v + 3 * (static_cast<std::size_t>(j) * h.nx + i);
        p[0] = static_cast<float>(h.x(i)), p[1] = static_cast<float>(h.y(j)), p[2] = h.at(i, j);
      }
    auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12,
                                                             2 * static_cast<std::size_t>(h.nx - 1) * (h.ny - 1)));
    for (int j = 0; j + 1 < h.ny; ++j)
      for (int i = 0; i + 1 < h.nx; ++i) {
        const unsigned a = j * h.nx + i, b = a + 1, c = a + h.nx, d = c + 1;
        unsigned* q = t + 6 * (static_cast<std::size_t>(j) * (h.nx - 1) + i);
        q[0] = a, q[1] = b, q[2] = d, q[3] = a, q[4] = d, q[5] = c;
      }
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(scene);
  }
  ~FloatCast() {
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
  }
  double hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t0, double t1) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh{};
    rh.ray.org_x = static_cast<float>(o.x()), rh.ray.org_y = static_cast<float>(o.y()), rh.ray.org_z = static_cast<float>(o.z());
    rh.ray.dir_x = static_cast<float>(d.x()), rh.ray.dir_y = static_cast<float>(d.y()), rh.ray.dir_z = static_cast<float>(d.z());
    rh.ray.tnear = static_cast<float>(t0), rh.ray.tfar = static_cast<float>(t1), rh.ray.mask = 0xFFFFFFFFu;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &ctx, &rh);
    return rh.hit.geomID == RTC_INVALID_GEOMETRY_ID ? -1 : rh.ray.tfar;
  }
};

}  // namespace

int main(int argc, char** argv) {
  try {
    cli::Args args(argc, argv, {"terrain", "scans"}, {});
    const std::string terrain = args.get("terrain").value_or("T1");
    const int scans = static_cast<int>(cli::parse_int("--scans", args.get("scans").value_or("40"), 1, 100000));
    const Heightmap h = generate_terrain(terrain_preset(terrain));
    const LidarModel L;
    std::vector<Eigen::Vector3d> dirs;
    for (int b = 0; b < L.beams; ++b) {
      const double el = (-0.5 + static_cast<double>(b) / (L.beams - 1)) * L.vertical_fov_deg * M_PI / 180;
      for (int c = 0; c < L.columns; ++c) {
        const double az = 2 * M_PI * c / L.columns;
        dirs.emplace_back(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      }
    }
    std::vector<Eigen::Vector3d> sensors;  // along the diagonal, 2 m up
    for (int s = 0; s < scans; ++s) {
      const double f = -0.45 + 0.9 * (s + 0.5) / scans, x = f * h.width(), y = 0.8 * f * h.depth();
      sensors.emplace_back(x, y, h.height(x, y) + L.mount_height);
    }
    auto t0 = Clock::now();
    const TerrainRayCaster exact(h);
    const FloatCast peer(h);
    const double build_s = std::chrono::duration<double>(Clock::now() - t0).count();
    std::vector<double> a, b;
    a.reserve(sensors.size() * dirs.size());
    b.reserve(a.capacity());
    t0 = Clock::now();
    for (const auto& o : sensors)
      for (const auto& d : dirs) a.push_back(exact.first_hit(o, d, L.min_range, L.max_range).value_or(-1));
    const double exact_s = std::chrono::duration<double>(Clock::now() - t0).count();
    t0 = Clock::now();
    for (const auto& o : sensors)
      for (const auto& d : dirs) b.push_back(peer.hit(o, d, L.min_range, L.max_range));
    const double float_s = std::chrono::duration<double>(Clock::now() - t0).count();
    std::size_t hits = 0, differ = 0, far = 0;
    double worst = 0;
    for (std::size_t k = 0; k < a.size(); ++k) {
      hits += a[k] >= 0;
      if ((a[k] >= 0) != (b[k] >= 0)) {
        ++far;
        continue;
      }
      const double e = std::abs(a[k] - b[k]);
      differ += e > 1e-4;
      worst = std::max(worst, e);
    }
    const double n = static_cast<double>(a.size());
    std::printf("Machine: %s, %u hardware threads. Terrain %s, %d scans x %zu rays, one thread; scenes built in %.2f s.\n\n",
                bench::cpu_model().c_str(), std::thread::hardware_concurrency(), terrain.c_str(), scans, dirs.size(), build_s);
    std::printf("| cast | rays | time (s) | ns per ray | ratio |\n|---|---:|---:|---:|---:|\n");
    std::printf("| Embree alone, float (the peer) | %.0f | %.2f | %.0f | 1.00 |\n", n, float_s, 1e9 * float_s / n);
    std::printf("| TerrainRayCaster: Embree on the lifted mesh + exact walk | %.0f | %.2f | %.0f | %.2f |\n\n", n, exact_s,
                1e9 * exact_s / n, exact_s / float_s);
    std::printf("%zu hits; hit in one and not the other: %zu; distance along the ray differing by > 0.1 mm: %zu; "
                "largest difference where both hit: %.2g m.\n", hits, far, differ, worst);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "muons-bench-lidar: error: %s\n", e.what());
    return 2;
  }
}
