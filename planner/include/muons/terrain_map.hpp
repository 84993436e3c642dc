#pragma once
// A point-cloud map ready for terrain assessment: the points in a column grid, per-point
// normals and roughness (the paper's definition), and an Embree scene for ray casts.
// Immutable once built, so many planners can share one map across threads.
#include <memory>
#include <optional>
#include <mutex>
#include <string>
#include <vector>

#include "muons/column_grid.hpp"
#include "muons/density_grid.hpp"
#include "muons/geometry.hpp"
#include "muons/point_tiles.hpp"
#include "muons/surface_caster.hpp"
#include "muons/tile_pages.hpp"

namespace muons {

struct MapOptions {
  // Neighbourhood for per-point normals and roughness: a vertical cylinder of this radius
  // and of +/- roughness_half_height, so both sides of a step are seen while other levels
  // of a multi-level map are not.
  float roughness_radius = 0.25f;
  float roughness_half_height = 1.0f;
  // Sparse parts get a wider neighbourhood: radius >= density_radius_factor x local spacing.
  float density_radius_factor = 2.5f;
  // Embree disc radius = disc_radius_factor x the point's local spacing (covers the gaps).
  float disc_radius_factor = 1.0f;
  // Stray returns (dust, rain, multipath, a bird): a point with fewer than
  // outlier_min_neighbours others within roughness_radius in 3D, above or below ground that
  // its columns do hold, is removed before normals, roughness and the ray-cast scene.
  bool remove_outliers = true;
  // Thinning: at most one point per cube of this side (m; 0: none). A terrestrial scan holds
  // 10^5 points per m^2 next to its tripod, which no footprint needs and which would make
  // every neighbourhood there enormous; 2 cm keeps far more than TA resolves.
  float thin_voxel = 0.02f;
  int outlier_min_neighbours = 3;
  std::size_t min_points = 100;
  // Maps that make no sense are refused: wider than this (m) in x or y, or with coordinates
  // so large that float32 steps exceed a quarter of the point spacing (subtract an offset,
  // or upload LAS, whose local origin muons keeps).
  double max_extent = 100000;
  int threads = 0;  // 0: all cores
};

struct MapStats {
  std::size_t points = 0;
  Bounds bounds;
  float spacing = 0;           // median of the local point spacing over the points (m)
  float roughness_radius = 0;  // the radius at the median spacing (sparser parts use wider ones)
  std::size_t isolated_points = 0;  // points with < 3 neighbours: normal up, roughness 0
  std::size_t outliers_removed = 0;  // stray returns (MapOptions::remove_outliers)
  std::size_t thinned = 0;           // points beyond one per thin_voxel cube
  double index_ms = 0, normals_ms = 0, embree_ms = 0, total_ms = 0;
  // Made by TerrainMap::update from the version before (false: built whole), and why not.
  bool incremental = false;
  std::string rebuilt_whole_because;
  std::size_t recomputed_points = 0;  // normals and roughness computed anew (all, when whole)
  std::size_t tiles_built = 0;        // Embree scenes built (the others shared with the version before)
  std::size_t tiles_shared = 0;       // tiles whose points, normals and roughness are the version before's pages
};

struct SurfaceSample {
  double x = 0, y = 0;
  std::optional<double> z;  // nullopt: no surface (hole or off the map)
};

struct MapFile;  // map_file.cpp: save() and open()

class TerrainMap {
 public:
  // A map depends on its points, not their order. Throws InputError("points", ...) on too few
  // points, non-finite coordinates, or points with no area between them (one spot, one line), an absurd extent or lost precision. `origin`
  // is what was subtracted from the points to keep float precision (LoadedCloud::origin):
  // the map works in these local coordinates and plan() translates requests and results.
  static std::shared_ptr<const TerrainMap> build(PointList points, const MapOptions& options = {},
                                                 const Eigen::Vector3d& origin = Eigen::Vector3d::Zero());

  // The map of `points` after an edit of the points `before` was built from (map_edit.hpp),
  // which `removed` and added `added`. The same map, bit for bit, as build(points.flatten(),
  // options, origin), made in time that follows the area the edit touched: outliers, normals,
  // roughness and Embree tiles redone there, the squares of points read only there, the
  // density counts moved by the points changed, and a few passes over the columns. Built whole
  // instead (stats().rebuilt_whole_because says why) when the edit moves what the whole map's
  // layout rests on: its least x or y, the column size, thinning, or other options.
  static std::shared_ptr<const TerrainMap> update(const TerrainMap& before, const PointTiles& points, const PointList& removed,
                                                  const PointList& added, const MapOptions& options = {},
                                                  const Eigen::Vector3d& origin = Eigen::Vector3d::Zero());

