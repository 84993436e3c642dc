#include "muons/point_tiles.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_map>

#include "muons/error.hpp"

namespace muons {

std::pair<int, int> PointTiles::tile_of(const Point& p) {
  // Clamped so that a far point (refused later, as its map's extent) still has a square.
  const auto index = [](float v) { return static_cast<int>(std::clamp(std::floor(double(v) / kSize), -1e9, 1e9)); };
  return {index(p.x()), index(p.y())};
}

PointTiles::Tile PointTiles::make_tile(int i, int j, std::shared_ptr<const PointList> points) {
  Tile t;
  t.i = i, t.j = j;
  const PointList& pts = *points;
  t.bounds = bounds_of(pts);
  const Eigen::Vector2d c = t.corner();
  for (const Point& p : pts) {
    const Eigen::Vector2d d = p.head<2>().cast<double>() - c;
    t.sum += d;
    t.squares.noalias() += d * d.transpose();
  }
  t.points = std::move(points);
  return t;
}

PointTiles::PointTiles(const PointList& points) {
  std::unordered_map<int64_t, std::size_t> slot;
  std::vector<std::pair<std::pair<int, int>, PointList>> lists;
  int64_t last = 0;
  std::size_t last_slot = SIZE_MAX;
  for (std::size_t k = 0; k < points.size(); ++k) {
    const Point& p = points[k];
    if (!p.allFinite()) throw InputError("points", "point " + std::to_string(k) + " is not finite");
    const auto [i, j] = tile_of(p);
    const int64_t key = (static_cast<int64_t>(j) << 32) | static_cast<uint32_t>(i);
    if (key != last || last_slot == SIZE_MAX) {  // scans come in runs of nearby points
      auto [it, fresh] = slot.try_emplace(key, lists.size());
      if (fresh) lists.push_back({{i, j}, {}});
      last = key;
      last_slot = it->second;
    }
    lists[last_slot].second.push_back(p);
  }
  std::sort(lists.begin(), lists.end(), [](const auto& a, const auto& b) {
    return std::make_pair(a.first.second, a.first.first) < std::make_pair(b.first.second, b.first.first);
  });
  tiles_.resize(lists.size());
  tbb::parallel_for(std::size_t{0}, lists.size(), [&](std::size_t n) {
    auto& [ij, pts] = lists[n];
    tiles_[n] = make_tile(ij.first, ij.second, std::make_shared<const PointList>(std::move(pts)));
  });
  size_ = points.size();
}

PointTiles::PointTiles(std::vector<Tile> tiles) : tiles_(std::move(tiles)) {
  for (const Tile& t : tiles_) size_ += t.points->size();
}

Bounds PointTiles::bounds() const {
  if (tiles_.empty()) return {};
  Bounds b = tiles_.front().bounds;
  for (const Tile& t : tiles_) b = {b.min.cwiseMin(t.bounds.min), b.max.cwiseMax(t.bounds.max)};
  return b;
}

PointList PointTiles::flatten() const {
  PointList out;
  out.reserve(size_);
  for (const Tile& t : tiles_) out.insert(out.end(), t.points->begin(), t.points->end());
  return out;
}

}  // namespace muons
