// Embree is used here for the terrain mesh; the planner's own scene (disc points) is separate.
#include "terrain_ray_caster.hpp"

#include <embree3/rtcore.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace muons::sim {

struct TerrainRayCaster::Embree {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Embree() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

TerrainRayCaster::TerrainRayCaster(const Heightmap& h, const std::string& config) : h_(h), embree_(std::make_unique<Embree>()) {
  if (h.nx < 2 || h.ny < 2) throw std::invalid_argument("TerrainRayCaster: a heightmap of at least 2 x 2 cells");
  embree_->device = rtcNewDevice(config.empty() ? nullptr : config.c_str());
  if (!embree_->device || rtcGetDeviceError(embree_->device) != RTC_ERROR_NONE)
    throw std::runtime_error("Embree refused the device configuration '" + config + "' (error " +
                             std::to_string(rtcGetDeviceError(embree_->device)) + ")");
  RTCDevice device = embree_->device;
  embree_->scene = rtcNewScene(device);
  rtcSetSceneFlags(embree_->scene, RTC_SCENE_FLAG_ROBUST);  // watertight: no ray slips between two triangles
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  const std::size_t nv = static_cast<std::size_t>(h.nx) * h.ny;
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv));
  for (int j = 0; j < h.ny; ++j)
    for (int i = 0; i < h.nx; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * h.nx + i;
      v[3 * k] = static_cast<float>(h.x(i));
      v[3 * k + 1] = static_cast<float>(h.y(j));
      v[3 * k + 2] = static_cast<float>(h.at(i, j) + kLift);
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
  rtcAttachGeometry(embree_->scene, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(embree_->scene);
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE) throw std::runtime_error("Embree: the terrain scene did not build");
}

TerrainRayCaster::~TerrainRayCaster() = default;

double TerrainRayCaster::mesh_height(double x, double y) const {
  const double fx = (x - h_.x0) / h_.resolution, fy = (y - h_.y0) / h_.resolution;
  if (!(fx >= 0 && fy >= 0 && fx <= h_.nx - 1 && fy <= h_.ny - 1)) return std::numeric_limits<double>::quiet_NaN();
  const int i = std::min(static_cast<int>(fx), h_.nx - 2), j = std::min(static_cast<int>(fy), h_.ny - 2);
  const double u = fx - i, v = fy - j;
  const double za = h_.at(i, j), zb = h_.at(i + 1, j), zc = h_.at(i, j + 1), zd = h_.at(i + 1, j + 1);
  return v <= u ? za + u * (zb - za) + v * (zd - zb) : za + v * (zc - za) + u * (zd - zc);
}

namespace {

// Moller-Trumbore in double, edges inclusive: t of the hit in [lo, hi], or NaN.
double triangle_hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                    const Eigen::Vector3d& c, double lo, double hi) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a, p = d.cross(e2);
  const double det = e1.dot(p);
  if (det == 0) return std::numeric_limits<double>::quiet_NaN();
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = o - a;
  const double u = s.dot(p) * inv;
  if (u < 0 || u > 1) return std::numeric_limits<double>::quiet_NaN();
  const Eigen::Vector3d q = s.cross(e1);
  const double v = d.dot(q) * inv;
  if (v < 0 || u + v > 1) return std::numeric_limits<double>::quiet_NaN();
  const double t = e2.dot(q) * inv;
  return t >= lo && t <= hi ? t : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

// One exact walk along the cells from t_from: the first hit, or where the ray is back above
// the lifted mesh (at or after `resume_after`, so that Embree is asked again from there), or
// neither (the ray left the grid or passed t_max).
struct TerrainRayCaster::Walk {
  enum Kind { Hit, Resume, Miss } kind = Miss;
  double t = 0;
};

