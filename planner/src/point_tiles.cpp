#include "muons/point_tiles.hpp"

#include <sys/mman.h>
#include <unistd.h>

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

PointTiles::PointTiles(const PointList& points) { fill(points, false); }

PointTiles::PointTiles(PointList&& points) {
  fill(points, true);
  points = PointList();
}

void PointTiles::fill(const PointList& points, bool release) {
  // Counted first, then filled: each square's list is exactly its points (a site's squares
  // hold a gigabyte; grown by doubling they would hold more, and copy it).
  std::unordered_map<int64_t, std::size_t> slot;
  std::vector<std::pair<std::pair<int, int>, std::size_t>> counts;
  auto square_of = [&, last = int64_t{0}, last_slot = SIZE_MAX](const Point& p) mutable {
    const auto [i, j] = tile_of(p);
    const int64_t key = (static_cast<int64_t>(j) << 32) | static_cast<uint32_t>(i);
    if (key != last || last_slot == SIZE_MAX) {  // scans come in runs of nearby points
      auto [it, fresh] = slot.try_emplace(key, counts.size());
      if (fresh) counts.push_back({{i, j}, 0});
      last = key;
      last_slot = it->second;
    }
    return last_slot;
  };
  for (std::size_t k = 0; k < points.size(); ++k) {
    const Point& p = points[k];
    if (!p.allFinite()) throw InputError("points", "point " + std::to_string(k) + " is not finite");
    ++counts[square_of(p)].second;
  }
  std::vector<PointList> lists(counts.size());
  for (std::size_t n = 0; n < counts.size(); ++n) lists[n].reserve(counts[n].second);
  // A list given away is let go of as it is copied: its pages leave memory a piece at a time
  // (whole pages inside it only), so that a site's points are not held twice.
  constexpr std::size_t kPiece = 1 << 20;
  const auto page = static_cast<std::uintptr_t>(sysconf(_SC_PAGESIZE));
  for (std::size_t k = 0; k < points.size(); ++k) {
    lists[square_of(points[k])].push_back(points[k]);
    if (release && (k + 1) % kPiece == 0) {
      const auto b = (reinterpret_cast<std::uintptr_t>(points.data() + (k + 1 - kPiece)) + page - 1) / page * page;
      const auto e = reinterpret_cast<std::uintptr_t>(points.data() + k + 1) / page * page;
      if (e > b) madvise(reinterpret_cast<void*>(b), e - b, MADV_DONTNEED);
    }
  }
  std::vector<std::size_t> order(counts.size());
  for (std::size_t n = 0; n < order.size(); ++n) order[n] = n;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::make_pair(counts[a].first.second, counts[a].first.first) < std::make_pair(counts[b].first.second, counts[b].first.first);
  });
  tiles_.resize(lists.size());
  tbb::parallel_for(std::size_t{0}, order.size(), [&](std::size_t n) {
    const auto [i, j] = counts[order[n]].first;
    tiles_[n] = make_tile(i, j, std::make_shared<const PointList>(std::move(lists[order[n]])));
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