  // Saves the map as `version` in the directory `dir` (created if need be): a file per 32 m
  // tile with its points, normals, roughness, spacing and isolation (tile_T.vG.bin), and
  // meta.vN.bin with the rest, written last; each file whole (fsync, then renamed into place).
  // A map updated from `before`, which was saved or opened in `dir`, writes only the tiles it
  // did not share with it and names before's files for the others.
  void save(const std::string& dir, uint64_t version = 1, const TerrainMap* before = nullptr) const;
  // build(points.flatten(), options, origin) saved as `version` in `dir` and opened, bit for bit
  // the same map, made tile by tile straight into the files: it holds the raw points, the
  // column starts and, per thread, one 32 m tile's neighbourhood, not the map's arrays (a map
  // that must be thinned is built whole, then saved).
  static std::shared_ptr<const TerrainMap> build_saved(const PointTiles& points, const MapOptions& options,
                                                       const Eigen::Vector3d& origin, const std::string& dir,
                                                       uint64_t version = 1);
  // The map save() wrote, bit for bit: the tiles' files mapped, not read, so a query pages in
  // only the tiles it asks and opening costs the size of meta.vN.bin. Throws
  // std::runtime_error naming the file on a missing, short or foreign one. `saved_from`: the
  // map in memory that save() wrote as this version, whose built Embree scenes the opened map
  // then shares (ignored when it is not that map).
  static std::shared_ptr<const TerrainMap> open(const std::string& dir, uint64_t version = 1,
                                                const TerrainMap* saved_from = nullptr);
  // Removes from `dir` every other version's meta file and every tile file `version` does not
  // name (files an open map maps stay readable through it).
  static void keep_saved(const std::string& dir, uint64_t version);

  // Points, normals and roughness by the index the grid gives (its tiled layout leaves gaps:
  // visit the points with for_each_point or the grid's columns).
  const ColumnGrid& grid() const { return grid_; }
  ArrayView<Point> points() const { return grid_.points(); }
  ArrayView<Point> normals() const { return normals_.view(); }
  ArrayView<float> roughness() const { return roughness_.view(); }
  template <class F>
  void for_each_point(F&& f) const {
    grid_.for_each_point(f);
  }
  const MapStats& stats() const { return stats_; }
  const Bounds& bounds() const { return grid_.bounds(); }  // local, as every query here
  const Eigen::Vector3d& origin() const { return origin_; }  // world = local + origin
  WorldBounds world_bounds() const;
  const SurfaceCaster& caster() const { return *caster_; }
  // Ray-cast tile t out of memory (SurfaceCaster::release, under its rule: no cast may run on
  // this map or one sharing its tiles), with the pages of the 32 m tile's arrays around it: read
  // again from the map's files or shared memory, its scene built again, when a query returns.
  void release_tile(std::size_t t) const;
  // Whether every array is mapped from saved tiles' files (open, build_saved): memory the
  // kernel may take back, which release_tile returns at once.
  bool on_files() const { return on_files_; }
  // Local point spacing (m) around (x, y): see DensityGrid.
  float spacing_at(double x, double y) const { return density_.spacing_at(x, y); }
  // The share of the map's area (its occupied 0.5 m cells) where the spacing exceeds s.
  double sparse_fraction(float s) const { return density_.sparse_fraction(s); }

  // The surface under (x, y), seen from height z_from (default: above the whole map), so
  // that a query from under a bridge finds the ground, not the deck.
  std::optional<double> surface_z(double x, double y, std::optional<double> z_from = {}) const;

  // The surface along the segment a -> b sampled every `step` m. Each sample is cast from
  // the last surface found plus max_rise per step since then, so the profile follows one
  // level of a multi-level map; the first sample is cast from z_from (default: above the map).
  std::vector<SurfaceSample> profile(double ax, double ay, double bx, double by, double step,
                                     double max_rise, std::optional<double> z_from = {}) const;

 private:
  friend struct MapFile;
  TerrainMap();  // a fresh id_
  static std::shared_ptr<const TerrainMap> build_whole(PointList points, const MapOptions& options,
                                                       const Eigen::Vector3d& origin, const std::string& why);
  // Indexed like grid_'s points, on pages the next version shares where an update did not reach.
  ColumnGrid grid_;
  TileArray<Point> normals_;
  TileArray<float> roughness_;
  // What an update needs of the version before: each point's local spacing and whether it is
  // isolated, the options and the layout it was built with.
  TileArray<float> local_spacing_;
  TileArray<uint8_t> isolated_;
  MapOptions options_;
  ColumnLattice stray_lattice_;  // of the points before outliers were removed
  bool thinned_ = false, resorted_ = false;
  DensityGrid density_;
  std::unique_ptr<SurfaceCaster> caster_;
  // For save(): the version before's tile each of this map's tiles shares pages with (-1: its
  // own), and where this map was saved or opened (the files a successor may name).
  uint64_t id_ = 0, shares_with_ = 0;
  std::vector<int32_t> shared_tile_;
  struct Saved {
    std::string dir;
    uint64_t version = 0;
    std::vector<uint64_t> generation;  // per tile: the version whose file holds it (0: empty)
  };
  mutable std::mutex saved_mu_;
  mutable std::shared_ptr<const Saved> saved_;
  MapStats stats_;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  bool on_files_ = false;
};

}  // namespace muons
