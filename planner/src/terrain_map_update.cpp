// TerrainMap::update: a map after an edit, redone only where the edit reached. Every step of
// a whole build (terrain_map.cpp) is local to a point's neighbourhood once the layout is fixed
// (the column lattice, the density cells): so the columns an edit changed are marked, widened
// by the farthest a neighbourhood reaches once for outliers and once more for normals and
// roughness, and everything outside is copied from the version before, in the same order a
// whole build gives it.
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include "map_ingest.hpp"
#include "muons/error.hpp"
#include "muons/terrain_map.hpp"

namespace muons {

using ingest::ms_since;

namespace {

bool same_options(const MapOptions& a, const MapOptions& b) {
  return a.roughness_radius == b.roughness_radius && a.roughness_half_height == b.roughness_half_height &&
         a.density_radius_factor == b.density_radius_factor && a.disc_radius_factor == b.disc_radius_factor &&
         a.remove_outliers == b.remove_outliers && a.thin_voxel == b.thin_voxel &&
         a.outlier_min_neighbours == b.outlier_min_neighbours && a.min_points == b.min_points;
}

bool same_lattice(const ColumnLattice& a, const ColumnLattice& b) {
  return a.same_columns(b) && a.nx == b.nx && a.ny == b.ny;
}

// The columns [i0, i1) x [j0, j1) of the lattice that an edit's marks can reach.
struct ColumnWindow {
  int i0 = 0, j0 = 0, i1 = 0, j1 = 0;
  ColumnWindow grown(int r, const ColumnLattice& l) const {
    return {std::max(0, i0 - r), std::max(0, j0 - r), std::min(l.nx, i1 + r), std::min(l.ny, j1 + r)};
  }
};

// Marks `to` every column of `win` with points whose neighbourhoods (reach columns, given for
// the window's columns row by row) see a column marked `from`, and every `from` column: one
// summed-area table over the window, one O(1) question a column. No `from` column lies outside
// `win`, so a question clamped to it loses none.
void spread(std::vector<uint8_t>& mark, const std::vector<int>& reach, const ColumnLattice& l, uint8_t from, uint8_t to,
            const ColumnWindow& win) {
  const int nx = win.i1 - win.i0, ny = win.j1 - win.j0;
  const std::size_t w = static_cast<std::size_t>(nx) + 1;
  std::vector<uint32_t> sum(w * (ny + 1), 0);  // sum[(j+1) w + i+1]: `from` columns in [0, i] x [0, j] of the window
  for (int j = 0; j < ny; ++j) {
    uint32_t row = 0;
    for (int i = 0; i < nx; ++i) {
      row += (mark[static_cast<std::size_t>(j + win.j0) * l.nx + i + win.i0] & from) != 0;
      sum[(j + 1) * w + i + 1] = sum[j * w + i + 1] + row;
    }
  }
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const std::size_t c = static_cast<std::size_t>(j + win.j0) * l.nx + i + win.i0;
      if (mark[c] & from) {
        mark[c] |= to;
        continue;
      }
      const int r = reach[static_cast<std::size_t>(j) * nx + i];
      if (!r) continue;
      const std::size_t i0 = std::max(0, i - r), i1 = std::min(nx - 1, i + r) + 1;
      const std::size_t j0 = std::max(0, j - r), j1 = std::min(ny - 1, j + r) + 1;
      if (sum[j1 * w + i1] - sum[j0 * w + i1] - sum[j1 * w + i0] + sum[j0 * w + i0]) mark[c] |= to;
    }
}

}  // namespace

