#pragma once
// Two maps the same, bit for bit: points, normals, roughness, stats, bounds, and casts and
// spacing at random places on and around them.
#include <gtest/gtest.h>

#include <cstring>

#include "muons/random.hpp"
#include "muons/terrain_map.hpp"

namespace muons::test {

inline bool same_bits(const void* a, const void* b, std::size_t n) { return std::memcmp(a, b, n) == 0; }

inline void expect_same_map(const TerrainMap& got, const TerrainMap& want) {
  ASSERT_EQ(got.points().size(), want.points().size());
  EXPECT_TRUE(same_bits(got.points().data(), want.points().data(), want.points().size() * sizeof(Point))) << "points";
  EXPECT_TRUE(same_bits(got.normals().data(), want.normals().data(), want.normals().size() * sizeof(Point))) << "normals";
  EXPECT_TRUE(same_bits(got.roughness().data(), want.roughness().data(), want.roughness().size() * sizeof(float)))
      << "roughness";
  EXPECT_EQ(got.stats().outliers_removed, want.stats().outliers_removed);
  EXPECT_EQ(got.stats().isolated_points, want.stats().isolated_points);
  EXPECT_EQ(got.stats().spacing, want.stats().spacing);
  EXPECT_EQ(got.stats().roughness_radius, want.stats().roughness_radius);
  EXPECT_TRUE(same_bits(&got.bounds(), &want.bounds(), sizeof(Bounds)));
  // Casts and spacing everywhere, including off the map and at its edges.
  Rng rng(5);
  const Bounds& b = want.bounds();
  int differ = 0;
  for (int k = 0; k < 20000; ++k) {
    const double x = rng.uniform(b.min.x() - 1, b.max.x() + 1), y = rng.uniform(b.min.y() - 1, b.max.y() + 1);
    differ += got.surface_z(x, y) != want.surface_z(x, y);
    differ += got.spacing_at(x, y) != want.spacing_at(x, y);
  }
  EXPECT_EQ(differ, 0);
  EXPECT_EQ(got.sparse_fraction(0.3f), want.sparse_fraction(0.3f));
}

}  // namespace muons::test
