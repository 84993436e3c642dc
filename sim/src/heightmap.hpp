#pragma once
// A regular grid of terrain heights (a DEM): the simulator's ground truth.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace muons::sim {

struct Heightmap {
  int nx = 0, ny = 0;        // cells along x and y
  double resolution = 0.1;   // m between cells
  double x0 = 0, y0 = 0;     // position of cell (0, 0)
  std::vector<float> z;      // row-major: z[j * nx + i]

  double x(int i) const { return x0 + i * resolution; }
  double y(int j) const { return y0 + j * resolution; }
  float at(int i, int j) const { return z[static_cast<std::size_t>(j) * nx + i]; }
  float& at(int i, int j) { return z[static_cast<std::size_t>(j) * nx + i]; }
  double width() const { return (nx - 1) * resolution; }
  double depth() const { return (ny - 1) * resolution; }
  bool contains(double px, double py) const {
    return px >= x0 && py >= y0 && px <= x0 + width() && py <= y0 + depth();
  }
  // Bilinear height at (px, py), clamped to the grid.
  double height(double px, double py) const {
    const double fx = std::clamp((px - x0) / resolution, 0.0, nx - 1.000001);
    const double fy = std::clamp((py - y0) / resolution, 0.0, ny - 1.000001);
    const int i = static_cast<int>(fx), j = static_cast<int>(fy);
    const double u = fx - i, v = fy - j;
    return (1 - u) * (1 - v) * at(i, j) + u * (1 - v) * at(i + 1, j) + (1 - u) * v * at(i, j + 1) +
           u * v * at(i + 1, j + 1);
  }
};

}  // namespace muons::sim
