#pragma once
// A 2D grid of vertical columns over the map's xy extent. Points are stored column by
// column and sorted by z inside each column, so a query visits only the columns it
// overlaps and binary-searches its z band. Ground maps are 2.5D almost everywhere, which
// makes this faster than a 3D tree for the box and cylinder queries TA needs, while the z
// band keeps multi-level maps (a ramp under a bridge) apart.
//
// Two layouts: contiguous (columns row by row; what queries over a list of points use) and
// tiled (a map's: tiles of kTileColumns x kTileColumns columns, each tile's points one run
// starting on a page of TilePages, columns row by row inside it), so that versions of a map
// share the pages of the tiles an update did not touch. Point indices follow the layout; the
// tiled one leaves gaps between runs.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "muons/geometry.hpp"
#include "muons/tile_pages.hpp"

namespace muons {

// Where the columns lie: column (i, j) covers x in [x0 + (i0 + i) cell, x0 + (i0 + i + 1) cell),
// likewise y; queries beyond the grid clamp to its edge columns. i0 and j0 are 0 but in a
// window of a larger lattice (window()), whose columns are the larger one's to the last bit.
struct ColumnLattice {
  float x0 = 0, y0 = 0, cell = 1;
  int nx = 0, ny = 0;
  int i0 = 0, j0 = 0;
  // Column of a coordinate, clamped to the grid.
  static int col(float v, float origin, float cell, int first, int n) {
    return std::clamp(static_cast<int>(std::floor((v - origin) / cell)) - first, 0, n - 1);
  }
  int i(float x) const { return col(x, x0, cell, i0, nx); }
  int j(float y) const { return col(y, y0, cell, j0, ny); }
  std::size_t columns() const { return static_cast<std::size_t>(nx) * ny; }
  // The same columns (origin and size; the grid may have grown or shrunk at its far sides).
  bool same_columns(const ColumnLattice& o) const {
    return x0 == o.x0 && y0 == o.y0 && cell == o.cell && i0 == o.i0 && j0 == o.j0;
  }
  // Columns [i0, i1) x [j0, j1) of this lattice as a lattice of their own.
  ColumnLattice window(int wi0, int wj0, int wi1, int wj1) const {
    return {x0, y0, cell, wi1 - wi0, wj1 - wj0, i0 + wi0, j0 + wj0};
  }
};

class ColumnGrid {
 public:
  // The tiles of the tiled layout, and of SurfaceCaster's scenes: 32 m at 0.25 m columns.
  static constexpr int kTileColumns = 128;
  // A tile's points: indices [begin, begin + count), starting on a multiple of TileArray's kAlign.
  struct Run {
    uint32_t begin = 0, count = 0;
    Bounds bounds;  // of its points (when count > 0)
  };

  // The order inside a column: by z (what its queries search), ties by x, then y, so that a
  // grid, and a map, depends on its points and not on the order they came in.
  static bool below(const Point& a, const Point& b) {
    if (a.z() != b.z()) return a.z() < b.z();
    return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y();
  }

  ColumnGrid() = default;
  // Takes the points and reorders them into column-major order (`below` inside a column), on a lattice with
  // its origin at the points' least x and y (contiguous layout).
  ColumnGrid(PointList points, float cell_size);
  // The lattice the first constructor uses: origin at the bounds' least x and y, columns of
  // cell_size, doubled until the table stays bounded for n points.
  static ColumnLattice lattice_for(const Bounds& bounds, float cell_size, std::size_t n);
  // The same on a given lattice (every point must fall inside it).
  ColumnGrid(PointList points, const ColumnLattice& lattice);

  // The tiled layout of `contiguous`'s columns, each column's points in the same order.
  static ColumnGrid tiled(const ColumnGrid& contiguous);
  // Where the tiled layout puts the points of columns whose counts `start` gives (start[c + 1] -
  // start[c] points in column c, start.size() == lattice.columns() + 1): one run per tile,
  // tiles_y x tiles_x (bounds not set), and the first index of every column.
  static std::vector<Run> tile_runs(const std::vector<uint32_t>& start, const ColumnLattice& lattice);
  static std::vector<uint32_t> column_begins(const std::vector<Run>& runs, const std::vector<uint32_t>& start,
                                             const ColumnLattice& lattice);
  // A tiled grid of points already placed by tile_runs and column_begins (runs with bounds).
  ColumnGrid(std::shared_ptr<const TileArray<Point>> points, std::vector<Run> runs, std::vector<uint32_t> begin,
             std::vector<uint32_t> start, const ColumnLattice& lattice);
  static int tiles_along(int columns) { return (columns + kTileColumns - 1) / kTileColumns; }
  // The columns [i0, i1) x [j0, j1) of tile (ti, tj) of `size` columns a side (the grid's, or
  // another tiling's), the far tiles cut at the lattice's edge.
  struct TileColumns {
    int i0, i1, j0, j1;
  };
  static TileColumns tile_columns(int ti, int tj, const ColumnLattice& l, int size = kTileColumns) {
    return {ti * size, std::min(l.nx, (ti + 1) * size), tj * size, std::min(l.ny, (tj + 1) * size)};
  }

