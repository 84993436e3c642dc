#include "muons/column_grid.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace muons {

ColumnGrid::ColumnGrid(PointList points, float cell_size) {
  lattice_.cell = cell_size;
  if (points.empty()) return;
  const ColumnLattice l = lattice_for(bounds_of(points), cell_size, points.size());
  *this = ColumnGrid(std::move(points), l);
}

ColumnLattice ColumnGrid::lattice_for(const Bounds& b, float cell_size, std::size_t n) {
  // Keep the dense column table bounded on huge sparse maps: at most 8 columns a point (64 k
  // at least), never 64 M. (A hundred points 100 km apart once made 64 M columns: a
  // fuzzer's timeout.)
  const double max_columns = std::min(64.0e6, std::max(double(1 << 16), 8.0 * static_cast<double>(n)));
  ColumnLattice l{b.min.x(), b.min.y(), cell_size, 0, 0};
  for (;;) {
    l.nx = static_cast<int>(std::floor((b.max.x() - b.min.x()) / l.cell)) + 1;
    l.ny = static_cast<int>(std::floor((b.max.y() - b.min.y()) / l.cell)) + 1;
    if (static_cast<double>(l.nx) * l.ny <= max_columns) break;
    l.cell *= 2;
  }
  return l;
}

ColumnGrid::ColumnGrid(PointList points, const ColumnLattice& lattice) : lattice_(lattice) {
  if (points.empty()) return;
  bounds_ = bounds_of(points);
  const std::size_t ncol = lattice_.columns();
  std::vector<uint32_t> col(points.size());
  start_.assign(ncol + 1, 0);
  for (std::size_t k = 0; k < points.size(); ++k) {
    col[k] = static_cast<uint32_t>(static_cast<std::size_t>(lattice_.j(points[k].y())) * lattice_.nx + lattice_.i(points[k].x()));
    ++start_[col[k] + 1];
  }
  for (std::size_t c = 0; c < ncol; ++c) {
    if (start_[c + 1] > 0) ++occupied_;
    start_[c + 1] += start_[c];
  }
  std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
  points_.resize(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) points_[fill[col[k]]++] = points[k];
  for (std::size_t c = 0; c < ncol; ++c) {
    if (start_[c + 1] - start_[c] > 1)
      std::sort(points_.begin() + start_[c], points_.begin() + start_[c + 1],
                [](const Point& a, const Point& b) { return a.z() < b.z(); });
  }
}

ColumnGrid::ColumnGrid(PointList points, std::vector<uint32_t> start, const ColumnLattice& lattice)
    : points_(std::move(points)), start_(std::move(start)), lattice_(lattice) {
  if (start_.size() != lattice_.columns() + 1 || start_.back() != points_.size())
    throw std::invalid_argument("ColumnGrid: one start per column, the last one the number of points");
  if (points_.empty()) return;
  bounds_ = bounds_of(points_);
  for (std::size_t c = 0; c + 1 < start_.size(); ++c) occupied_ += start_[c + 1] > start_[c];
}

}  // namespace muons