std::optional<double> TerrainRayCaster::first_hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                                                  double t_max) const {
  const Heightmap& h = h_;
  const double x_lo = h.x0, x_hi = h.x0 + h.width(), y_lo = h.y0, y_hi = h.y0 + h.depth();
  const auto walk = [&](double t_from, double resume_after) -> Walk {
    // Clip [t_from, t_max] to the grid's rectangle.
    double lo = t_from, hi = t_max;
    for (int axis = 0; axis < 2; ++axis) {
      const double oa = o[axis], da = d[axis], a0 = axis ? y_lo : x_lo, a1 = axis ? y_hi : x_hi;
      if (da == 0) {
        if (oa < a0 || oa > a1) return {};
        continue;
      }
      double ta = (a0 - oa) / da, tb = (a1 - oa) / da;
      if (ta > tb) std::swap(ta, tb);
      lo = std::max(lo, ta);
      hi = std::min(hi, tb);
    }
    if (lo > hi) return {};
    const Eigen::Vector3d p = o + lo * d;
    int i = std::clamp(static_cast<int>(std::floor((p.x() - h.x0) / h.resolution)), 0, h.nx - 2);
    int j = std::clamp(static_cast<int>(std::floor((p.y() - h.y0) / h.resolution)), 0, h.ny - 2);
    const int si = d.x() > 0 ? 1 : -1, sj = d.y() > 0 ? 1 : -1;
    for (int steps = 0; steps < 4 * (h.nx + h.ny); ++steps) {
      const double bx = h.x(d.x() > 0 ? i + 1 : i), by = h.y(d.y() > 0 ? j + 1 : j);
      const double tx = d.x() != 0 ? (bx - o.x()) / d.x() : std::numeric_limits<double>::infinity();
      const double ty = d.y() != 0 ? (by - o.y()) / d.y() : std::numeric_limits<double>::infinity();
      const double t_exit = std::min({tx, ty, hi});
      const Eigen::Vector3d a(h.x(i), h.y(j), h.at(i, j)), b(h.x(i + 1), h.y(j), h.at(i + 1, j)),
          c(h.x(i), h.y(j + 1), h.at(i, j + 1)), e(h.x(i + 1), h.y(j + 1), h.at(i + 1, j + 1));
      const double h1 = triangle_hit(o, d, a, b, e, t_from, t_max), h2 = triangle_hit(o, d, a, e, c, t_from, t_max);
      const double best = std::isnan(h1) ? h2 : std::isnan(h2) ? h1 : std::min(h1, h2);
      if (!std::isnan(best)) return {Walk::Hit, best};
      if (t_exit >= hi) return {};
      if (t_exit >= resume_after) {
        const Eigen::Vector3d q = o + t_exit * d;
        if (q.z() > mesh_height(q.x(), q.y()) + kLift) return {Walk::Resume, t_exit};
      }
      if (tx <= ty) i += si;
      else j += sj;
      if (i < 0 || j < 0 || i > h.nx - 2 || j > h.ny - 2) return {};
    }
    return {};
  };

  constexpr double kBack = 0.01;  // m: the walk starts this far before Embree's entry point
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  double t = t_min;
  for (int pass = 0; pass < 100000 && t <= t_max; ++pass) {
    RTCRayHit rh;
    rh.ray.org_x = static_cast<float>(o.x());
    rh.ray.org_y = static_cast<float>(o.y());
    rh.ray.org_z = static_cast<float>(o.z());
    rh.ray.dir_x = static_cast<float>(d.x());
    rh.ray.dir_y = static_cast<float>(d.y());
    rh.ray.dir_z = static_cast<float>(d.z());
    rh.ray.tnear = static_cast<float>(t);
    rh.ray.tfar = static_cast<float>(t_max);
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.flags = 0;
    rh.ray.time = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(embree_->scene, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
    const double entry = rh.ray.tfar;
    const Walk w = walk(std::max(t, entry - kBack), entry + kBack);
    if (w.kind == Walk::Hit) return w.t;
    if (w.kind == Walk::Miss) return std::nullopt;
    t = w.t;
  }
  return std::nullopt;
}

}  // namespace muons::sim
