#pragma once
// The raw points a map is built from, held in squares of kSize m: an edit copies only the
// squares it can reach and shares the others with the version before (copy on write), and
// what an update asks of all the points (their count, bounds and xy moments) is summed over
// the squares, not counted again. TerrainMap's build depends on the points, not their order,
// so the squares' order is as good as the upload's.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "muons/geometry.hpp"

namespace muons {

class PointTiles {
 public:
  static constexpr float kSize = 32;  // m, in the map's local coordinates

  // One square: [i kSize, (i + 1) kSize) x [j kSize, (j + 1) kSize), never empty.
  struct Tile {
    int i = 0, j = 0;
    std::shared_ptr<const PointList> points;
    Bounds bounds;
    // xy moments about the square's corner: for the check that the map has area.
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    Eigen::Matrix2d squares = Eigen::Matrix2d::Zero();
    Eigen::Vector2d corner() const { return {double(i) * kSize, double(j) * kSize}; }
  };

  PointTiles() = default;
  // Throws InputError("points", ...) on a point that is not finite.
  explicit PointTiles(const PointList& points);
  // The same, letting go of `points` as they are copied (left empty): a site's points are never
  // in memory twice.
  explicit PointTiles(PointList&& points);
  // Squares already made (sorted by j, then i; none empty), as an edit gives them.
  explicit PointTiles(std::vector<Tile> tiles);
  // The square a point falls in.
  static std::pair<int, int> tile_of(const Point& p);
  // A square of `points` (not empty) with its bounds and moments.
  static Tile make_tile(int i, int j, std::shared_ptr<const PointList> points);

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  const std::vector<Tile>& tiles() const { return tiles_; }
  Bounds bounds() const;  // of all points (zero when there are none)
  // All points, square after square.
  PointList flatten() const;

 private:
  void fill(const PointList& points, bool release);
  std::vector<Tile> tiles_;
  std::size_t size_ = 0;
};

}  // namespace muons
