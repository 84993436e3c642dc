#pragma once
// Basic geometric types shared across the planner.
#include <Eigen/Core>
#include <cmath>
#include <vector>

namespace muons {

using Point = Eigen::Vector3f;  // map points are stored in float32, as sensors deliver them
using PointList = std::vector<Point, Eigen::aligned_allocator<Point>>;

// A vehicle pose on the terrain. Angles follow ROS REP-103: x forward, y left, z up;
// yaw about z, then pitch about the new y, then roll about the new x. Positive pitch is
// nose down (descending), positive roll is left side up.
struct Pose {
  double x = 0, y = 0, z = 0;
  double roll = 0, pitch = 0, yaw = 0;
};

struct Bounds {
  Eigen::Vector3f min{0, 0, 0};
  Eigen::Vector3f max{0, 0, 0};
  bool contains_xy(double x, double y) const {
    return x >= min.x() && x <= max.x() && y >= min.y() && y <= max.y();
  }
  // Whether the xy box (x0, y0, x1, y1) meets these bounds (touching counts).
  bool overlaps_xy(const Eigen::Vector4d& box) const {
    return max.x() >= box[0] && min.x() <= box[2] && max.y() >= box[1] && min.y() <= box[3];
  }
};

// The bounds of n > 0 points.
inline Bounds bounds_of(const Point* points, std::size_t n) {
  Bounds b{points[0], points[0]};
  for (std::size_t k = 1; k < n; ++k) {
    b.min = b.min.cwiseMin(points[k]);
    b.max = b.max.cwiseMax(points[k]);
  }
  return b;
}
inline Bounds bounds_of(const PointList& points) { return bounds_of(points.data(), points.size()); }

// Bounds in the map file's own coordinates (which may be projected, e.g. UTM: doubles).
struct WorldBounds {
  Eigen::Vector3d min{0, 0, 0};
  Eigen::Vector3d max{0, 0, 0};
};

inline double wrap_angle(double a) { return std::remainder(a, 2.0 * M_PI); }

}  // namespace muons
