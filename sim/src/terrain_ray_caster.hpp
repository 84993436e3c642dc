#pragma once
// Rays against a heightmap's triangle mesh (each cell split along its (i, j)-(i+1, j+1)
// diagonal) whose answer is the same bit for bit on every machine, thread count and Embree
// ISA. Embree finds where a ray enters a copy of the mesh raised by kLift; the exact first
// hit on the real mesh is then found in double precision by walking the cells from there.
// Embree's float arithmetic differs between ISAs (FMA, SIMD width) only within ~1e-6 m, far
// less than kLift, so where it says "no hit" the ray is above the real mesh by nearly kLift
// and only the walk, the same code everywhere, decides what is hit.
#include <memory>
#include <optional>
#include <string>

#include "heightmap.hpp"
#include "muons/geometry.hpp"

namespace muons::sim {

class TerrainRayCaster {
 public:
  static constexpr double kLift = 1e-3;  // m

  // `embree_config` is Embree's device configuration (e.g. "threads=1,max_isa=sse2"); the
  // answers do not depend on it. Throws std::runtime_error when Embree refuses it.
  explicit TerrainRayCaster(const Heightmap& h, const std::string& embree_config = "");
  ~TerrainRayCaster();
  TerrainRayCaster(const TerrainRayCaster&) = delete;
  TerrainRayCaster& operator=(const TerrainRayCaster&) = delete;

  // The smallest t in [t_min, t_max] where origin + t * dir meets the mesh (dir need not be
  // unit length), or none. Thread-safe.
  std::optional<double> first_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                                  double t_max) const;

  // The mesh's height at (x, y) (the triangle's plane), in double; NaN off the grid.
  double mesh_height(double x, double y) const;

 private:
  struct Walk;
  struct Embree;
  const Heightmap& h_;
  std::unique_ptr<Embree> embree_;
};

}  // namespace muons::sim
