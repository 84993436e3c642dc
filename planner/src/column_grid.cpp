#include "muons/column_grid.hpp"

#include <algorithm>
#include <limits>

namespace muons {

ColumnGrid::ColumnGrid(PointList points, float cell_size) : cell_(cell_size) {
  if (points.empty()) return;
  Eigen::Vector3f lo = points[0], hi = points[0];
  for (const Point& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  bounds_ = {lo, hi};
  // Keep the dense column table bounded on huge sparse maps: at most 8 columns a point (64 k
  // at least), never 64 M. (A hundred points 100 km apart once made 64 M columns: a
  // fuzzer's timeout.)
  const double max_columns = std::min(64.0e6, std::max(double(1 << 16), 8.0 * static_cast<double>(points.size())));
  for (;;) {
    nx_ = static_cast<int>(std::floor((hi.x() - lo.x()) / cell_)) + 1;
    ny_ = static_cast<int>(std::floor((hi.y() - lo.y()) / cell_)) + 1;
    if (static_cast<double>(nx_) * ny_ <= max_columns) break;
    cell_ *= 2;
  }
  const std::size_t ncol = static_cast<std::size_t>(nx_) * ny_;
  std::vector<uint32_t> col(points.size());
  start_.assign(ncol + 1, 0);
  for (std::size_t k = 0; k < points.size(); ++k) {
    const int i = clamp_col(points[k].x(), lo.x(), nx_), j = clamp_col(points[k].y(), lo.y(), ny_);
    col[k] = static_cast<uint32_t>(static_cast<std::size_t>(j) * nx_ + i);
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

}  // namespace muons
