// TerrainMap::build_saved: a whole build made tile by tile, straight into a saved map's files.
// Once the layout is fixed (the density cells, the column lattice) every step of a build is
// local to a point's neighbourhood (terrain_map_update.cpp makes the same argument): so each
// 32 m tile is built from the raw squares within the farthest neighbourhood of it, written to
// its file and dropped. What is held is the raw points, the column starts and one tile's
// neighbourhood per thread: a map larger than memory's share for it still builds, bit for bit
// as build() gives it.
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <tuple>

#include "map_file.hpp"
#include "map_ingest.hpp"
#include "muons/error.hpp"
#include "muons/terrain_map.hpp"

namespace muons {
namespace {

// Columns [i0, i1) x [j0, j1) of a lattice.
struct Columns {
  int i0, j0, i1, j1;
};

// Tile t of `l` grown by `halo` columns, cut at the lattice's sides.
Columns tile_with_halo(std::size_t t, const ColumnLattice& l, int halo) {
  const int tiles_x = ColumnGrid::tiles_along(l.nx);
  const ColumnGrid::TileColumns tc = ColumnGrid::tile_columns(static_cast<int>(t % tiles_x), static_cast<int>(t / tiles_x), l);
  return {std::max(0, tc.i0 - halo), std::max(0, tc.j0 - halo), std::min(l.nx, tc.i1 + halo), std::min(l.ny, tc.j1 + halo)};
}

bool lexically_less(const Point& a, const Point& b) {
  return std::tie(a[0], a[1], a[2]) < std::tie(b[0], b[1], b[2]);
}

// The points a build removes as outliers, by the raw square that holds them: a point's verdict
// rests on its position alone, so a copy of a stray point is one too.
class Strays {
 public:
  explicit Strays(const PointTiles& squares) : squares_(squares), in_(squares.tiles().size()) {}
  void add(const std::vector<Point>& found) {
    for (const Point& p : found) in_[square_of(p)].push_back(p);
  }
  void sort() {
    for (auto& s : in_) std::sort(s.begin(), s.end(), lexically_less);
  }
  bool none_in(std::size_t square) const { return in_[square].empty(); }
  bool contains(std::size_t square, const Point& p) const {
    const auto& s = in_[square];
    return std::binary_search(s.begin(), s.end(), p, lexically_less);
  }
  std::size_t count() const {  // the points removed, copies included
    std::size_t n = 0;
    for (std::size_t q = 0; q < in_.size(); ++q) {
      if (in_[q].empty()) continue;
      for (const Point& p : *squares_.tiles()[q].points) n += contains(q, p);
    }
    return n;
  }
  // Whether a stray point lies on a side of `b` (the kept points' bounds then differ).
  bool on_side_of(const Bounds& b) const {
    for (const auto& s : in_)
      for (const Point& p : s)
        for (int a = 0; a < 3; ++a)
          if (p[a] == b.min[a] || p[a] == b.max[a]) return true;
    return false;
  }

