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

void expect_same_grid(const DensityGrid& got, const DensityGrid& want, const Bounds& b) {
  EXPECT_EQ(got.median_spacing(), want.median_spacing());
  EXPECT_EQ(got.min_spacing(), want.min_spacing());
  for (float s : {0.05f, 0.1f, 0.2f, 0.3f, 1.0f}) EXPECT_EQ(got.sparse_fraction(s), want.sparse_fraction(s)) << s;
  EXPECT_TRUE(got.base_cells().spacing == want.base_cells().spacing);
  EXPECT_TRUE(got.base_cells().occupied == want.base_cells().occupied);
  int differ = 0;
  for (float y = b.min.y() - 1; y < b.max.y() + 1; y += 0.37f)
    for (float x = b.min.x() - 1; x < b.max.x() + 1; x += 0.37f) differ += got.spacing_at(x, y) != want.spacing_at(x, y);
  EXPECT_EQ(differ, 0);
}

TEST(DensityGrid, CountsMovedByAnEditAreTheCountsOfTheEditedPoints) {
  const PointList pts = two_densities(4);
  const DensityGrid before(pts, bounds_of(pts));
  // Remove every third point of the dense part, add a patch inside the map's bounds.
  PointList kept, removed, added;
  for (std::size_t k = 0; k < pts.size(); ++k) (k % 3 == 0 && pts[k].x() < 10 ? removed : kept).push_back(pts[k]);
  Rng rng(5);
  for (int k = 0; k < 5000; ++k)
    added.emplace_back(static_cast<float>(rng.uniform(30, 34)), static_cast<float>(rng.uniform(20, 24)), 1.0f);
  kept.insert(kept.end(), added.begin(), added.end());
  const Bounds b = bounds_of(kept);
  const DensityGrid moved = DensityGrid::updated(before, PointTiles(kept), removed, added, b);
  EXPECT_TRUE(moved.same_cells(before));
  expect_same_grid(moved, DensityGrid(kept, b), b);
  // Points past the map's far side: the cells' extent changes, so they are counted anew.
  PointList grown = kept, far{Point(75, 40, 0)};
  grown.push_back(far[0]);
  const Bounds gb = bounds_of(grown);
  expect_same_grid(DensityGrid::updated(moved, PointTiles(grown), {}, far, gb), DensityGrid(grown, gb), gb);
}

}  // namespace
}  // namespace muons
