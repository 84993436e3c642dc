// Embree is used here alone: one scene of disc points per map, vertical rays against it.
#include "muons/surface_caster.hpp"

#include <cmath>

#include <embree3/rtcore.h>

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

namespace muons {

struct SurfaceCaster::Scene {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Scene() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

SurfaceCaster::SurfaceCaster(const PointList& points, float disc_radius)
    : SurfaceCaster(points, std::vector<float>(points.size(), disc_radius)) {
  radius_ = disc_radius;
}

SurfaceCaster::SurfaceCaster(const PointList& points, const std::vector<float>& radii)
    : scene_(std::make_unique<Scene>()), radius_(radii.empty() ? 0.0f : *std::max_element(radii.begin(), radii.end())) {
  if (radii.size() != points.size()) throw std::invalid_argument("SurfaceCaster: one disc radius per point");
  scene_->device = rtcNewDevice(nullptr);
  if (!scene_->device) throw std::runtime_error("Embree: cannot create a device (error " +
                                                std::to_string(rtcGetDeviceError(nullptr)) + ")");
  scene_->scene = rtcNewScene(scene_->device);
  rtcSetSceneBuildQuality(scene_->scene, RTC_BUILD_QUALITY_MEDIUM);
  if (!points.empty()) {
    RTCGeometry geom = rtcNewGeometry(scene_->device, RTC_GEOMETRY_TYPE_DISC_POINT);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                                                          4 * sizeof(float), points.size()));
    for (std::size_t i = 0; i < points.size(); ++i) {
      v[4 * i + 0] = points[i].x();
      v[4 * i + 1] = points[i].y();
      v[4 * i + 2] = points[i].z();
      v[4 * i + 3] = radii[i];
    }
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene_->scene, geom);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(scene_->scene);
  if (rtcGetDeviceError(scene_->device) != RTC_ERROR_NONE) throw std::runtime_error("Embree: scene build failed");
}

SurfaceCaster::~SurfaceCaster() = default;

std::optional<float> SurfaceCaster::surface_below(double x, double y, double z_from, double max_depth) const {
  // Embree asserts (and aborts) on rays it calls invalid: an origin beyond 1.8e18 or not a
  // number, a NaN length. No map reaches that far; such a ray hits nothing (found by fuzzing
  // AssessTerrain with x = 1e300).
  constexpr double kFarthest = 1e17;
  if (!(std::abs(x) < kFarthest && std::abs(y) < kFarthest && std::abs(z_from) < kFarthest && max_depth >= 0))
    return std::nullopt;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(x);
  rh.ray.org_y = static_cast<float>(y);
  rh.ray.org_z = static_cast<float>(z_from);
  rh.ray.dir_x = 0.0f;
  rh.ray.dir_y = 0.0f;
  rh.ray.dir_z = -1.0f;
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = static_cast<float>(max_depth);
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.flags = 0;
  rh.ray.time = 0.0f;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_->scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  return static_cast<float>(z_from - rh.ray.tfar);
}

}  // namespace muons
