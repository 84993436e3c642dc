#include "muons/density_grid.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "muons/random.hpp"

namespace muons {
namespace {

// A dense scan beside a sparse one: the median lies in neither's middle by accident.
PointList two_densities(uint64_t seed) {
  Rng rng(seed);
  PointList pts;
  for (int k = 0; k < 20000; ++k)
    pts.emplace_back(static_cast<float>(rng.uniform(0, 10)), static_cast<float>(rng.uniform(0, 10)), 0.0f);
  for (int k = 0; k < 30000; ++k)
    pts.emplace_back(static_cast<float>(rng.uniform(10, 60)), static_cast<float>(rng.uniform(0, 30)), 1.0f);
  return pts;
}

TEST(DensityGrid, TheMedianSpacingIsOverEveryPointInAnyOrder) {
  PointList pts = two_densities(4);
  const DensityGrid grid(pts, bounds_of(pts));
  std::vector<float> each;
  for (const Point& p : pts) each.push_back(grid.spacing_at(p.x(), p.y()));
  std::nth_element(each.begin(), each.begin() + each.size() / 2, each.end());
  EXPECT_EQ(grid.median_spacing(), each[each.size() / 2]);
  // 20,000 points 0.07 m apart, 30,000 points 0.22 m apart: the median is the sparse part's.
  EXPECT_GT(grid.median_spacing(), 0.15f);
  Rng rng(8);
  for (std::size_t k = pts.size() - 1; k > 0; --k) std::swap(pts[k], pts[rng.index(k + 1)]);
  EXPECT_EQ(DensityGrid(pts, bounds_of(pts)).median_spacing(), grid.median_spacing());
}

}  // namespace
}  // namespace muons
