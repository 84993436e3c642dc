#pragma once
// Heightmaps for the sim's tests: a square plane centred on the origin, tilted or flat, and
// flat ground with a step.
#include <cmath>

#include "heightmap.hpp"

namespace muons::sim::test {

inline Heightmap plane(double size, double slope_x = 0, double slope_y = 0, double resolution = 0.1) {
  Heightmap h;
  h.resolution = resolution;
  h.nx = h.ny = static_cast<int>(std::round(size / resolution)) + 1;
  h.x0 = h.y0 = -size / 2;
  h.z.resize(static_cast<std::size_t>(h.nx) * h.ny);
  for (int j = 0; j < h.ny; ++j)
    for (int i = 0; i < h.nx; ++i) h.at(i, j) = static_cast<float>(slope_x * h.x(i) + slope_y * h.y(j));
  return h;
}

// Flat ground (30 m square) with a step up of `height` m at x = 0.
inline Heightmap step_up(double height) {
  Heightmap h = plane(30, 0);
  for (int j = 0; j < h.ny; ++j)
    for (int i = 0; i < h.nx; ++i) h.at(i, j) = static_cast<float>(h.x(i) >= 0 ? height : 0.0);
  return h;
}

}  // namespace muons::sim::test
