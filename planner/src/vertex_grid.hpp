#pragma once
// Nearest-vertex and radius queries for the planner's trees: a dense 2D bucket grid over
// the map, searched ring by ring (small trees are scanned directly).
#include <Eigen/Core>
#include <vector>

#include "muons/geometry.hpp"

namespace muons {

class VertexGrid {
 public:
  VertexGrid(const Bounds& bounds, double cell);
  void insert(int id, double x, double y);
  // Index of the vertex nearest to (x, y) in the xy plane; -1 when empty.
  int nearest(double x, double y) const;
  // Ids of vertices within xy distance r of (x, y), appended to out.
  void within(double x, double y, double r, std::vector<int>& out) const;
  std::size_t size() const { return pos_.size(); }

 private:
  int col(double v, double origin, int n) const;
  double cell_;
  double x0_, y0_;
  int nx_, ny_;
  std::vector<std::vector<int>> cells_;
  std::vector<Eigen::Vector2d> pos_;  // by id (ids are dense: 0, 1, 2, ...)
};

}  // namespace muons
