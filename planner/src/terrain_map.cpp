#include "muons/terrain_map.hpp"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>

#include "map_ingest.hpp"
#include "muons/error.hpp"

namespace muons {

using ingest::ms_since;

WorldBounds TerrainMap::world_bounds() const {
  return {bounds().min.cast<double>() + origin_, bounds().max.cast<double>() + origin_};
}

std::shared_ptr<const TerrainMap> TerrainMap::build(PointList points, const MapOptions& opt, const Eigen::Vector3d& origin) {
  return build_whole(std::move(points), opt, origin, "");
}

std::shared_ptr<const TerrainMap> TerrainMap::build_whole(PointList points, const MapOptions& opt,
                                                          const Eigen::Vector3d& origin, const std::string& why) {
  const auto t0 = std::chrono::steady_clock::now();
  ingest::check_input(points.size(), opt);
  std::unique_ptr<tbb::global_control> limit;
  if (opt.threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, opt.threads);
  const Bounds b = ingest::check_points(points, opt.max_extent);

  auto map = std::shared_ptr<TerrainMap>(new TerrainMap());
  if (!origin.allFinite()) throw InputError("origin", "must be finite");
  map->origin_ = origin;
  map->options_ = opt;
  MapStats& st = map->stats_;
  st.rebuilt_whole_because = why;
  {
    map->density_ = DensityGrid(points, b);
    ingest::check_precision(b, map->density_.median_spacing());  // before voxel indices are computed
    // Thinning only where the map is denser than the voxel (a lidar map filtered at 0.1 m
    // has nothing to thin), then counting again.
    if (ingest::thins(opt, map->density_)) {
      const std::size_t before = points.size();
      points = ingest::thinned(std::move(points), opt.thin_voxel);
      st.thinned = before - points.size();
      map->density_ = DensityGrid(points, b);
      map->thinned_ = true;
    }
    st.spacing = map->density_.median_spacing();
  }
  // Neighbourhoods widen where the map is sparse: at least density_radius_factor x the local
  // spacing. The column grid is sized for the typical (median) one, in steps (column_size).
  st.roughness_radius = std::max(opt.roughness_radius, opt.density_radius_factor * st.spacing);
  const DensityGrid& density = map->density_;
  map->grid_ = ColumnGrid(std::move(points), ingest::column_size(opt, st.roughness_radius));
  map->stray_lattice_ = map->grid_.lattice();
  if (opt.remove_outliers) {
    const ArrayView<Point> pts = map->grid_.points();  // contiguous: 0..size()
    std::vector<uint8_t> stray(pts.size(), 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pts.size(), 4096), [&](const tbb::blocked_range<std::size_t>& range) {
      for (std::size_t k = range.begin(); k != range.end(); ++k) {
        const Point& p = pts[k];
        stray[k] = ingest::is_stray(map->grid_, p, ingest::radius_at(opt, density.spacing_at(p.x(), p.y())),
                                    opt.outlier_min_neighbours);
      }
    });
    PointList kept;
    kept.reserve(pts.size());
    for (std::size_t k = 0; k < pts.size(); ++k)
      if (!stray[k]) kept.push_back(pts[k]);
    st.outliers_removed = map->grid_.size() - kept.size();
    if (st.outliers_removed > 0) {
      map->grid_ = ColumnGrid(std::move(kept), ingest::column_size(opt, st.roughness_radius));
      map->resorted_ = true;
    }
  }
  // The map keeps its points tile by tile, where the next version can share them.
  map->grid_ = ColumnGrid::tiled(map->grid_);
  st.points = map->grid_.size();
  st.bounds = map->grid_.bounds();
  st.index_ms = ms_since(t0);

  // Per-point normal (plane fit over the cylinder neighbourhood) and roughness: the largest
  // step between any two of those neighbours measured along the normal.
  const auto t1 = std::chrono::steady_clock::now();
  const ColumnGrid& grid = map->grid_;
  map->normals_ = TileArray<Point>(grid.index_end());  // every point's element written below
  map->roughness_ = TileArray<float>(grid.index_end());
  map->isolated_ = TileArray<uint8_t>(grid.index_end());
  TileArray<float>& local = map->local_spacing_;  // each point's, for its neighbourhood and its disc
  local = TileArray<float>(grid.index_end());
  std::atomic<std::size_t> isolated{0};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, grid.column_count(), 256),
                    [&](const tbb::blocked_range<std::size_t>& range) {
    ingest::ColumnScratch scratch;
    const ingest::ColumnOut out{local.data(), map->normals_.data(), map->roughness_.data(), map->isolated_.data()};
    std::size_t lonely = 0;
    for (std::size_t c = range.begin(); c != range.end(); ++c) lonely += ingest::shape_column(grid, c, density, opt, scratch, out);
    isolated += lonely;
  });
  map->normals_.seal();
  map->roughness_.seal();
  map->isolated_.seal();
  local.seal();
  st.isolated_points = isolated;
  st.recomputed_points = grid.size();
  st.normals_ms = ms_since(t1);

  const auto t2 = std::chrono::steady_clock::now();
  // Each disc covers the gap to its neighbours at its own local spacing.
  map->caster_ = std::make_unique<SurfaceCaster>(grid, local.view(), opt.disc_radius_factor);
  st.tiles_built = map->caster_->tiles_built();
  st.embree_ms = ms_since(t2);
  st.total_ms = ms_since(t0);
  return map;
}

void TerrainMap::release_tile(std::size_t t) const {
  caster_->release(t);
  const int disc_x = caster_->tiles_x();
  const std::size_t grid_tile =
      static_cast<std::size_t>(t / disc_x / 2) * ColumnGrid::tiles_along(grid_.lattice().nx) + (t % disc_x) / 2;
  if (grid_tile >= grid_.runs().size()) return;
  const ColumnGrid::Run& r = grid_.runs()[grid_tile];
  if (!r.count || !grid_.tile_points()) return;
  grid_.tile_points()->drop(r.begin, r.count);
  normals_.drop(r.begin, r.count);
  roughness_.drop(r.begin, r.count);
  local_spacing_.drop(r.begin, r.count);
  isolated_.drop(r.begin, r.count);
}

TerrainMap::TerrainMap() {
  static std::atomic<uint64_t> next{1};
  id_ = next.fetch_add(1, std::memory_order_relaxed);
}

std::optional<double> TerrainMap::surface_z(double x, double y, std::optional<double> z_from) const {
  const double top = bounds().max.z() + 1.0;
  const double from = z_from ? *z_from : top;
  auto z = caster_->surface_below(x, y, from, from - bounds().min.z() + 1.0);
  if (!z) return std::nullopt;
  return *z;
}

std::vector<SurfaceSample> TerrainMap::profile(double ax, double ay, double bx, double by, double step,
                                               double max_rise, std::optional<double> z_from) const {
  if (!(step > 0)) throw InputError("step", "must be > 0");
  const double len = std::hypot(bx - ax, by - ay);
  const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
  std::vector<SurfaceSample> out;
  out.reserve(n + 1);
  std::optional<double> prev = z_from;
  int since_hit = 0;  // steps since the last sample that found the surface
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    SurfaceSample s{ax + t * (bx - ax), ay + t * (by - ay), std::nullopt};
    s.z = prev ? surface_z(s.x, s.y, *prev + max_rise * std::max(1, since_hit)) : surface_z(s.x, s.y);
    if (s.z) {
      prev = s.z;
      since_hit = 1;
    } else {
      ++since_hit;
    }
    out.push_back(s);
  }
  return out;
}

}  // namespace muons
