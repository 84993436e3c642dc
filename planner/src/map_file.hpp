#pragma once
// The files of a saved map (map_file.cpp): what TerrainMap::save writes and open maps, and
// what a build straight into files (terrain_map_tiled.cpp) writes tile by tile.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "muons/terrain_map.hpp"

namespace muons {

struct MapFile {
  static void save(const TerrainMap& m, const std::string& dir, uint64_t version, const TerrainMap* before);
  static std::shared_ptr<const TerrainMap> open(const std::string& dir, uint64_t version, const TerrainMap* saved_from);

  // One tile's run of each per-point array, written as tile_T.vG.bin (buf: reused scratch).
  struct TileArrays {
    const Point* points;
    const Point* normals;
    const float* roughness;
    const float* local_spacing;
    const uint8_t* isolated;
    uint32_t count;
  };
  static void write_tile(const std::string& dir, std::size_t t, uint64_t generation, const TileArrays& a,
                         std::vector<char>& buf);
  // The rest of a map, written as meta.vN.bin once every tile it names is written.
  struct Meta {
    const std::vector<uint64_t>& generation;  // per tile: the version whose file holds it (0: empty)
    const MapOptions& options;
    const ColumnLattice& stray_lattice;
    bool thinned, resorted;
    const Eigen::Vector3d& origin;
    const MapStats& stats;
    const ColumnLattice& lattice;
    const std::vector<uint32_t>& start;
    const std::vector<ColumnGrid::Run>& runs;
    const DensityGrid& density;
    float disc_factor;
    const std::vector<SurfaceCaster::Extent>& extents;
  };
  static void write_meta(const std::string& dir, uint64_t version, const Meta& m);
};

}  // namespace muons
