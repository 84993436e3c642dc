#include "muons/density_grid.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <unordered_map>

namespace muons {

DensityGrid::DensityGrid(const Bounds& b, std::size_t n, float base_cell, int min_count)
    : x0_(b.min.x()), y0_(b.min.y()), base_cell_(base_cell), min_count_(min_count) {
  const float w = b.max.x() - b.min.x(), h = b.max.y() - b.min.y();
  // Coarsen until one cell covers the map. The base grid holds at most 16 cells a point (64 k
  // at least, 16 M at most): a few points over a huge extent get coarse cells, not gigabytes.
  const float max_cells = std::min(16.0e6f, std::max(float(1 << 16), 16.0f * static_cast<float>(n)));
  float cell = base_cell;
  while ((w / cell + 1) * (h / cell + 1) > max_cells) cell *= 2;
  for (;; cell *= 2) {
    Level l;
    l.cell = cell;
    l.nx = static_cast<int>(w / cell) + 1;
    l.ny = static_cast<int>(h / cell) + 1;
    l.count.assign(static_cast<std::size_t>(l.nx) * l.ny, 0);
    levels_.push_back(std::move(l));
    if (cell >= std::max(w, h)) break;
  }
}

DensityGrid::DensityGrid(const PointList& points, const Bounds& b, float base_cell, int min_count)
    : DensityGrid(b, points.size(), base_cell, min_count) {
  for (const Point& p : points) count_base(p);
  sum_levels();
  summarize(points.size());
}

DensityGrid::DensityGrid(const PointTiles& points, const Bounds& b, float base_cell, int min_count)
    : DensityGrid(b, points.size(), base_cell, min_count) {
  for (const PointTiles::Tile& t : points.tiles())
    for (const Point& p : *t.points) count_base(p);
  sum_levels();
  summarize(points.size());
}

DensityGrid DensityGrid::updated(const DensityGrid& before, const PointTiles& points, const PointList& removed,
                                 const PointList& added, const Bounds& b) {
  DensityGrid g(b, points.size(), before.base_cell_, before.min_count_);
  const bool same = g.x0_ == before.x0_ && g.y0_ == before.y0_ && g.levels_.size() == before.levels_.size() &&
                    std::equal(g.levels_.begin(), g.levels_.end(), before.levels_.begin(), [](const Level& a, const Level& o) {
                      return a.cell == o.cell && a.nx == o.nx && a.ny == o.ny;
                    });
  if (!same) return DensityGrid(points, b, before.base_cell_, before.min_count_);
  g.levels_ = before.levels_;
  for (const Point& p : removed) g.move_counts(p, -1);
  for (const Point& p : added) g.move_counts(p, +1);
  g.summarize(points.size());
  return g;
}

std::pair<int, int> DensityGrid::base_cell_of(const Point& p) const {
  const Level& base = levels_.front();
  return {std::min(base.nx - 1, static_cast<int>((p.x() - x0_) / base.cell)),
          std::min(base.ny - 1, static_cast<int>((p.y() - y0_) / base.cell))};
}

void DensityGrid::count_base(const Point& p) {
  Level& base = levels_.front();
  const auto [i, j] = base_cell_of(p);
  ++base.count[static_cast<std::size_t>(j) * base.nx + i];
}

void DensityGrid::sum_levels() {
  for (std::size_t k = 1; k < levels_.size(); ++k) {  // each coarse cell sums its 2 x 2 fine ones
    const Level& fine = levels_[k - 1];
    Level& coarse = levels_[k];
    for (int j = 0; j < fine.ny; ++j)
      for (int i = 0; i < fine.nx; ++i)
        coarse.count[static_cast<std::size_t>(std::min(j / 2, coarse.ny - 1)) * coarse.nx + std::min(i / 2, coarse.nx - 1)] +=
            fine.count[static_cast<std::size_t>(j) * fine.nx + i];
  }
}

void DensityGrid::move_counts(const Point& p, int delta) {
  // The cells count_base and sum_levels put p in: its base cell, then each one's coarse cell.
  auto [i, j] = base_cell_of(p);
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    Level& l = levels_[k];
    if (k > 0) i = std::min(i / 2, l.nx - 1), j = std::min(j / 2, l.ny - 1);
    l.count[static_cast<std::size_t>(j) * l.nx + i] += static_cast<uint32_t>(delta);
  }
}

