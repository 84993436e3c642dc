#pragma once
// Ray casts against the map's points through Embree: each point is a horizontal-facing
// disc (RTC_GEOMETRY_TYPE_DISC_POINT) whose radius covers the gap to its neighbours, so the
// discs together form the terrain surface. Thread-safe once built.
#include <memory>
#include <optional>
#include <vector>

#include "muons/geometry.hpp"

namespace muons {

class SurfaceCaster {
 public:
  SurfaceCaster(const PointList& points, float disc_radius);
  SurfaceCaster(const PointList& points, const std::vector<float>& disc_radii);  // one per point
  ~SurfaceCaster();
  SurfaceCaster(const SurfaceCaster&) = delete;
  SurfaceCaster& operator=(const SurfaceCaster&) = delete;

  // The first surface hit by a ray cast straight down from (x, y, z_from), no further
  // than max_depth below it; nullopt if the ray hits nothing.
  std::optional<float> surface_below(double x, double y, double z_from, double max_depth) const;

  float disc_radius() const { return radius_; }  // the largest

 private:
  struct Scene;
  std::unique_ptr<Scene> scene_;
  float radius_;
};

}  // namespace muons
