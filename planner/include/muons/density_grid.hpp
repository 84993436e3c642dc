#pragma once
// Local point spacing over a map's xy extent. Real scans are dense near the sensor and sparse
// far from it (a hundredfold in a terrestrial scan), so one global spacing is wrong almost
// everywhere. Points are counted on a pyramid of grids (base cell, then each level twice as
// coarse); the spacing at (x, y) is sqrt(cell area / points) on the finest level whose cell
// holds enough points to be a fair sample, which is exact for a regular grid of posts.
#include <cstdint>
#include <vector>

#include "muons/geometry.hpp"
#include "muons/point_tiles.hpp"

namespace muons {

struct MapFile;

class DensityGrid {
 public:
  DensityGrid() = default;
  // min_count: points a cell needs before its count is trusted (sampling noise ~ 1/sqrt(n)).
  DensityGrid(const PointList& points, const Bounds& bounds, float base_cell = 0.5f, int min_count = 16);
  DensityGrid(const PointTiles& points, const Bounds& bounds, float base_cell = 0.5f, int min_count = 16);
  // The grid of `points`, which are `before`'s points less `removed` plus `added`, with
  // `before`'s options: its counts moved by those points where the cells lie as before's,
  // counted anew otherwise. The same grid as counting `points`, either way.
  static DensityGrid updated(const DensityGrid& before, const PointTiles& points, const PointList& removed,
                             const PointList& added, const Bounds& bounds);

  // Spacing (m) at (x, y); where even the coarsest cell is nearly empty, that cell's.
  float spacing_at(double x, double y) const;
  // The smallest spacing of any cell holding enough points to be trusted (or the base level's).
  float min_spacing() const;
  // The median over the points of the spacing in their cells: whatever the points' order.
  float median_spacing() const;
  // The share of occupied base cells (the map's area) whose spacing exceeds s.
  double sparse_fraction(float s) const;

  // The base level cell by cell: cell (i, j) covers [x0 + i cell, x0 + (i+1) cell) x ...
  struct BaseCells {
    float x0 = 0, y0 = 0, cell = 0;
    int nx = 0, ny = 0;
    std::vector<float> spacing;     // what spacing_at gives inside the cell
    std::vector<uint8_t> occupied;  // whether a point was counted in it
    // The cells (x0, y0, x1, y1) whose spacing differs from `before`'s there, or that `before`
    // does not have: where an edit changed the spacing points see (the grids' same_cells holds).
    std::vector<Eigen::Vector4f> changed_since(const BaseCells& before) const;
  };
  const BaseCells& base_cells() const { return base_; }

  // Whether the base cells lie where `o`'s do (origin and size), so cells can be compared.
  bool same_cells(const DensityGrid& o) const;

 private:
  friend struct MapFile;
  struct Level {
    float cell = 0;
    int nx = 0, ny = 0;
    std::vector<uint32_t> count;
  };
  // The levels' cells for n points over `bounds`, none counted yet.
  DensityGrid(const Bounds& bounds, std::size_t n, float base_cell, int min_count);
  // Counts p in its base cell; then sum_levels() fills the coarse ones. Or moves every level's
  // count of p's cells by delta.
  std::pair<int, int> base_cell_of(const Point& p) const;
  void count_base(const Point& p);
  void sum_levels();
  void move_counts(const Point& p, int delta);
  void summarize(std::size_t n);  // the occupied cells' spacings and the median over n points
  std::vector<Level> levels_;
  BaseCells base_;
  // The occupied base cells' spacings, distinct and ascending, with how many cells have each
  // or less (the map's area at or below it).
  std::vector<float> spacing_steps_;
  std::vector<uint32_t> cells_up_to_;
  float median_ = 0;
  float x0_ = 0, y0_ = 0;
  float base_cell_ = 0.5f;
  int min_count_ = 16;
};

}  // namespace muons