void DensityGrid::summarize(std::size_t n) {
  // The base cells' spacings, kept (an update compares them with the version before's), and
  // the occupied ones' spacings as distinct steps with their cells and points: sparse_fraction
  // is asked by every TerrainAssessor (every plan), so it must not walk the grid, and the same
  // steps weighted by their points give the median over the points. Spacings take few
  // distinct values (a level's cell over the root of a count), so the steps are few.
  const Level& l0 = levels_.front();
  base_.x0 = x0_, base_.y0 = y0_, base_.cell = l0.cell, base_.nx = l0.nx, base_.ny = l0.ny;
  base_.spacing.resize(l0.count.size());
  base_.occupied.resize(l0.count.size());
  struct Step {
    float spacing;
    uint32_t cells;
    std::size_t points;
    bool operator<(const Step& o) const { return spacing < o.spacing; }
  };
  std::vector<Step> sorted;
  std::unordered_map<float, uint32_t> step_of;  // spacing -> its step in `sorted`
  // A direct-mapped cache in front of step_of: a map has hundreds of distinct spacings and
  // hundreds of thousands of cells (NaN keys: empty slots, equal to nothing).
  std::array<std::pair<float, uint32_t>, 1024> recent;
  recent.fill({std::numeric_limits<float>::quiet_NaN(), 0});
  for (int j = 0; j < l0.ny; ++j)
    for (int i = 0; i < l0.nx; ++i) {
      const std::size_t c = static_cast<std::size_t>(j) * l0.nx + i;
      const float s = spacing_at(x0_ + (i + 0.5) * l0.cell, y0_ + (j + 0.5) * l0.cell);
      base_.spacing[c] = s;
      base_.occupied[c] = l0.count[c] > 0;
      if (!l0.count[c]) continue;
      uint32_t bits;
      std::memcpy(&bits, &s, sizeof bits);
      auto& slot = recent[(bits * 2654435761u) >> 22];
      if (!(slot.first == s)) {
        const auto [it, fresh] = step_of.try_emplace(s, static_cast<uint32_t>(sorted.size()));
        if (fresh) sorted.push_back({s, 0, 0});
        slot = {s, it->second};
      }
      Step& step = sorted[slot.second];
      ++step.cells;
      step.points += l0.count[c];
    }
  std::sort(sorted.begin(), sorted.end());
  spacing_steps_.clear();
  cells_up_to_.clear();
  const std::size_t half = n / 2;
  std::size_t below = 0;
  uint32_t cells = 0;
  for (const Step& step : sorted) {
    spacing_steps_.push_back(step.spacing);
    cells_up_to_.push_back(cells += step.cells);
    if (below <= half && below + step.points > half) median_ = step.spacing;  // holds the point half-way up
    below += step.points;
  }
}

float DensityGrid::median_spacing() const { return median_; }

float DensityGrid::min_spacing() const {
  if (levels_.empty()) return 0;
  const Level& base = levels_.front();
  const uint32_t most = *std::max_element(base.count.begin(), base.count.end());
  return base.cell / std::sqrt(static_cast<float>(std::max<uint32_t>(most, 1)));
}

double DensityGrid::sparse_fraction(float s) const {
  if (spacing_steps_.empty()) return 1;
  const auto denser = std::upper_bound(spacing_steps_.begin(), spacing_steps_.end(), s) - spacing_steps_.begin();
  const uint32_t all = cells_up_to_.back(), at_most = denser ? cells_up_to_[denser - 1] : 0;
  return static_cast<double>(all - at_most) / all;
}

bool DensityGrid::same_cells(const DensityGrid& o) const {
  return !levels_.empty() && !o.levels_.empty() && x0_ == o.x0_ && y0_ == o.y0_ &&
         levels_.front().cell == o.levels_.front().cell && min_count_ == o.min_count_;
}

std::vector<Eigen::Vector4f> DensityGrid::BaseCells::changed_since(const BaseCells& old) const {
  std::vector<Eigen::Vector4f> out;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      if (i < old.nx && j < old.ny &&
          spacing[static_cast<std::size_t>(j) * nx + i] == old.spacing[static_cast<std::size_t>(j) * old.nx + i])
        continue;
      out.emplace_back(x0 + i * cell, y0 + j * cell, x0 + (i + 1) * cell, y0 + (j + 1) * cell);
    }
  return out;
}

float DensityGrid::spacing_at(double x, double y) const {
  if (levels_.empty()) return 0;
  uint32_t n = 0;
  float cell = 0;
  for (const Level& l : levels_) {
    const int i = std::clamp(static_cast<int>((x - x0_) / l.cell), 0, l.nx - 1);
    const int j = std::clamp(static_cast<int>((y - y0_) / l.cell), 0, l.ny - 1);
    n = l.count[static_cast<std::size_t>(j) * l.nx + i];
    cell = l.cell;
    if (n >= static_cast<uint32_t>(min_count_)) break;
  }
  return cell / std::sqrt(static_cast<float>(std::max<uint32_t>(n, 1)));
}

}  // namespace muons
