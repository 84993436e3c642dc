#include "vertex_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace muons {

VertexGrid::VertexGrid(const Bounds& b, double cell) : cell_(cell), x0_(b.min.x()), y0_(b.min.y()) {
  for (;;) {
    nx_ = static_cast<int>((b.max.x() - b.min.x()) / cell_) + 1;
    ny_ = static_cast<int>((b.max.y() - b.min.y()) / cell_) + 1;
    if (static_cast<double>(nx_) * ny_ <= 4.0e6) break;
    cell_ *= 2;
  }
  cells_.resize(static_cast<std::size_t>(nx_) * ny_);
}

int VertexGrid::col(double v, double origin, int n) const {
  // Clamped as a double first: a far sample must not overflow the int.
  const double c = std::floor((v - origin) / cell_);
  return c > 0 ? static_cast<int>(std::min(c, static_cast<double>(n - 1))) : 0;
}

void VertexGrid::insert(int id, double x, double y) {
  if (static_cast<std::size_t>(id) >= pos_.size()) pos_.resize(id + 1);
  pos_[id] = {x, y};
  cells_[static_cast<std::size_t>(col(y, y0_, ny_)) * nx_ + col(x, x0_, nx_)].push_back(id);
}

int VertexGrid::nearest(double x, double y) const {
  int best = -1;
  double best_d2 = std::numeric_limits<double>::infinity();
  const auto consider = [&](int id) {
    const double d2 = (pos_[id] - Eigen::Vector2d(x, y)).squaredNorm();
    if (d2 < best_d2 || (d2 == best_d2 && id < best)) {
      best_d2 = d2;
      best = id;
    }
  };
  if (pos_.size() < 64) {
    for (int id = 0; id < static_cast<int>(pos_.size()); ++id) consider(id);
    return best;
  }
  const int ci = col(x, x0_, nx_), cj = col(y, y0_, ny_);
  const int max_ring = std::max(nx_, ny_);
  for (int ring = 0; ring <= max_ring; ++ring) {
    for (int j = cj - ring; j <= cj + ring; ++j) {
      if (j < 0 || j >= ny_) continue;
      const bool edge_row = (j == cj - ring || j == cj + ring);
      for (int i = ci - ring; i <= ci + ring; i += (edge_row ? 1 : 2 * ring)) {
        if (i >= 0 && i < nx_)
          for (int id : cells_[static_cast<std::size_t>(j) * nx_ + i]) consider(id);
        if (ring == 0) break;
      }
    }
    // Anything outside this ring is at least ring * cell away.
    if (best >= 0 && std::sqrt(best_d2) <= ring * cell_) break;
  }
  return best;
}

void VertexGrid::within(double x, double y, double r, std::vector<int>& out) const {
  const int i0 = col(x - r, x0_, nx_), i1 = col(x + r, x0_, nx_);
  const int j0 = col(y - r, y0_, ny_), j1 = col(y + r, y0_, ny_);
  const double r2 = r * r;
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i)
      for (int id : cells_[static_cast<std::size_t>(j) * nx_ + i])
        if ((pos_[id] - Eigen::Vector2d(x, y)).squaredNorm() <= r2) out.push_back(id);
}

}  // namespace muons