 private:
  std::size_t square_of(const Point& p) const {
    const auto [i, j] = PointTiles::tile_of(p);
    const auto& t = squares_.tiles();
    const auto it = std::lower_bound(t.begin(), t.end(), std::make_pair(j, i),
                                     [](const PointTiles::Tile& a, const std::pair<int, int>& ji) {
                                       return std::make_pair(a.j, a.i) < ji;
                                     });
    return static_cast<std::size_t>(it - t.begin());
  }
  const PointTiles& squares_;
  std::vector<std::vector<Point>> in_;
};

// The points of columns `w` of `l` (less the strays, when given), as a grid of those columns.
ColumnGrid window_of(const PointTiles& squares, const ColumnLattice& l, const Columns& w, const Strays* strays) {
  constexpr double kFar = std::numeric_limits<double>::infinity();
  // The squares that can hold them (a column's margin for rounding; unbounded past the
  // lattice's sides, where columns clamp).
  const Eigen::Vector4d box(w.i0 > 0 ? l.x0 + (w.i0 - 1.0) * l.cell : -kFar, w.j0 > 0 ? l.y0 + (w.j0 - 1.0) * l.cell : -kFar,
                            w.i1 < l.nx ? l.x0 + (w.i1 + 1.0) * l.cell : kFar, w.j1 < l.ny ? l.y0 + (w.j1 + 1.0) * l.cell : kFar);
  PointList near;
  for (std::size_t q = 0; q < squares.tiles().size(); ++q) {
    const PointTiles::Tile& s = squares.tiles()[q];
    if (!s.bounds.overlaps_xy(box)) continue;
    const bool check = strays && !strays->none_in(q);
    for (const Point& p : *s.points) {
      const int i = l.i(p.x()), j = l.j(p.y());
      if (i < w.i0 || i >= w.i1 || j < w.j0 || j >= w.j1) continue;
      if (check && strays->contains(q, p)) continue;
      near.push_back(p);
    }
  }
  return ColumnGrid(std::move(near), l.window(w.i0, w.j0, w.i1, w.j1));
}

}  // namespace

std::shared_ptr<const TerrainMap> TerrainMap::build_saved(const PointTiles& points, const MapOptions& opt,
                                                          const Eigen::Vector3d& origin, const std::string& dir,
                                                          uint64_t version) {
  const auto t0 = std::chrono::steady_clock::now();
  if (version == 0) throw std::invalid_argument("TerrainMap::build_saved: versions start at 1");
  ingest::check_input(points.size(), opt);
  if (!origin.allFinite()) throw InputError("origin", "must be finite");
  std::unique_ptr<tbb::global_control> limit;
  if (opt.threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, opt.threads);
  const Bounds b = ingest::check_points(points, opt.max_extent);

  // The layout, as a whole build computes it.
  const DensityGrid density(points, b);
  ingest::check_precision(b, density.median_spacing());
  if (ingest::thins(opt, density)) {  // thinning's voxels are not the squares': built whole
    const auto whole = build_whole(points.flatten(), opt, origin, "");
    whole->save(dir, version);
    return open(dir, version, whole.get());
  }
  MapStats st;
  st.spacing = density.median_spacing();
  st.roughness_radius = std::max(opt.roughness_radius, opt.density_radius_factor * st.spacing);
  const float cell = ingest::column_size(opt, st.roughness_radius);
  const ColumnLattice stray_lattice = ColumnGrid::lattice_for(b, cell, points.size());
  // The farthest any neighbourhood reaches, in columns (from the widest spacing of any cell).
  const std::vector<float>& spacings = density.base_cells().spacing;
  const float farthest_m = ingest::radius_at(opt, *std::max_element(spacings.begin(), spacings.end()));
  const auto halo = [&](const ColumnLattice& l) { return static_cast<int>(std::ceil(farthest_m / l.cell)) + 1; };

  // Outliers, tile by tile of the lattice of all points.
  Strays strays(points);
  if (opt.remove_outliers) {
    const std::size_t tiles = static_cast<std::size_t>(ColumnGrid::tiles_along(stray_lattice.nx)) *
                              ColumnGrid::tiles_along(stray_lattice.ny);
    std::vector<std::vector<Point>> found(tiles);
    tbb::parallel_for(std::size_t{0}, tiles, [&](std::size_t t) {
      const Columns w = tile_with_halo(t, stray_lattice, halo(stray_lattice));
      const ColumnGrid grid = window_of(points, stray_lattice, w, nullptr);
      if (grid.size() == 0) return;
      const Columns own = tile_with_halo(t, stray_lattice, 0);
      const std::size_t wide = static_cast<std::size_t>(w.i1 - w.i0);
      for (int j = own.j0; j < own.j1; ++j)
        for (int i = own.i0; i < own.i1; ++i) {
          const auto [kb, ke] = grid.column(static_cast<std::size_t>(j - w.j0) * wide + (i - w.i0));
          for (uint32_t k = kb; k < ke; ++k) {
            const Point& p = grid.points()[k];
            if (ingest::is_stray(grid, p, ingest::radius_at(opt, density.spacing_at(p.x(), p.y())), opt.outlier_min_neighbours))
              found[t].push_back(p);
          }
        }
    });
    for (const auto& f : found) strays.add(f);
    strays.sort();
  }
  st.outliers_removed = strays.count();
  const std::size_t kept = points.size() - st.outliers_removed;
  // The lattice of the points kept (a whole build lays them out again when it removed any).
  ColumnLattice lat = stray_lattice;
  if (st.outliers_removed > 0) {
    Bounds kb = b;
    if (strays.on_side_of(b)) {
      bool any = false;
      for (std::size_t q = 0; q < points.tiles().size(); ++q)
        for (const Point& p : *points.tiles()[q].points) {
          if (!strays.none_in(q) && strays.contains(q, p)) continue;
          kb = any ? Bounds{kb.min.cwiseMin(p), kb.max.cwiseMax(p)} : Bounds{p, p};
          any = true;
        }
    }
    lat = ColumnGrid::lattice_for(kb, cell, kept);
  }

  // Where the tiled layout puts each column's points.
  std::vector<uint32_t> start(lat.columns() + 1, 0);
  {
    std::unique_ptr<std::atomic<uint32_t>[]> count(new std::atomic<uint32_t>[lat.columns()]());
    tbb::parallel_for(std::size_t{0}, points.tiles().size(), [&](std::size_t q) {
      const bool check = !strays.none_in(q);
      for (const Point& p : *points.tiles()[q].points)
        if (!check || !strays.contains(q, p))
          count[static_cast<std::size_t>(lat.j(p.y())) * lat.nx + lat.i(p.x())].fetch_add(1, std::memory_order_relaxed);
    });
    for (std::size_t c = 0; c < lat.columns(); ++c) start[c + 1] = start[c] + count[c].load(std::memory_order_relaxed);
  }
  std::vector<ColumnGrid::Run> runs = ColumnGrid::tile_runs(start, lat);
  const std::vector<uint32_t> begin = ColumnGrid::column_begins(runs, start, lat);

  // Each tile from its neighbourhood's kept points: its normals, roughness and extents, its file.
  std::filesystem::create_directories(dir);
  const int tiles_x = ColumnGrid::tiles_along(lat.nx);
  constexpr int kDisc = SurfaceCaster::kTileColumns;
  static_assert(ColumnGrid::kTileColumns == 2 * kDisc, "a tile holds 2 x 2 ray-cast tiles");
  const int disc_x = SurfaceCaster::tiles_along(lat.nx), disc_y = SurfaceCaster::tiles_along(lat.ny);
  std::vector<SurfaceCaster::Extent> extents(static_cast<std::size_t>(disc_x) * disc_y);
  std::vector<uint64_t> generation(runs.size(), 0);
  std::atomic<std::size_t> isolated{0};
  tbb::parallel_for(std::size_t{0}, runs.size(), [&](std::size_t t) {
    ColumnGrid::Run& run = runs[t];
    if (!run.count) return;
    const Columns w = tile_with_halo(t, lat, halo(lat)), own = tile_with_halo(t, lat, 0);
    const ColumnGrid grid = window_of(points, lat, w, &strays);
    const std::size_t wide = static_cast<std::size_t>(w.i1 - w.i0);
    const auto in_window = [&](int i, int j) { return static_cast<std::size_t>(j - w.j0) * wide + (i - w.i0); };
    std::vector<float> local(grid.size()), rough(grid.size());
    std::vector<Point> normals(grid.size());
    std::vector<uint8_t> lonely(grid.size());
    tbb::parallel_for(own.j0, own.j1, [&](int j) {
      ingest::ColumnScratch scratch;
      const ingest::ColumnOut out{local.data(), normals.data(), rough.data(), lonely.data()};
      std::size_t n = 0;
      for (int i = own.i0; i < own.i1; ++i) n += ingest::shape_column(grid, in_window(i, j), density, opt, scratch, out);
      isolated += n;
    });
    // The tile's run: its columns row by row, as the map's arrays hold them.
    PointList tp(run.count), tn(run.count);
    std::vector<float> tr(run.count), tl(run.count);
    std::vector<uint8_t> ti(run.count);
    for (int j = own.j0; j < own.j1; ++j)
      for (int i = own.i0; i < own.i1; ++i) {
        const std::size_t c = static_cast<std::size_t>(j) * lat.nx + i;
        const auto [kb, ke] = grid.column(in_window(i, j));
        if (ke - kb != start[c + 1] - start[c]) throw std::logic_error("TerrainMap::build_saved: a column's points differ");
        uint32_t out = begin[c] - run.begin;
        for (uint32_t k = kb; k < ke; ++k, ++out) {
          tp[out] = grid.points()[k], tn[out] = normals[k], tr[out] = rough[k], tl[out] = local[k], ti[out] = lonely[k];
        }
      }
    run.bounds = bounds_of(tp.data(), tp.size());
    const int tx = static_cast<int>(t % tiles_x), ty = static_cast<int>(t / tiles_x);
    for (int dy = 2 * ty; dy < std::min(disc_y, 2 * ty + 2); ++dy)
      for (int dx = 2 * tx; dx < std::min(disc_x, 2 * tx + 2); ++dx) {
        const ColumnGrid::TileColumns dc = ColumnGrid::tile_columns(dx, dy, lat, kDisc);
        SurfaceCaster::ExtentOf of;
        for (int j = dc.j0; j < dc.j1; ++j)
          for (int i = dc.i0; i < dc.i1; ++i) {
            const std::size_t c = static_cast<std::size_t>(j) * lat.nx + i;
            for (uint32_t k = begin[c] - run.begin, e = k + start[c + 1] - start[c]; k < e; ++k)
              of.add(tp[k], tl[k] * opt.disc_radius_factor);
          }
        extents[static_cast<std::size_t>(dy) * disc_x + dx] = of.done();
      }
    std::vector<char> buf;
    MapFile::write_tile(dir, t, version, {tp.data(), tn.data(), tr.data(), tl.data(), ti.data(), run.count}, buf);
    generation[t] = version;
  });

  st.points = kept;
  st.isolated_points = isolated;
  bool any = false;
  for (const ColumnGrid::Run& r : runs) {
    if (!r.count) continue;
    st.bounds = any ? Bounds{st.bounds.min.cwiseMin(r.bounds.min), st.bounds.max.cwiseMax(r.bounds.max)} : r.bounds;
    any = true;
  }
  st.recomputed_points = kept;
  st.total_ms = ingest::ms_since(t0);
  MapFile::write_meta(dir, version,
                      {generation, opt, stray_lattice, false, st.outliers_removed > 0, origin, st, lat, start, runs, density,
                       opt.disc_radius_factor, extents});
  return open(dir, version);
}

}  // namespace muons