  ArrayView<Point> points() const { return {points_, index_end_}; }
  std::size_t size() const { return size_; }             // the points held
  std::size_t index_end() const { return index_end_; }   // arrays indexed like the points have this size
  float cell_size() const { return lattice_.cell; }
  const Bounds& bounds() const { return bounds_; }
  const ColumnLattice& lattice() const { return lattice_; }
  std::size_t occupied_columns() const { return occupied_; }
  // Tiled layout: the tiles' runs (tiles_y x tiles_x) and their pages; contiguous: one run.
  const std::vector<Run>& runs() const { return runs_; }
  const std::shared_ptr<const TileArray<Point>>& tile_points() const { return tiles_; }

  // Calls f(index) for every point, column by column in lattice order: the same order in
  // either layout.
  template <class F>
  void for_each_point(F&& f) const {
    for (std::size_t c = 0; c + 1 < start_.size(); ++c)
      for (uint32_t k = begin_[c], e = k + start_[c + 1] - start_[c]; k < e; ++k) f(k);
  }

  // Calls f(index) for every point with x in [x0, x1], y in [y0, y1], z in [z0, z1].
  template <class F>
  void for_each_in_box(float x0, float y0, float x1, float y1, float z0, float z1, F&& f) const {
    if (size_ == 0) return;
    const int i0 = lattice_.i(x0), i1 = lattice_.i(x1);
    const int j0 = lattice_.j(y0), j1 = lattice_.j(y1);
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const std::size_t c = static_cast<std::size_t>(j) * lattice_.nx + i;
        auto [b, e] = z_range(c, z0, z1);
        for (uint32_t k = b; k < e; ++k) {
          const Point& p = points_[k];
          if (p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1) f(k);
        }
      }
    }
  }

  // Calls f(index) for every point within horizontal distance r of (cx, cy) and with
  // z in [cz - half_height, cz + half_height]: a vertical cylinder.
  template <class F>
  void for_each_in_cylinder(const Point& c, float r, float half_height, F&& f) const {
    const float r2 = r * r;
    for_each_in_box(c.x() - r, c.y() - r, c.x() + r, c.y() + r, c.z() - half_height,
                    c.z() + half_height, [&](uint32_t k) {
                      const float dx = points_[k].x() - c.x(), dy = points_[k].y() - c.y();
                      if (dx * dx + dy * dy <= r2) f(k);
                    });
  }

  // Whether at least n points other than c itself lie within distance r of c (3D); stops at
  // the n-th, visiting c's own column first.
  bool has_neighbours(const Point& c, float r, int n) const {
    const float r2 = r * r;
    int found = -1;  // c is among the points
    const auto visit = [&](int i, int j) {
      const std::size_t col = static_cast<std::size_t>(j) * lattice_.nx + i;
      auto [b, e] = z_range(col, c.z() - r, c.z() + r);
      for (uint32_t k = b; k < e; ++k)
        if ((points_[k] - c).squaredNorm() <= r2 && ++found >= n) return true;
      return false;
    };
    const int ci = lattice_.i(c.x()), cj = lattice_.j(c.y());
    if (visit(ci, cj)) return true;
    const int i0 = lattice_.i(c.x() - r), i1 = lattice_.i(c.x() + r);
    const int j0 = lattice_.j(c.y() - r), j1 = lattice_.j(c.y() + r);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i)
        if ((i != ci || j != cj) && visit(i, j)) return true;
    return false;
  }

  // Points in the columns overlapping [x0, x1] x [y0, y1], at any height (whole columns:
  // an upper bound of the box's count, in O(columns)).
  std::size_t count_in_columns(float x0, float y0, float x1, float y1) const {
    if (size_ == 0) return 0;
    const int i0 = lattice_.i(x0), i1 = lattice_.i(x1);
    const int j0 = lattice_.j(y0), j1 = lattice_.j(y1);
    std::size_t n = 0;
    for (int j = j0; j <= j1; ++j) {
      const std::size_t row = static_cast<std::size_t>(j) * lattice_.nx;
      n += start_[row + i1 + 1] - start_[row + i0];
    }
    return n;
  }

  // Column index range [begin, end) of column c (for cell-by-cell processing).
  std::size_t column_count() const { return start_.empty() ? 0 : start_.size() - 1; }
  std::pair<uint32_t, uint32_t> column(std::size_t c) const { return {begin_[c], begin_[c] + start_[c + 1] - start_[c]}; }
  // Points per column, as prefix sums in column order: column c holds start()[c + 1] - start()[c].
  const std::vector<uint32_t>& start() const { return start_; }

 private:
  std::pair<uint32_t, uint32_t> z_range(std::size_t c, float z0, float z1) const {
    const auto [cb, ce] = column(c);
    const Point* first = points_ + cb;
    const Point* last = points_ + ce;
    const Point* b = std::lower_bound(first, last, z0, [](const Point& p, float z) { return p.z() < z; });
    const Point* e = std::upper_bound(b, last, z1, [](float z, const Point& p) { return z < p.z(); });
    return {static_cast<uint32_t>(b - points_), static_cast<uint32_t>(e - points_)};
  }
  void count_occupied();

  const Point* points_ = nullptr;
  std::shared_ptr<const PointList> list_;          // contiguous layout's points
  std::shared_ptr<const TileArray<Point>> tiles_;  // tiled layout's
  std::vector<Run> runs_;
  std::vector<uint32_t> begin_;  // column c holds points [begin_[c], begin_[c] + start_[c+1] - start_[c])
  std::vector<uint32_t> start_;
  std::size_t size_ = 0, index_end_ = 0;
  Bounds bounds_;
  ColumnLattice lattice_;
  std::size_t occupied_ = 0;
};

}  // namespace muons
