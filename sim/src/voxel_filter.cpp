#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>

#include "muons/error.hpp"
#include "virtual_lidar.hpp"

namespace muons::sim {

// As PCL's VoxelGrid (the centroid of each occupied voxel), but with a fixed order of every
// sum: voxels are sorted by their index and each centroid is summed in double in input
// order, so the map depends on nothing but the points (not on threads or the sort's ties).
PointList voxel_filter(const PointList& points, double voxel) {
  if (!(voxel > 0)) throw InputError("voxel", "must be > 0");
  if (points.empty()) return {};
  double lo[3] = {points[0].x(), points[0].y(), points[0].z()};
  for (const Point& p : points)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], static_cast<double>(p[a]));
  // 21 bits per axis: voxels of 0.1 m span 200 km.
  constexpr uint64_t kAxis = (1u << 21) - 1;
  const auto key = [&](const Point& p) {
    uint64_t k = 0;
    for (int a = 0; a < 3; ++a) {
      const double cell = std::floor((p[a] - lo[a]) / voxel);
      if (!(cell >= 0 && cell <= static_cast<double>(kAxis)))
        throw InputError("voxel", "the points span more than 2^21 voxels along an axis");
      k = (k << 21) | static_cast<uint64_t>(cell);
    }
    return k;
  };
  std::vector<std::pair<uint64_t, uint32_t>> order(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) order[i] = {key(points[i]), static_cast<uint32_t>(i)};
  std::sort(order.begin(), order.end());  // (voxel, input index): a total order
  PointList out;
  for (std::size_t b = 0; b < order.size();) {
    std::size_t e = b;
    double s[3] = {0, 0, 0};
    for (; e < order.size() && order[e].first == order[b].first; ++e)
      for (int a = 0; a < 3; ++a) s[a] += points[order[e].second][a];
    const double n = static_cast<double>(e - b);
    out.emplace_back(static_cast<float>(s[0] / n), static_cast<float>(s[1] / n), static_cast<float>(s[2] / n));
    b = e;
  }
  return out;
}

}  // namespace muons::sim
