#pragma once
// Procedural terrains for tests, benchmarks and the demo: a heightfield sampler with
// jitter, and a rough terrain (rolling base, steep mounds, rocks). The simulation client
// brings the Weierstrass-Mandelbrot fractal terrains; this is the planner's own test bed.
#include <cstdint>
#include <functional>
#include <vector>

#include "muons/geometry.hpp"

namespace muons::synthetic {

using Heightfield = std::function<double(double x, double y)>;

// Samples h on a grid of `spacing` over [x0, x1] x [y0, y1]; each sample is jittered by up
// to jitter x spacing in x and y (seeded), as a filtered lidar map would be.
PointList sample_heightfield(double x0, double y0, double x1, double y1, double spacing,
                             const Heightfield& h, uint64_t seed = 1, double jitter = 0.25);

struct KeepClear {
  double x = 0, y = 0, radius = 3.0;
};

struct RoughTerrainOptions {
  double size = 100.0;   // square side (m), centred on the origin
  double spacing = 0.1;  // sample spacing (m)
  uint64_t seed = 1;
  double relief = 3.0;          // amplitude of the rolling base (m)
  int mounds = 0;               // steep mounds (untraversable flanks); 0: size^2 / 250
  int rocks = 0;                // rough rocks; 0: size^2 / 25
  std::vector<KeepClear> keep_clear;  // no mounds or rocks here (e.g. mission endpoints)
};

// The terrain's height function (deterministic in the options).
Heightfield rough_terrain_height(const RoughTerrainOptions& options);
PointList rough_terrain(const RoughTerrainOptions& options);

}  // namespace muons::synthetic
