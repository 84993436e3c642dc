#pragma once
// A point-cloud map ready for terrain assessment: the points in a column grid, per-point
// normals and roughness (the paper's definition), and an Embree scene for ray casts.
// Immutable once built, so many planners can share one map across threads.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "muons/column_grid.hpp"
#include "muons/geometry.hpp"
#include "muons/surface_caster.hpp"

namespace muons {

struct MapOptions {
  // Neighbourhood for per-point normals and roughness: a vertical cylinder of this radius
  // and of +/- roughness_half_height, so both sides of a step are seen while other levels
  // of a multi-level map are not.
  float roughness_radius = 0.25f;
  float roughness_half_height = 1.0f;
  // Sparse maps get a wider neighbourhood: radius >= density_radius_factor x spacing.
  float density_radius_factor = 2.5f;
  // Embree disc radius = disc_radius_factor x estimated spacing (covers the sampling gaps).
  float disc_radius_factor = 1.0f;
  // Stray returns (dust, rain, multipath, a bird): a point with fewer than
  // outlier_min_neighbours others within roughness_radius in 3D, above or below ground that
  // its columns do hold, is removed before normals, roughness and the ray-cast scene.
  bool remove_outliers = true;
  int outlier_min_neighbours = 3;
  std::size_t min_points = 100;
  int threads = 0;  // 0: all cores
};

struct MapStats {
  std::size_t points = 0;
  Bounds bounds;
  float spacing = 0;           // estimated mean point spacing on the surface (m)
  float roughness_radius = 0;  // the radius actually used (after density adaptation)
  std::size_t isolated_points = 0;  // points with < 3 neighbours: normal up, roughness 0
  std::size_t outliers_removed = 0;  // stray returns (MapOptions::remove_outliers)
  double index_ms = 0, normals_ms = 0, embree_ms = 0, total_ms = 0;
};

struct SurfaceSample {
  double x = 0, y = 0;
  std::optional<double> z;  // nullopt: no surface (hole or off the map)
};

class TerrainMap {
 public:
  // Throws InputError("points", ...) on too few points or non-finite coordinates. `origin`
  // is what was subtracted from the points to keep float precision (LoadedCloud::origin):
  // the map works in these local coordinates and plan() translates requests and results.
  static std::shared_ptr<const TerrainMap> build(PointList points, const MapOptions& options = {},
                                                 const Eigen::Vector3d& origin = Eigen::Vector3d::Zero());

  const ColumnGrid& grid() const { return grid_; }
  const PointList& points() const { return grid_.points(); }
  const std::vector<Point>& normals() const { return normals_; }
  const std::vector<float>& roughness() const { return roughness_; }
  const MapStats& stats() const { return stats_; }
  const Bounds& bounds() const { return grid_.bounds(); }  // local, as every query here
  const Eigen::Vector3d& origin() const { return origin_; }  // world = local + origin
  WorldBounds world_bounds() const;
  const SurfaceCaster& caster() const { return *caster_; }

  // The surface under (x, y), seen from height z_from (default: above the whole map), so
  // that a query from under a bridge finds the ground, not the deck.
  std::optional<double> surface_z(double x, double y, std::optional<double> z_from = {}) const;

  // The surface along the segment a -> b sampled every `step` m. Each sample is cast from
  // the last surface found plus max_rise per step since then, so the profile follows one
  // level of a multi-level map; the first sample is cast from z_from (default: above the map).
  std::vector<SurfaceSample> profile(double ax, double ay, double bx, double by, double step,
                                     double max_rise, std::optional<double> z_from = {}) const;

 private:
  TerrainMap() = default;
  ColumnGrid grid_;
  std::vector<Point> normals_;
  std::vector<float> roughness_;
  std::unique_ptr<SurfaceCaster> caster_;
  MapStats stats_;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
};

}  // namespace muons
