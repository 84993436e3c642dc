#include "muons/column_grid.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "muons/random.hpp"

namespace muons {
namespace {

// Points over several tiles, edge tiles partial, with ties in z inside columns.
PointList scattered(std::size_t n, uint64_t seed) {
  Rng rng(seed);
  PointList pts;
  for (std::size_t k = 0; k < n; ++k) {
    const float z = static_cast<float>(std::round(rng.uniform(0, 2) * 20) / 20);  // 5 cm steps: ties
    pts.emplace_back(static_cast<float>(rng.uniform(-40, 45)), static_cast<float>(rng.uniform(-5, 70)), z);
  }
  return pts;
}

std::vector<Point> visited_in_box(const ColumnGrid& g, float x0, float y0, float x1, float y1, float z0, float z1) {
  std::vector<Point> out;
  g.for_each_in_box(x0, y0, x1, y1, z0, z1, [&](uint32_t k) { out.push_back(g.points()[k]); });
  return out;
}

TEST(ColumnGrid, AWindowOfTheLatticeHasItsColumnsToTheLastBit) {
  // Points on the columns' sides, where (v - x0) / cell and a window's own origin would round
  // apart: a window of the lattice puts each in the larger lattice's column.
  const ColumnGrid whole(scattered(20000, 5), 0.25f);
  const ColumnLattice& l = whole.lattice();
  const ColumnLattice w = l.window(37, 41, 190, 222);
  ASSERT_EQ(w.nx, 153);
  ASSERT_EQ(w.ny, 181);
  PointList inside;
  Rng rng(6);
  for (int k = 0; k < 20000; ++k) {
    const int i = 37 + static_cast<int>(rng.index(153)), j = 41 + static_cast<int>(rng.index(181));
    const float x = l.x0 + static_cast<float>(i) * l.cell, y = l.y0 + static_cast<float>(j) * l.cell;  // on a side
    inside.emplace_back(k % 2 ? x : std::nextafter(x, 1e9f), k % 3 ? y : std::nextafter(y, -1e9f), 0.0f);
  }
  for (const Point& p : inside) {
    ASSERT_EQ(w.i(p.x()), l.i(p.x()) - 37);
    ASSERT_EQ(w.j(p.y()), l.j(p.y()) - 41);
  }
  // A grid on the window answers as a grid of the same points on the whole lattice.
  const ColumnGrid small(inside, w), big(inside, l);
  for (int k = 0; k < 300; ++k) {
    const Point& p = inside[rng.index(inside.size())];
    const auto a = visited_in_box(small, p.x() - 0.4f, p.y() - 0.4f, p.x() + 0.4f, p.y() + 0.4f, -1, 1);
    const auto b = visited_in_box(big, p.x() - 0.4f, p.y() - 0.4f, p.x() + 0.4f, p.y() + 0.4f, -1, 1);
    ASSERT_TRUE(a == b);
    ASSERT_EQ(small.has_neighbours(p, 0.3f, 3), big.has_neighbours(p, 0.3f, 3));
  }
  EXPECT_EQ(small.column_count(), w.columns());
}

TEST(ColumnGrid, TheTiledLayoutAnswersEveryQueryAsTheContiguousOneInTheSameOrder) {
  const ColumnGrid flat(scattered(60000, 3), 0.25f);
  const ColumnGrid tiled = ColumnGrid::tiled(flat);
  ASSERT_GT(flat.lattice().nx, 2 * ColumnGrid::kTileColumns);  // three tiles across, the last partial
  ASSERT_EQ(tiled.runs().size(), 9u);
  EXPECT_EQ(tiled.size(), flat.size());
  EXPECT_GT(tiled.index_end(), tiled.size());  // runs start on pages: gaps between them
  for (const ColumnGrid::Run& r : tiled.runs()) EXPECT_EQ(r.begin % TileArray<Point>::kAlign, 0u);
  EXPECT_EQ(tiled.bounds().min, flat.bounds().min);
  EXPECT_EQ(tiled.bounds().max, flat.bounds().max);
  EXPECT_EQ(tiled.occupied_columns(), flat.occupied_columns());

  std::vector<Point> a, b;
  flat.for_each_point([&](uint32_t k) { a.push_back(flat.points()[k]); });
  tiled.for_each_point([&](uint32_t k) { b.push_back(tiled.points()[k]); });
  EXPECT_EQ(a, b);
  ASSERT_EQ(a.size(), flat.size());

  Rng rng(9);
  for (int q = 0; q < 400; ++q) {
    const float x = static_cast<float>(rng.uniform(-45, 50)), y = static_cast<float>(rng.uniform(-10, 75));
    const float w = static_cast<float>(rng.uniform(0.1, 6)), z = static_cast<float>(rng.uniform(-0.5, 2.5));
    ASSERT_EQ(visited_in_box(flat, x, y, x + w, y + w, z, z + 0.7f), visited_in_box(tiled, x, y, x + w, y + w, z, z + 0.7f));
    ASSERT_EQ(flat.count_in_columns(x, y, x + w, y + w), tiled.count_in_columns(x, y, x + w, y + w));
    const Point c(x, y, z);
    ASSERT_EQ(flat.has_neighbours(c, 0.3f, 3), tiled.has_neighbours(c, 0.3f, 3));
  }
}

}  // namespace
}  // namespace muons
