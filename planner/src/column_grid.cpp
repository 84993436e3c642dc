#include "muons/column_grid.hpp"

#include <tbb/parallel_for.h>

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
  const std::size_t ncol = lattice_.columns();
  std::vector<uint32_t> col(points.size());
  start_.assign(ncol + 1, 0);
  for (std::size_t k = 0; k < points.size(); ++k) {
    col[k] = static_cast<uint32_t>(static_cast<std::size_t>(lattice_.j(points[k].y())) * lattice_.nx + lattice_.i(points[k].x()));
    ++start_[col[k] + 1];
  }
  for (std::size_t c = 0; c < ncol; ++c) start_[c + 1] += start_[c];
  std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
  auto sorted = std::make_shared<PointList>(points.size());
  PointList& out = *sorted;
  for (std::size_t k = 0; k < points.size(); ++k) out[fill[col[k]]++] = points[k];
  for (std::size_t c = 0; c < ncol; ++c) {
    if (start_[c + 1] - start_[c] > 1)
      std::sort(out.begin() + start_[c], out.begin() + start_[c + 1], below);
  }
  begin_.assign(start_.begin(), start_.end() - 1);
  size_ = index_end_ = out.size();
  bounds_ = bounds_of(out);
  runs_ = {Run{0, static_cast<uint32_t>(size_), bounds_}};
  points_ = out.data();
  list_ = std::move(sorted);
  count_occupied();
}

std::vector<ColumnGrid::Run> ColumnGrid::tile_runs(const std::vector<uint32_t>& start, const ColumnLattice& l) {
  if (start.size() != l.columns() + 1) throw std::invalid_argument("ColumnGrid: one start per column and one more");
  const int tx = tiles_along(l.nx), ty = tiles_along(l.ny);
  std::vector<Run> runs(static_cast<std::size_t>(tx) * ty);
  std::size_t at = 0;
  for (int tj = 0; tj < ty; ++tj)
    for (int ti = 0; ti < tx; ++ti) {
      const TileColumns tc = tile_columns(ti, tj, l);
      std::size_t n = 0;
      for (int j = tc.j0; j < tc.j1; ++j) {
        const std::size_t row = static_cast<std::size_t>(j) * l.nx;
        n += start[row + tc.i1] - start[row + tc.i0];
      }
      if (at + TileArray<Point>::capacity_for(n) > std::numeric_limits<uint32_t>::max())
        throw std::length_error("ColumnGrid: more points than 32-bit indices reach");
      Run& r = runs[static_cast<std::size_t>(tj) * tx + ti];
      r.begin = static_cast<uint32_t>(at);
      r.count = static_cast<uint32_t>(n);
      at += TileArray<Point>::capacity_for(n);
    }
  return runs;
}

std::vector<uint32_t> ColumnGrid::column_begins(const std::vector<Run>& runs, const std::vector<uint32_t>& start,
                                                const ColumnLattice& l) {
  const int tx = tiles_along(l.nx);
  std::vector<uint32_t> begin(l.columns());
  tbb::parallel_for(0, tiles_along(l.ny), [&](int tj) {
    for (int ti = 0; ti < tx; ++ti) {
      uint32_t at = runs[static_cast<std::size_t>(tj) * tx + ti].begin;
      const TileColumns tc = tile_columns(ti, tj, l);
      for (int j = tc.j0; j < tc.j1; ++j)
        for (int i = tc.i0; i < tc.i1; ++i) {
          const std::size_t c = static_cast<std::size_t>(j) * l.nx + i;
          begin[c] = at;
          at += start[c + 1] - start[c];
        }
    }
  });
  return begin;
}

ColumnGrid ColumnGrid::tiled(const ColumnGrid& g) {
  if (g.size_ == 0) return g;
  std::vector<Run> runs = tile_runs(g.start_, g.lattice_);
  std::vector<uint32_t> begin = column_begins(runs, g.start_, g.lattice_);
  auto pts = std::make_shared<TileArray<Point>>(runs.back().begin + TileArray<Point>::capacity_for(runs.back().count));
  const ColumnLattice& l = g.lattice_;
  const int tx = tiles_along(l.nx);
  tbb::parallel_for(std::size_t{0}, runs.size(), [&](std::size_t t) {
    const int ti = static_cast<int>(t % tx), tj = static_cast<int>(t / tx);
    const TileColumns tc = tile_columns(ti, tj, l);
    for (int j = tc.j0; j < tc.j1; ++j) {
      const std::size_t row = static_cast<std::size_t>(j) * l.nx;
      // Contiguous: a row of the tile at once.
      std::copy(g.points_ + g.start_[row + tc.i0], g.points_ + g.start_[row + tc.i1], pts->data() + begin[row + tc.i0]);
    }
    Run& r = runs[t];
    if (r.count) r.bounds = bounds_of(pts->data() + r.begin, r.count);
  });
  pts->seal();
  return ColumnGrid(std::move(pts), std::move(runs), std::move(begin), g.start_, l);
}

ColumnGrid::ColumnGrid(std::shared_ptr<const TileArray<Point>> points, std::vector<Run> runs, std::vector<uint32_t> begin,
                       std::vector<uint32_t> start, const ColumnLattice& lattice)
    : tiles_(std::move(points)), runs_(std::move(runs)), begin_(std::move(begin)), start_(std::move(start)), lattice_(lattice) {
  if (start_.size() != lattice_.columns() + 1 || begin_.size() != lattice_.columns() ||
      runs_.size() != static_cast<std::size_t>(tiles_along(lattice_.nx)) * tiles_along(lattice_.ny))
    throw std::invalid_argument("ColumnGrid: one start and begin per column, one run per tile");
  points_ = tiles_->data();
  index_end_ = tiles_->size();
  size_ = start_.back();
  bool any = false;
  for (const Run& r : runs_) {
    if (!r.count) continue;
    if (r.begin + std::size_t{r.count} > index_end_) throw std::invalid_argument("ColumnGrid: a run past the points");
    bounds_ = any ? Bounds{bounds_.min.cwiseMin(r.bounds.min), bounds_.max.cwiseMax(r.bounds.max)} : r.bounds;
    any = true;
  }
  count_occupied();
}

void ColumnGrid::count_occupied() {
  occupied_ = 0;
  for (std::size_t c = 0; c + 1 < start_.size(); ++c) occupied_ += start_[c + 1] > start_[c];
}

}  // namespace muons
