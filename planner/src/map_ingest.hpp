#pragma once
// The steps that make a TerrainMap of points, shared by a whole build (terrain_map.cpp) and an
// update that redoes them only where an edit reached (terrain_map_update.cpp), so that both
// give the same map, bit for bit.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <vector>

#include "muons/column_grid.hpp"
#include "muons/density_grid.hpp"
#include "muons/terrain_map.hpp"

namespace muons::ingest {

// Milliseconds since t0, for MapStats' phase times.
inline double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Sizes v to n elements on memory the kernel may back with huge pages: a map's raw point
// list is hundreds of MB, and faulting it in 4 KB pages costs more than filling it (an edit
// makes it anew while the version before stays in use).
void advise_huge_pages(const void* data, std::size_t bytes);
template <class V>
void allocate(V& v, std::size_t n) {
  v.clear();
  v.shrink_to_fit();
  v.reserve(n);
  advise_huge_pages(v.data(), n * sizeof(typename V::value_type));
  v.resize(n);
}

// Refuses options and point counts that make no map (InputError naming the field).
void check_input(std::size_t points, const MapOptions& options);
// The points' bounds, after refusing non-finite points and points that span no area or an
// absurd one (one parallel pass, the same on any number of threads).
Bounds check_points(const PointList& points, double max_extent);
Bounds check_points(const PointTiles& points, double max_extent);  // from the squares' bounds and moments
// Refuses coordinates whose float32 steps exceed a quarter of the spacing s.
void check_precision(const Bounds& bounds, float spacing);
// At most one point per cube of side `voxel` (its lowest, by ColumnGrid::below: whatever the
// points' order); the rest dropped.
PointList thinned(PointList points, float voxel);
// Whether thinning applies: only where the map is denser than the voxel.
bool thins(const MapOptions& options, const DensityGrid& density);

// A point's neighbourhood radius: the roughness radius, wider where the map is sparse.
inline float radius_at(const MapOptions& o, float local_spacing) {
  return std::max(o.roughness_radius, o.density_radius_factor * local_spacing);
}

// The column grid's cell for a map whose typical neighbourhood radius is `radius`: the
// options' radius times the nearest power of two, so that an edit which moves the median
// spacing a little keeps the columns (and TerrainMap::update its work local). Typical
// spacings (0.1, 0.2, 0.5, 1, 2 m) lie well inside a step, far from where it changes.
inline float column_size(const MapOptions& o, float radius) {
  return o.roughness_radius * std::exp2(std::round(std::log2(radius / o.roughness_radius)));
}

// A stray return: nearly alone within r in 3D while the columns around it hold a surface.
bool is_stray(const ColumnGrid& grid, const Point& p, float r, int min_neighbours);

// A point's normal and roughness (the paper's: the largest step along the normal between
// neighbours in its cylinder); isolated when fewer than 3 neighbours (normal up, roughness 0).
struct PointShape {
  Point normal{0, 0, 1};
  float roughness = 0;
  bool isolated = false;
};
// The local spacing, normal, roughness and isolation of every point of column c, written at
// its index: each point's neighbourhood (within radius_at its local spacing, and
// +/- roughness_half_height) from candidates gathered once for the column. Returns how many
// are isolated.
struct ColumnScratch {
  std::vector<uint32_t> candidates, passed, nb;
  std::vector<float> radius, cx, cy, cz;  // the candidates' coordinates side by side
};
struct ColumnOut {
  float* local_spacing;
  Point* normals;
  float* roughness;
  uint8_t* isolated;
};
std::size_t shape_column(const ColumnGrid& grid, std::size_t c, const DensityGrid& density, const MapOptions& o,
                         ColumnScratch& scratch, const ColumnOut& out);

}  // namespace muons::ingest
