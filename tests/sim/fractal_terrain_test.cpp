#include "fractal_terrain.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "muons/error.hpp"
#include "muons/hash.hpp"

namespace muons::sim {
namespace {

TerrainSpec single_layer(double D, uint64_t seed, double size = 50) {
  TerrainSpec t;
  t.size = size;
  t.seed = seed;
  WmLayer l;
  l.D = D;
  l.G = 1e-3;
  l.L = size;
  t.layers = {l};
  return t;
}

TEST(FractalTerrain, TheEstimatedFractalDimensionAgreesWithD) {
  for (double D : {2.3, 2.45, 2.6}) {
    const Heightmap h = generate_terrain(single_layer(D, 7));
    EXPECT_NEAR(estimate_fractal_dimension(h, 0.2, 2.0), D, 0.05) << "D = " << D;
  }
}

TEST(FractalTerrain, SameSeedSameTerrainOtherSeedOtherTerrain) {
  const Heightmap a = generate_terrain(terrain_preset("T1"));
  const Heightmap b = generate_terrain(terrain_preset("t1"));
  const Heightmap c = generate_terrain(terrain_preset("T2"));
  ASSERT_EQ(a.z.size(), 1001u * 1001u);
  EXPECT_EQ(a.z, b.z);
  double diff = 0;
  for (std::size_t k = 0; k < a.z.size(); ++k) diff += std::abs(a.z[k] - c.z[k]);
  EXPECT_GT(diff / a.z.size(), 0.1);
}

TEST(FractalTerrain, T3HasTheLargerDimensionAndT1AndT2AreOneClass) {
  struct Stats {
    double high, D;
  };
  const auto stats = [](const char* name) {
    const Heightmap h = generate_terrain(terrain_preset(name));
    const auto cls = classify(h);
    return Stats{std::count(cls.begin(), cls.end(), TerrainClass::High) / static_cast<double>(cls.size()),
                 estimate_fractal_dimension(h, 0.6, 6.0)};
  };
  const Stats t1 = stats("T1"), t2 = stats("T2"), t3 = stats("T3");
  std::printf("high-gradient share / estimated D: T1 %.3f / %.3f, T2 %.3f / %.3f, T3 %.3f / %.3f\n", t1.high, t1.D,
              t2.high, t2.D, t3.high, t3.D);
  // T3's spectrum puts more relief into short wavelengths: a larger D than T1's and T2's.
  EXPECT_GT(t3.D, t1.D + 0.03);
  EXPECT_GT(t3.D, t2.D + 0.03);
  // T1 and T2 are one class (D 2.45, the same amplitudes), two surfaces of it: their shares of
  // steep ground agree within a few per cent, their features differ.
  EXPECT_NEAR(t1.high, t2.high, 0.03);
  EXPECT_NEAR(t1.D, t2.D, 0.05);
  EXPECT_NE(generate_terrain(terrain_preset("T1")).z, generate_terrain(terrain_preset("T2")).z);
}

TEST(FractalTerrain, ClassesFollowTheGradient) {
  Heightmap h;
  h.nx = h.ny = 51;
  h.resolution = 0.1;
  h.z.assign(51 * 51, 0.0f);
  for (double slope : {0.1, 0.3, 0.6}) {
    for (int j = 0; j < h.ny; ++j)
      for (int i = 0; i < h.nx; ++i) h.at(i, j) = static_cast<float>(slope * h.x(i));
    const auto cls = classify(h);
    const TerrainClass want = slope < 0.2 ? TerrainClass::Low : slope < 0.45 ? TerrainClass::Semi : TerrainClass::High;
    EXPECT_EQ(cls[25 * 51 + 25], want) << "slope " << slope;
  }
}

TEST(FractalTerrain, BadSpecsNameTheField) {
  TerrainSpec t = single_layer(2.45, 1);
  t.layers[0].D = 3.2;
  try {
    generate_terrain(t);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "layers[0].D");
  }
  t = single_layer(2.45, 1);
  t.resolution = 0;
  EXPECT_THROW(generate_terrain(t), InputError);
  EXPECT_THROW(terrain_preset("T9"), InputError);
}

// Every campaign's maps, missions and rows rest on these bits: a change to the generator that
// moves them (an expression reordered, a new option not neutral at its default) must be seen
// here, not in a campaign that no longer resumes from its cache. The spec is written out (a
// preset may be recalibrated): T3s1 as the studies up to commit 5749599 made it, 20 m at 0.1 m
// (its lidar map's checksum then and after the mask scale: ecdbcb007c7e1d42).
TEST(FractalTerrain, TheGeneratorKeepsItsBits) {
  TerrainSpec t;
  t.size = 20;
  t.seed = terrain_preset("T3", 1).seed;
  t.mask_sharpness = 3;
  WmLayer base, patch;
  base.D = patch.D = 2.6;
  base.G = 2.34e-2;
  base.min_wavelength = 0.6;
  patch.G = 4.563e-2;
  patch.L = 12.5;
  patch.masked = true;
  t.layers = {base, patch};
  const Heightmap h = generate_terrain(t);
  const uint64_t bits = fnv1a64(h.z.data(), h.z.size() * sizeof(float));
  EXPECT_EQ(bits, 0x195d3e9bbabc812full) << std::hex << bits;
}

// Rows of the mask where it crosses 0.5, summed: how many patch edges lines across the map meet.
long mask_crossings(const Heightmap& m) {
  long n = 0;
  for (int j = 0; j < m.ny; ++j)
    for (int i = 1; i < m.nx; ++i) n += (m.at(i - 1, j) > 0.5f) != (m.at(i, j) > 0.5f);
  return n;
}

TEST(FractalTerrain, ASmallerMaskScaleGivesMorePatchesAtTheSameShare) {
  TerrainSpec t = terrain_preset("T3", 2);
  t.resolution = 0.5;
  t.mask_scale = 1;
  TerrainSpec fine = t;
  fine.mask_scale = 0.5;
  const Heightmap coarse_mask = roughness_mask(t), fine_mask = roughness_mask(fine);
  EXPECT_GT(mask_crossings(fine_mask), 1.4 * mask_crossings(coarse_mask));
  const auto share = [](const Heightmap& m) {
    long n = 0;
    for (float v : m.z) n += v > 0.5f;
    return double(n) / m.z.size();
  };
  EXPECT_NEAR(share(fine_mask), 0.5, 0.15);
  EXPECT_NEAR(share(coarse_mask), 0.5, 0.15);
  fine.mask_scale = 0;
  EXPECT_THROW(generate_terrain(fine), InputError);
}

}  // namespace
}  // namespace muons::sim