std::shared_ptr<const TerrainMap> TerrainMap::update(const TerrainMap& before, const PointTiles& points, const PointList& removed,
                                                     const PointList& added, const MapOptions& opt, const Eigen::Vector3d& origin) {
  const auto t0 = std::chrono::steady_clock::now();
  ingest::check_input(points.size(), opt);
  if (!origin.allFinite()) throw InputError("origin", "must be finite");
  const auto whole = [&](const char* why) { return build_whole(points.flatten(), opt, origin, why); };
  if (!same_options(before.options_, opt) || before.origin_ != origin)
    return whole("other map options or origin than the version before's");
  if (before.thinned_) return whole("the version before was thinned");
  if (!same_lattice(before.grid_.lattice(), before.stray_lattice_))
    return whole("the version before lost a point at its edge as an outlier");

  std::unique_ptr<tbb::global_control> limit;
  if (opt.threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, opt.threads);
  auto map = std::shared_ptr<TerrainMap>(new TerrainMap());
  map->origin_ = origin;
  map->options_ = opt;
  MapStats& st = map->stats_;

  // The layout, exactly as a whole build computes it (from the squares' sums and the density
  // counts moved by the points changed); where it moved, only a whole build works.
  const Bounds b = ingest::check_points(points, opt.max_extent);
  map->density_ = DensityGrid::updated(before.density_, points, removed, added, b);
  const DensityGrid& density = map->density_;
  st.spacing = density.median_spacing();
  ingest::check_precision(b, st.spacing);
  if (ingest::thins(opt, density)) return whole("the edit makes the map dense enough to thin");
  st.roughness_radius = std::max(opt.roughness_radius, opt.density_radius_factor * st.spacing);
  const ColumnLattice lat = ColumnGrid::lattice_for(b, ingest::column_size(opt, st.roughness_radius), points.size());
  if (!lat.same_columns(before.stray_lattice_)) return whole("the edit moves the map's least x or y, or its column size");
  if (!density.same_cells(before.density_)) return whole("the edit moves the map's density cells");
  const ColumnLattice& old_lat = before.grid_.lattice();

  // Columns where points changed or see another spacing (kChanged); where outliers are redone
  // and points may come or go (kRedo: a neighbourhood sees a changed column); where normals and
  // roughness are redone (kReshape: a neighbourhood sees a kRedo column); and the points the
  // outlier test of kRedo columns looks at (kWindow).
  enum : uint8_t { kChanged = 1, kRedo = 2, kReshape = 4, kWindow = 8 };
  std::vector<uint8_t> mark(lat.columns(), 0);
  const auto column_of = [&](const Point& p) { return static_cast<std::size_t>(lat.j(p.y())) * lat.nx + lat.i(p.x()); };
  for (const PointList* changed : {&removed, &added})
    for (const Point& p : *changed) mark[column_of(p)] |= kChanged;
  constexpr float kRounding = 1e-3f;  // a point on a cell's side may look up the next cell
  const DensityGrid::BaseCells& cells = density.base_cells();
  for (const Eigen::Vector4f& cell : cells.changed_since(before.density_.base_cells()))
    for (int j = lat.j(cell[1] - kRounding); j <= lat.j(cell[3] + kRounding); ++j)
      for (int i = lat.i(cell[0] - kRounding); i <= lat.i(cell[2] + kRounding); ++i)
        mark[static_cast<std::size_t>(j) * lat.nx + i] |= kChanged;
  // Where the marks can go: the changed columns, grown by the farthest any neighbourhood reaches
  // (from the widest spacing of any density cell) once for kRedo, once more for kReshape and
  // once more for kWindow.
  ColumnWindow changed_cols{lat.nx, lat.ny, 0, 0};
  for (int j = 0; j < lat.ny; ++j)
    for (int i = 0; i < lat.nx; ++i)
      if (mark[static_cast<std::size_t>(j) * lat.nx + i])
        changed_cols = {std::min(changed_cols.i0, i), std::min(changed_cols.j0, j), std::max(changed_cols.i1, i + 1),
                        std::max(changed_cols.j1, j + 1)};
  const float widest_cell = *std::max_element(cells.spacing.begin(), cells.spacing.end());
  const int farthest = static_cast<int>(std::ceil(ingest::radius_at(opt, widest_cell) / lat.cell)) + 1;
  const ColumnWindow win = changed_cols.i1 > 0 ? changed_cols.grown(3 * farthest, lat) : ColumnWindow{};
  // How many columns the neighbourhoods of a column's points reach: from the widest spacing of
  // the density cells it overlaps (0 where no point was counted). Here and below, what is asked
  // only inside the window is held for the window's columns alone (in_window(c)): fresh pages
  // cost, and a map's lattice has millions of columns.
  const std::size_t win_nx = static_cast<std::size_t>(win.i1 - win.i0);
  const auto in_window = [&](std::size_t c) { return (c / lat.nx - win.j0) * win_nx + (c % lat.nx - win.i0); };
  std::vector<int> reach(win_nx * (win.j1 - win.j0), 0);
  const auto for_window = [&](auto&& f) {  // f(c) for the window's columns, in column order: no mark lies outside
    for (int j = win.j0; j < win.j1; ++j)
      for (int i = win.i0; i < win.i1; ++i) f(static_cast<std::size_t>(j) * lat.nx + i);
  };
  tbb::parallel_for(win.j0, win.j1, [&](int j) {
    const auto cell_index = [&](float v, float origin, int n) {
      return std::clamp(static_cast<int>(std::floor((v - origin) / cells.cell)), 0, n - 1);
    };
    const float y0 = lat.y0 + j * lat.cell;
    const int cj0 = cell_index(y0 - kRounding, cells.y0, cells.ny), cj1 = cell_index(y0 + lat.cell + kRounding, cells.y0, cells.ny);
    for (int i = win.i0; i < win.i1; ++i) {
      const float x0 = lat.x0 + i * lat.cell;
      const int ci0 = cell_index(x0 - kRounding, cells.x0, cells.nx), ci1 = cell_index(x0 + lat.cell + kRounding, cells.x0, cells.nx);
      float widest = 0;
      bool occupied = false;
      for (int cj = cj0; cj <= cj1; ++cj)
        for (int ci = ci0; ci <= ci1; ++ci) {
          const std::size_t c = static_cast<std::size_t>(cj) * cells.nx + ci;
          widest = std::max(widest, cells.spacing[c]);
          occupied = occupied || cells.occupied[c];
        }
      if (occupied)
        reach[static_cast<std::size_t>(j - win.j0) * win_nx + i - win.i0] =
            static_cast<int>(std::ceil(ingest::radius_at(opt, widest) / lat.cell)) + 1;
    }
  });
  spread(mark, reach, lat, kChanged, kRedo, win);
  spread(mark, reach, lat, kRedo, kReshape, win);
  for_window([&](std::size_t c) {
    if (!(mark[c] & kRedo)) return;
    const int i = static_cast<int>(c % lat.nx), j = static_cast<int>(c / lat.nx), r = reach[in_window(c)];
    for (int jj = std::max(0, j - r); jj <= std::min(lat.ny - 1, j + r); ++jj)
      for (int ii = std::max(0, i - r); ii <= std::min(lat.nx - 1, i + r); ++ii)
        mark[static_cast<std::size_t>(jj) * lat.nx + ii] |= kWindow;
  });

  // The points there before outliers are removed (the grid orders them as a whole build
  // does), from the squares that overlap the marks' window (with a column's margin for
  // rounding), in parallel.
  const Eigen::Vector4d wbox(lat.x0 + (win.i0 - 1) * lat.cell, lat.y0 + (win.j0 - 1) * lat.cell,
                             lat.x0 + (win.i1 + 1) * lat.cell, lat.y0 + (win.j1 + 1) * lat.cell);
  std::vector<const PointList*> in_reach;
  for (const PointTiles::Tile& t : points.tiles())
    if (win.i1 > win.i0 && t.bounds.overlaps_xy(wbox)) in_reach.push_back(t.points.get());
  const auto in_marks = [&](const Point& p) {
    return p.x() >= wbox[0] && p.x() <= wbox[2] && p.y() >= wbox[1] && p.y() <= wbox[3] && (mark[column_of(p)] & kWindow);
  };
  std::vector<std::size_t> at(in_reach.size() + 1, 0);  // counted, then written in place
  tbb::parallel_for(std::size_t{0}, in_reach.size(), [&](std::size_t n) {
    at[n + 1] = static_cast<std::size_t>(std::count_if(in_reach[n]->begin(), in_reach[n]->end(), in_marks));
  });
  for (std::size_t n = 0; n < in_reach.size(); ++n) at[n + 1] += at[n];
  PointList near(at.back());
  tbb::parallel_for(std::size_t{0}, in_reach.size(), [&](std::size_t n) {
    std::copy_if(in_reach[n]->begin(), in_reach[n]->end(), near.begin() + static_cast<std::ptrdiff_t>(at[n]), in_marks);
  });
  const ColumnGrid window(std::move(near), lat.window(win.i0, win.j0, win.i1, win.j1));
  std::vector<std::size_t> redo;  // columns whose points may change
  for_window([&](std::size_t c) {
    if (mark[c] & kRedo) redo.push_back(c);
  });
  std::vector<uint8_t> stray(window.size(), 0);
  if (opt.remove_outliers) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, redo.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t n = r.begin(); n != r.end(); ++n) {
        const auto [kb, ke] = window.column(in_window(redo[n]));
        for (uint32_t k = kb; k < ke; ++k) {
          const Point& p = window.points()[k];
          stray[k] = ingest::is_stray(window, p, ingest::radius_at(opt, density.spacing_at(p.x(), p.y())),
                                      opt.outlier_min_neighbours);
        }
      }
    });
  }
  const auto old_column = [&](std::size_t c) -> std::pair<uint32_t, uint32_t> {
    const int i = static_cast<int>(c % lat.nx), j = static_cast<int>(c / lat.nx);
    if (i >= old_lat.nx || j >= old_lat.ny) return {0, 0};
    return before.grid_.column(static_cast<std::size_t>(j) * old_lat.nx + i);
  };
  // The new columns: copied where nothing reached, remade from the window elsewhere. (Old
  // columns past the new grid's far sides held only points the edit removed.)
  std::vector<uint32_t> start(lat.columns() + 1, 0);
  for (std::size_t c = 0; c < lat.columns(); ++c) {
    std::size_t n = 0;
    if (mark[c] & kRedo) {
      const auto [kb, ke] = window.column(in_window(c));
      for (uint32_t k = kb; k < ke; ++k) n += !stray[k];
    } else {
      const auto [ob, oe] = old_column(c);
      n = oe - ob;
    }
    start[c + 1] = start[c] + static_cast<uint32_t>(n);
  }
  st.outliers_removed = points.size() - start.back();
  const bool resorted = st.outliers_removed > 0;
  if (resorted != before.resorted_)
    return whole(resorted ? "the edit makes the map's first outliers" : "the edit removes the map's last outliers");

  // The tiles: the version before's pages where no column was redone or reshaped (the same
  // points, normals and roughness), written anew elsewhere.
  std::vector<ColumnGrid::Run> runs = ColumnGrid::tile_runs(start, lat);
  std::vector<uint32_t> begin = ColumnGrid::column_begins(runs, start, lat);
  const int tiles_x = ColumnGrid::tiles_along(lat.nx);
  const int old_tiles_x = ColumnGrid::tiles_along(old_lat.nx), old_tiles_y = ColumnGrid::tiles_along(old_lat.ny);
  const auto tile_of = [&](std::size_t c) {
    return static_cast<std::size_t>(c / lat.nx / ColumnGrid::kTileColumns) * tiles_x + (c % lat.nx) / ColumnGrid::kTileColumns;
  };
  const auto old_run = [&](std::size_t t) -> const ColumnGrid::Run* {
    const int ti = static_cast<int>(t % tiles_x), tj = static_cast<int>(t / tiles_x);
    if (ti >= old_tiles_x || tj >= old_tiles_y) return nullptr;
    return &before.grid_.runs()[static_cast<std::size_t>(tj) * old_tiles_x + ti];
  };
  std::vector<uint8_t> redo_tile(runs.size(), 0);
  // Embree's tiles (SurfaceCaster's, a quarter of these) to build anew: their points or radii changed.
  constexpr int kDiscTile = SurfaceCaster::kTileColumns;
  const int disc_tiles_x = SurfaceCaster::tiles_along(lat.nx), disc_tiles_y = SurfaceCaster::tiles_along(lat.ny);
  std::vector<uint8_t> rebuild(static_cast<std::size_t>(disc_tiles_x) * disc_tiles_y, 0);
  const auto rebuild_columns = [&](int i0, int j0, int i1, int j1) {  // the disc tiles over columns [i0, i1) x [j0, j1)
    for (int tj = j0 / kDiscTile; tj <= (j1 - 1) / kDiscTile; ++tj)
      for (int ti = i0 / kDiscTile; ti <= (i1 - 1) / kDiscTile; ++ti) rebuild[static_cast<std::size_t>(tj) * disc_tiles_x + ti] = 1;
  };
  for_window([&](std::size_t c) {
    if (mark[c] & (kRedo | kReshape)) redo_tile[tile_of(c)] = 1;
    if (mark[c] & kRedo) {
      const int i = static_cast<int>(c % lat.nx), j = static_cast<int>(c / lat.nx);
      rebuild_columns(i, j, i + 1, j + 1);
    }
  });
  for (std::size_t t = 0; t < runs.size(); ++t) {
    const ColumnGrid::Run* o = old_run(t);
    if (runs[t].count && (!o || o->count != runs[t].count)) {  // its far columns went
      redo_tile[t] = 1;
      const ColumnGrid::TileColumns tc = ColumnGrid::tile_columns(static_cast<int>(t % tiles_x), static_cast<int>(t / tiles_x), lat);
      rebuild_columns(tc.i0, tc.j0, tc.i1, tc.j1);
    }
  }
  const std::size_t extent = runs.back().begin + TileArray<Point>::capacity_for(runs.back().count);
  auto pts = std::make_shared<TileArray<Point>>(extent);
  map->normals_ = TileArray<Point>(extent);
  map->roughness_ = TileArray<float>(extent);
  map->isolated_ = TileArray<uint8_t>(extent);
  map->local_spacing_ = TileArray<float>(extent);
  std::vector<std::size_t> redone;  // tiles written anew
  map->shares_with_ = before.id_;
  map->shared_tile_.assign(runs.size(), -1);
  for (std::size_t t = 0; t < runs.size(); ++t) {
    if (!runs[t].count) continue;
    if (redo_tile[t]) {
      redone.push_back(t);
      continue;
    }
    const ColumnGrid::Run& o = *old_run(t);
    const uint32_t at = runs[t].begin, n = runs[t].count;
    pts->share(at, *before.grid_.tile_points(), o.begin, n);
    map->normals_.share(at, before.normals_, o.begin, n);
    map->roughness_.share(at, before.roughness_, o.begin, n);
    map->isolated_.share(at, before.isolated_, o.begin, n);
    map->local_spacing_.share(at, before.local_spacing_, o.begin, n);
    runs[t].bounds = o.bounds;
    map->shared_tile_[t] = static_cast<int32_t>(&o - before.grid_.runs().data());
    ++st.tiles_shared;
  }
  // In the tiles redone: columns no edit reached copied, the rest remade from the window (their
  // normals computed below).
  tbb::parallel_for(std::size_t{0}, redone.size(), [&](std::size_t n) {
    const std::size_t t = redone[n];
    pts->populate(runs[t].begin, runs[t].count);
    map->normals_.populate(runs[t].begin, runs[t].count);
    map->roughness_.populate(runs[t].begin, runs[t].count);
    map->isolated_.populate(runs[t].begin, runs[t].count);
    map->local_spacing_.populate(runs[t].begin, runs[t].count);
    const int ti = static_cast<int>(t % tiles_x), tj = static_cast<int>(t / tiles_x);
    const ColumnGrid::TileColumns tc = ColumnGrid::tile_columns(ti, tj, lat);
    for (int j = tc.j0; j < tc.j1; ++j)
      for (int i = tc.i0; i < tc.i1; ++i) {
        const std::size_t c = static_cast<std::size_t>(j) * lat.nx + i;
        uint32_t out = begin[c];
        const uint32_t end = out + start[c + 1] - start[c];
        if (mark[c] & kRedo) {
          const auto [kb, ke] = window.column(in_window(c));
          for (uint32_t k = kb; k < ke; ++k)
            if (!stray[k]) (*pts)[out++] = window.points()[k];
          // A whole build sorts the columns again after removing outliers: the same here.
          if (resorted && end - begin[c] > 1)
            std::sort(pts->data() + begin[c], pts->data() + end, ColumnGrid::below);
          continue;
        }
        const std::pair<uint32_t, uint32_t> old = old_column(c);  // (not a structured binding: lambdas capture it)
        const auto copy = [&](const auto& from, auto& to) {
          std::copy(from.data() + old.first, from.data() + old.second, to.data() + out);
        };
        copy(before.grid_.points(), *pts);
        copy(before.normals_, map->normals_);
        copy(before.roughness_, map->roughness_);
        copy(before.isolated_, map->isolated_);
        copy(before.local_spacing_, map->local_spacing_);
      }
    runs[t].bounds = bounds_of(pts->data() + runs[t].begin, runs[t].count);
  });
  pts->seal();
  map->grid_ = ColumnGrid(std::move(pts), std::move(runs), std::move(begin), std::move(start), lat);
  map->stray_lattice_ = lat;
  map->resorted_ = resorted;
  if (resorted && !same_lattice(ColumnGrid::lattice_for(map->grid_.bounds(), ingest::column_size(opt, st.roughness_radius), map->grid_.size()), lat))
    return whole("the edit makes an outlier of a point at the map's edge");
  st.points = map->grid_.size();
  st.bounds = map->grid_.bounds();
  st.index_ms = ms_since(t0);

  // Normals and roughness where a neighbourhood may have changed.
  const auto t1 = std::chrono::steady_clock::now();
  const ColumnGrid& grid = map->grid_;
  std::vector<std::size_t> reshape;
  for_window([&](std::size_t c) {
    if (mark[c] & kReshape) reshape.push_back(c);
  });
  std::vector<std::size_t> done(reshape.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, reshape.size(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
    ingest::ColumnScratch scratch;
    const ingest::ColumnOut out{map->local_spacing_.data(), map->normals_.data(), map->roughness_.data(), map->isolated_.data()};
    for (std::size_t n = r.begin(); n != r.end(); ++n) {
      ingest::shape_column(grid, reshape[n], density, opt, scratch, out);
      const auto [kb, ke] = grid.column(reshape[n]);
      done[n] = ke - kb;
    }
  });
  for (std::size_t n : done) st.recomputed_points += n;
  map->normals_.seal();
  map->roughness_.seal();
  map->isolated_.seal();
  map->local_spacing_.seal();
  // Isolated points: the version before's count, less its tiles not shared, plus those redone.
  st.isolated_points = before.stats_.isolated_points;
  const int tiles_y = ColumnGrid::tiles_along(lat.ny);
  for (std::size_t t = 0; t < before.grid_.runs().size(); ++t) {
    const int ti = static_cast<int>(t % old_tiles_x), tj = static_cast<int>(t / old_tiles_x);
    const std::size_t now = static_cast<std::size_t>(tj) * tiles_x + ti;
    if (ti < tiles_x && tj < tiles_y && map->grid_.runs()[now].count && !redo_tile[now]) continue;  // shared
    const ColumnGrid::Run& o = before.grid_.runs()[t];
    for (uint32_t k = o.begin; k < o.begin + o.count; ++k) st.isolated_points -= before.isolated_[k];
  }
  for (std::size_t t : redone) {
    const ColumnGrid::Run& r = map->grid_.runs()[t];
    for (uint32_t k = r.begin; k < r.begin + r.count; ++k) st.isolated_points += map->isolated_[k];
  }
  st.normals_ms = ms_since(t1);

  // Embree: new scenes for the tiles whose points or radii changed (kRedo), the rest shared.
  const auto t2 = std::chrono::steady_clock::now();
  map->caster_ = std::make_unique<SurfaceCaster>(*before.caster_, grid, map->local_spacing_.view(), opt.disc_radius_factor, rebuild);
  st.tiles_built = map->caster_->tiles_built();
  st.embree_ms = ms_since(t2);
  st.incremental = true;
  st.total_ms = ms_since(t0);
  return map;
}

}  // namespace muons
